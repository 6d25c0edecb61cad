"""Small helpers for the workflow's scripts: a job log with times (Python warnings and the logging
module included), and its final line."""

from __future__ import annotations

import contextlib
import hashlib
import logging
import resource
import sys
import time
import warnings
from pathlib import Path

from ..core import KERNEL_HASH


@contextlib.contextmanager
def job_log(path):
    """Yields ``log(msg)``, which writes time-stamped lines to ``path`` (and stderr); the last
    line states the job's wall time and its process's CPU seconds (:func:`process_cpu`), or the
    error that ended it. Inside the block, Python
    warnings (every one, each time it is raised: a repeated ChatterWarning names another run)
    and the records of the ``logging`` module (INFO and above) go to the same log."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with open(path, "w") as f:
        def log(msg: str) -> None:
            line = f"{time.strftime('%H:%M:%S')} {msg}"
            print(line, file=f, flush=True)
            print(line, file=sys.stderr, flush=True)

        def show(message, category, filename, lineno, file=None, line=None):
            log(f"WARNING {category.__name__}: {message} ({Path(filename).name}:{lineno})")

        handler = _LogHandler(log)
        root = logging.getLogger()
        level = root.level
        root.addHandler(handler)
        root.setLevel(min(level, logging.INFO) if level else logging.INFO)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("always")
                warnings.showwarning = show
                yield log
        except BaseException as e:
            log(f"failed after {time.perf_counter() - t0:.2f} s: {type(e).__name__}: {e}")
            raise
        finally:
            root.removeHandler(handler)
            root.setLevel(level)
        log(f"done: wall time {time.perf_counter() - t0:.2f} s, process cpu {process_cpu():.2f} s")


def process_cpu() -> float:
    """CPU seconds (user + system) of this process since it started, its imports included, and
    of the children it waited for: a job's whole cost, which other processes on the machine
    disturb far less than its wall time."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


class _LogHandler(logging.Handler):
    """Records of the logging module as lines of a job log."""

    def __init__(self, log):
        super().__init__(logging.INFO)
        self._log = log

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self._log(f"{record.levelname} {record.name}: {record.getMessage()}")
        except Exception:  # noqa: BLE001 (logging must never end a job)
            self.handleError(record)


def code_hash(*modules: str) -> str:
    """The kernel hash combined with the sources of the named floedem modules: a workflow
    param, so that a job reruns when the code it runs changes (Snakemake does not see the
    modules a script imports). A name is a module (``"io"``, ``"studies.stability"``) or a
    package (``"studies"``: every module in it, subpackages included)."""
    h = hashlib.sha256(KERNEL_HASH.encode())
    for name in sorted(modules):
        for part, source in _sources(name):
            h.update(part.encode())
            h.update(source.read_bytes())
    return h.hexdigest()[:16]


def _sources(name: str) -> list:
    """(dotted name, source file) of the floedem module ``name``, or of every module of the
    package ``name``, in a fixed order."""
    import importlib

    mod = importlib.import_module(f"floedem.{name}")
    if not hasattr(mod, "__path__"):
        return [(name, Path(mod.__file__))]
    root = Path(mod.__file__).parent
    return [(".".join((name, *f.relative_to(root).with_suffix("").parts)), f)
            for f in sorted(root.rglob("*.py"))]


def overhead(root=".") -> dict:
    """Per-job overhead of a finished run: the jobs' wall times (Snakemake's benchmark files
    under ``benchmarks/``) against the kernel time recorded in the files they wrote
    (``wall_time_s`` of every sample stage and experiment under ``results/``)."""
    import csv

    import xarray as xr

    root = Path(root)
    jobs = {}
    for tsv in (root / "benchmarks").rglob("*.tsv"):
        kind = tsv.relative_to(root / "benchmarks").parts[0]
        with open(tsv) as f:
            rows = list(csv.DictReader(f, delimiter="\t"))
        jobs.setdefault(kind, []).append(float(rows[-1]["s"]))
    kernel = {}
    for kind in ("samples", "experiments"):
        for nc in (root / "results" / kind).rglob("*.nc"):
            with xr.open_dataset(nc) as ds:
                kernel.setdefault(kind, []).append(float(ds.attrs["wall_time_s"]))
    out = {}
    for kind in ("samples", "experiments"):
        job_s, kernel_s = sum(jobs.get(kind, [])), sum(kernel.get(kind, []))
        out[kind] = dict(jobs=len(jobs.get(kind, [])), job_s=job_s, kernel_s=kernel_s,
                         overhead=(job_s - kernel_s) / kernel_s if kernel_s else float("nan"))
    job_s = sum(v["job_s"] for v in out.values())
    kernel_s = sum(v["kernel_s"] for v in out.values())
    out["total"] = dict(jobs=sum(v["jobs"] for v in out.values()), job_s=job_s,
                        kernel_s=kernel_s,
                        overhead=(job_s - kernel_s) / kernel_s if kernel_s else float("nan"))
    return out
