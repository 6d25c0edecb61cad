"""The kernel benchmark: ``python -m floedem.bench.kernel`` (or ``python -m floedem.bench``).

Dense, jammed, random periodic samples of N = 1000, 4000 and 16000 disks are made on the fly
(loose fill, then the elastic servo compaction of ``floedem.runs.samples`` with mu = 0.5 to its
densest state; nothing is cached), their velocities are set to zero, and each runs the same
fixed number of viscous-plastic steps under a mixed strain rate, on one thread or on each
count of ``--threads`` (``Phase.threads``). The last line printed is one JSON object.

Definitions (per disk, averaged over the timed steps):

- ``contacts_per_disk``: 2 * contacts / N, the coordination number;
- ``neighbour_entries_per_disk``: 2 * listed pairs / N, a disk's entries in the Verlet list;
- ``particle_steps_per_s``: N * steps / wall time of the kernel call;
- ``contact_updates_per_s``: contacts (overlapping pairs, summed over the steps) / wall time;
- ``pair_updates_per_s``: listed pairs evaluated (summed over the steps) / wall time.

Each size repeats its run (from the same state, so with the same bits) at least ``MIN_REPEATS``
times and until it has run about ``min_particle_steps``; the rates come from the fastest
repeat, ``*_median`` from the median. With several thread counts (``--threads 1 2``) each size
runs on each count, and the per-size numbers are those of the first count;
``particle_steps_per_s_by_threads`` (``{"1": ..., "2": ...}``) and ``speedup_by_threads``
(over the first count) are the largest size's, ``by_threads`` every size's, and
``bitwise_equal_across_threads`` says whether every count gave bitwise the same final state
(it must: ``kernel/cpp/Threaded.h``). ``load_average`` is the machine's (``os.getloadavg``)
at the start and the end: timings on a machine busy with other work are low, and more so on
several threads. The kernel picks its widest instruction-set path (see
``floedem._kernel.simd_paths()``; FLOEDEM_SIMD forces one); ``by_path`` times N = 4000 on every
path this CPU has, and checks that they give bitwise the same state.

Disk numbers: samples are numbered in space by ``floedem.runs.samples.fill``
(:func:`floedem.runs.samples.spatial_order`), so neighbours sit close in memory; the kernel keeps
the numbering it is given (its sums run in an order defined by the numbers, which is what
makes every path and every machine give the same bits).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import resource
import statistics
import sys
import time
from typing import Sequence

import numpy as np

from .. import _kernel
from ..runs import samples
from ..core import BUILD_FLAGS, KERNEL_HASH, Phase, State, run_phase, step_limit
from ..core.phase import validate_threads

logger = logging.getLogger(__name__)

SIZES = (1000, 4000, 16000)
STRAIN_RATE = (0.02, -0.01)  # convergence along x, extension along y (1/s)
KV, MU = 100.0, 0.5
STEPS = 4000
MIN_PARTICLE_STEPS = 3.2e7
MIN_REPEATS = 3
PATH_SIZE = 4000  # the size timed on every instruction-set path
SAFETY_FACTOR = 0.5
SEED = 1
STATE_ARRAYS = ("x", "v", "omega", "ft", "fstate", "disp", "pairs")  # what carries a run on


def make_sample(n: int, seed: int = SEED) -> State:
    """A jammed random sample of n disks: fill, frictional elastic servo compaction to the
    densest state (coordination about 4), velocities and spins set to zero. The compaction
    keeps the friction mu = 0.5 (not the programme's frictionless one), so that the benchmark
    times the same sample as before."""
    prep = samples.Preparation(n_disks=n, compaction_mu=MU)
    t0 = time.perf_counter()
    state = samples.fill(prep, seed)
    state, info = samples.compact(state, prep)
    state.v = np.zeros_like(state.v)
    state.omega = np.zeros_like(state.omega)
    s = samples.contact_summary(state)
    logger.info(f"N = {n}: sample in {time.perf_counter() - t0:.1f} s ({info['compact_steps']} "
                f"compaction steps), area fraction {s['area_fraction']:.4f}, coordination "
                f"{s['coordination']:.3f}, mean overlap {s['overlap_mean']:.4f} d, "
                f"{2 * state.pairs.shape[0] / n:.3f} list entries per disk")
    return state


def bench_phase(state: State, steps: int, threads: int = 1) -> Phase:
    """A phase of exactly ``steps`` steps at the safety factor's step, four intervals."""
    dt_limit = step_limit(state, strain_rate=STRAIN_RATE, kv=KV, mu=MU)
    n_int = 4 if steps % 4 == 0 else 1
    interval = (steps // n_int) * SAFETY_FACTOR * dt_limit
    return Phase(duration=n_int * interval, interval=interval, strain_rate=STRAIN_RATE, kv=KV,
                 mu=MU, safety_factor=SAFETY_FACTOR, threads=threads)


def time_repeats(state: State, phase: Phase, repeats: int) -> tuple:
    """``run_phase(state, phase)`` ``repeats`` times, each checked to give the first run's
    bits: (final state, result, fastest wall time, median wall time) in s."""
    walls, first = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out, res = run_phase(state, phase)
        walls.append(time.perf_counter() - t0)
        if first is None:
            first = (out, res)
        elif not np.array_equal(out.x, first[0].x):
            raise RuntimeError("repeated benchmark runs differ: the kernel is not deterministic")
    return (*first, min(walls), statistics.median(walls))


def timing(n: int, steps: int, repeats: int, dt: float, best: float, median: float) -> dict:
    """The timing numbers of ``repeats`` runs of ``steps`` steps of ``n`` disks: the fastest
    wall time ``best`` and the median (s), and particle-steps per second from each."""
    return dict(steps=steps, repeats=repeats, dt=dt, wall_s=best, wall_s_median=median,
                particle_steps_per_s=n * steps / best,
                particle_steps_per_s_median=n * steps / median)


def time_size(state: State, steps: int, min_particle_steps: float, label: str = "",
              threads: int = 1) -> dict:
    """The benchmark phase of ``steps`` steps from ``state`` on ``threads`` threads, repeated
    (:func:`time_repeats`) until about ``min_particle_steps``; its numbers, logged with
    ``label`` in front."""
    n = state.n
    repeats = max(MIN_REPEATS, int(round(min_particle_steps / (n * steps))))
    out, res, best, median = time_repeats(state, bench_phase(state, steps, threads), repeats)
    if res.steps != steps:
        raise RuntimeError(f"the benchmark ran {res.steps} steps, expected {steps}")
    contacts = float(np.mean(res.intervals["contacts"]))  # mean over every step
    pairs = 0.5 * (state.pairs.shape[0] + out.pairs.shape[0])
    row = dict(
        **timing(n, steps, repeats, res.dt, best, median),
        contact_updates_per_s=contacts * steps / best,
        pair_updates_per_s=pairs * steps / best,
        contacts_per_disk=2.0 * contacts / n,
        neighbour_entries_per_disk=2.0 * pairs / n,
        neighbour_refreshes=int(res.refreshes),
        failing_fraction=float(np.mean(res.intervals["failing_fraction"])),
    )
    row["final_state"] = out
    logger.info(f"{label}N = {n}, {threads} thread(s): {steps} steps x {repeats}, best {best:.3f} s, median "
                f"{median:.3f} s: {row['particle_steps_per_s']:.3e} particle-steps/s, "
                f"{row['contact_updates_per_s']:.3e} contact updates/s, "
                f"{row['contacts_per_disk']:.3f} contacts and "
                f"{row['neighbour_entries_per_disk']:.3f} list entries per disk, "
                f"{row['neighbour_refreshes']} refreshes")
    return row


def time_paths(state: State, steps: int, row: dict, default_path: str) -> dict:
    """particle-steps/s of one size on every instruction-set path, each checked bitwise
    against the default path's result."""
    out = {default_path: row["particle_steps_per_s"]}
    for path in simd_paths():
        if path == default_path:
            continue
        os.environ["FLOEDEM_SIMD"] = path
        try:
            r = time_size(state, steps, 0.0, label=f"[{path}] ")
        finally:
            del os.environ["FLOEDEM_SIMD"]
        other = r.pop("final_state")
        ref = row["final_state"]
        name = first_difference(other, ref)
        if name is not None:
            raise RuntimeError(f"the {path} path gives other bits than {default_path} ({name})")
        out[path] = r["particle_steps_per_s"]
    return out


def simd_path() -> str:
    """The kernel's instruction-set path (a kernel from before the SIMD paths: scalar)."""
    return _kernel.simd_path() if hasattr(_kernel, "simd_path") else "scalar"


def simd_paths() -> list:
    """Every instruction-set path this CPU and kernel have."""
    return list(_kernel.simd_paths()) if hasattr(_kernel, "simd_paths") else ["scalar"]


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``, else ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def log_to_stdout() -> None:
    """A command-line run's progress on stdout, one plain line per message (the records of
    ``logging`` at INFO), before its last line, the JSON result."""
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stdout)


def first_difference(a: State, b: State):
    """The first array that carries a run on in which two final states differ in a bit, or
    None where they agree bit for bit."""
    return next((k for k in STATE_ARRAYS if getattr(a, k).tobytes() != getattr(b, k).tobytes()),
                None)


def by_threads(state: State, steps: int, min_particle_steps: float,
               threads: Sequence[int]) -> tuple:
    """The benchmark phase from ``state`` on each thread count: (rows by count as strings,
    whether every count's final state has the first count's bits)."""
    rows = {str(t): time_size(state, steps, min_particle_steps, threads=t) for t in threads}
    first = rows[str(threads[0])]["final_state"]
    return rows, all(first_difference(r["final_state"], first) is None for r in rows.values())


def run(sizes: Sequence[int] = SIZES, steps: int = STEPS,
        min_particle_steps: float = MIN_PARTICLE_STEPS, seed: int = SEED,
        threads: Sequence[int] = (1,)) -> dict:
    """Run the benchmark and return its numbers (also logged, one line per size and thread
    count: ``logging``, INFO)."""
    t_start = time.perf_counter()
    load_start = os.getloadavg()
    rows, by_path, threaded, equal = {}, {}, {}, True
    default_path = simd_path()
    for n in sizes:
        state = make_sample(n, seed)
        threaded[str(n)], same = by_threads(state, steps, min_particle_steps, threads)
        equal = equal and same
        rows[str(n)] = threaded[str(n)][str(threads[0])]
        if n == PATH_SIZE and "FLOEDEM_SIMD" not in os.environ:
            by_path = time_paths(state, steps, rows[str(n)], default_path)
    for per_size in threaded.values():
        for r in per_size.values():
            r.pop("final_state", None)
    keys = ("particle_steps_per_s", "particle_steps_per_s_median", "contact_updates_per_s",
            "pair_updates_per_s", "contacts_per_disk", "neighbour_entries_per_disk",
            "neighbour_refreshes", "wall_s", "steps", "repeats")
    result = {k: {n: r[k] for n, r in rows.items()} for k in keys}
    per_step = {n: 1.0 / r["particle_steps_per_s"] for n, r in rows.items()}
    small, large = str(min(sizes)), str(max(sizes))
    result.update(
        time_per_particle_step_ns={n: 1e9 * t for n, t in per_step.items()},
        cost_ratio_largest_to_smallest=per_step[large] / per_step[small],
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        kernel_hash=KERNEL_HASH,
        build_flags=BUILD_FLAGS,
        simd_path=default_path,
        simd_paths=simd_paths(),
        particle_steps_per_s_by_path=by_path,
        strain_rate=list(STRAIN_RATE), kv=KV, mu=MU, safety_factor=SAFETY_FACTOR, seed=seed,
        threads=list(threads), cpu=cpu_model(), cores=os.cpu_count(),
        python=sys.version.split()[0], total_wall_s=time.perf_counter() - t_start,
    )
    rates = {n: {t: r["particle_steps_per_s"] for t, r in per_size.items()}
             for n, per_size in threaded.items()}
    result.update(
        by_threads=rates,
        particle_steps_per_s_by_threads=rates[large],
        speedup_by_threads={t: v / rates[large][str(threads[0])] for t, v in rates[large].items()},
        bitwise_equal_across_threads=equal,
        load_average=dict(start=list(load_start), end=list(os.getloadavg())),
    )
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m floedem.bench.kernel", description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--steps", type=int, default=STEPS)
    ap.add_argument("--min-particle-steps", type=float, default=MIN_PARTICLE_STEPS)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--threads", type=int, nargs="+", default=[1],
                    help="thread counts of each size's runs (Phase.threads), e.g. 1 2")
    args = ap.parse_args(argv)
    for t in args.threads:
        validate_threads(t)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    log_to_stdout()
    result = run(args.sizes, args.steps, args.min_particle_steps, args.seed, args.threads)
    print(json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
