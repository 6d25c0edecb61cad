"""``python -m floedem.bench``: the kernel benchmark (:mod:`floedem.bench.kernel`), with its
options (``--sizes 16000 --threads 1 2``)."""

import sys

from .kernel import main

sys.exit(main())
