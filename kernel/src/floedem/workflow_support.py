"""Small helpers for the workflow's scripts: a job log with times, and its final line."""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path


@contextlib.contextmanager
def job_log(path):
    """Yields ``log(msg)``, which writes time-stamped lines to ``path`` (and stderr); the last
    line states the job's wall time, or the error that ended it."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with open(path, "w") as f:
        def log(msg: str) -> None:
            line = f"{time.strftime('%H:%M:%S')} {msg}"
            print(line, file=f, flush=True)
            print(line, file=sys.stderr, flush=True)

        try:
            yield log
        except BaseException as e:
            log(f"failed after {time.perf_counter() - t0:.2f} s: {type(e).__name__}: {e}")
            raise
        log(f"done: wall time {time.perf_counter() - t0:.2f} s")


def code_hash(*modules: str) -> str:
    """The kernel hash combined with the sources of the named floedem modules: a workflow
    param, so that a job reruns when the code it runs changes (Snakemake does not see the
    modules a script imports)."""
    import hashlib
    import importlib

    from .kernel import KERNEL_HASH

    h = hashlib.sha256(KERNEL_HASH.encode())
    for name in sorted(modules):
        mod = importlib.import_module(f"floedem.{name}")
        h.update(name.encode())
        h.update(Path(mod.__file__).read_bytes())
    return h.hexdigest()[:16]
