"""docs/results.md and the README's Table 1 block from results/published/ (rule docs)."""
import sys
from pathlib import Path

from floedem.results_page import MissingInputError, build

p = snakemake.params
try:
    changed = build(Path(p.published), Path(p.templates), Path(p.page), Path(p.readme))
except MissingInputError as e:
    sys.exit(f"rule docs: {e}")
print("\n".join(f"wrote {c}" for c in changed) or "docs/results.md and README.md unchanged")
