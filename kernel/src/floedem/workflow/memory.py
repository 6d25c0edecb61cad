"""A cell's memory against the memory its jobs get: the programme's largest cell (the doubled
cell of ``sets.size_check``, 2 ``preparation.n_disks``) estimated before the first job, so that
an N too large is refused naming the key, not found by a MemoryError in the fill.

A job gets the ``mem_mb`` that Snakemake gives its rule (``--set-resources``, else
``--default-resources``, e.g. from profiles/slurm): the memory of the node that runs it, not
of the host that submits it. Without a number there (a local run, or an expression Snakemake
evaluates per job), the job runs here, with this machine's memory.
"""

from __future__ import annotations

import os
from typing import Optional

# The rules whose jobs hold a whole cell (the sample stages and the experiments).
CELL_RULES = ("prepare_fill", "prepare_compact", "prepare_relax", "run_sweep", "run_divergence",
              "run_snapshot", "campaign_fill", "campaign_compact", "campaign_relax",
              "campaign_experiment")

# The estimate: the interpreter with its libraries, and each disk's share, about four times
# the fill's measured 200-270 bytes per disk (N = 5e4 to 2e5, past 140 MB), for the denser
# neighbour list and the copies of a compacted cell's state.
BASE_MB = 200.0
BYTES_PER_DISK = 1000.0


def estimate_mb(n_disks: int) -> float:
    """The memory (MB) of one job on a cell of ``n_disks`` disks, generously."""
    return BASE_MB + BYTES_PER_DISK * n_disks / 1e6


def job_memory_mb(resource_settings=None) -> Optional[float]:
    """The least ``mem_mb`` given to the jobs of :data:`CELL_RULES` by Snakemake's resource
    settings (``workflow.resource_settings``); None where none is a plain number."""
    if resource_settings is None:
        return None
    given = []
    default = _plain(resource_settings.default_resources)
    for rule in CELL_RULES:
        own = _plain(resource_settings.overwrite_resources.get(rule))
        if own is not None or default is not None:
            given.append(own if own is not None else default)
    return min(given) if given else None


def _plain(resources) -> Optional[float]:
    """A resource mapping's ``mem_mb`` where it is a number (not an expression)."""
    if resources is None or "mem_mb" not in resources:
        return None
    value = resources["mem_mb"]
    if hasattr(value, "is_evaluable"):  # a snakemake.resources.Resource
        if value.is_evaluable():
            return None
        value = value.value
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def host_memory_mb() -> float:
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 1e6


def check_cell(n_disks: int, key: str, memory_mb: Optional[float] = None) -> None:
    """``ValueError`` naming ``key`` where a cell of ``n_disks`` disks needs more than
    ``memory_mb`` (None: this machine's memory)."""
    where = "the jobs' mem_mb" if memory_mb is not None else "this machine's memory"
    available = memory_mb if memory_mb is not None else host_memory_mb()
    need = estimate_mb(n_disks)
    if need > available:
        raise ValueError(f"{key}: a cell of {n_disks} disks needs about {need:.3g} MB, more "
                         f"than {where} ({available:.3g} MB): choose a smaller N or give the "
                         f"jobs more memory (mem_mb, docs/running.md)")
