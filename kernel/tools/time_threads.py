"""Times the kernel benchmark's phase on one sample at each thread count, for the thread
measurements of docs/kernel.md (two builds run in turn on the same sample).

    python kernel/tools/time_threads.py [--n 16000] [--steps 3000] [--threads 1 2] [--sample FILE]

The sample is the benchmark's (``floedem.bench.kernel.make_sample``, tens of seconds at
N = 16000); ``--sample`` keeps it in FILE (a pickle), made once and read by every later run,
so that each build times the same disks. Each thread count runs a short warm-up, then the
benchmark phase (``bench_phase``) of ``--steps`` steps once, and prints one line: wall and CPU
seconds of the kernel call, particle-steps per second, the speed-up over the first count, a
digest of the final state (bitwise the same for every count: kernel/cpp/Threaded.h) and the
load average. With ``FLOEDEM_THREADS_SERIAL=1`` the T parts of each step run one after the
other on one core: the work of T threads without the waiting.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import pickle
import time

import numpy as np

from floedem.bench import kernel as bench
from floedem.core import run_phase


def sample(n: int, path: str | None):
    if path and os.path.exists(path):
        with open(path, "rb") as f:
            return pickle.load(f)
    state = bench.make_sample(n)
    if path:
        with open(path, "wb") as f:
            pickle.dump(state, f)
    return state


def digest(state) -> str:
    h = hashlib.sha256()
    for a in (state.x, state.v, state.omega, state.ft):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:12]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=16000, help="disks of the benchmark sample")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--sample", help="keep the sample in this file (made if missing)")
    args = ap.parse_args(argv)
    state = sample(args.n, args.sample)
    first = None
    for t in args.threads:
        run_phase(state, bench.bench_phase(state, 200, t))  # warm-up: the pool, the caches
        t0, c0 = time.perf_counter(), time.process_time()
        out, _ = run_phase(state, bench.bench_phase(state, args.steps, t))
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        first = first or wall
        print(f"T={t} steps={args.steps} wall={wall:.3f} s cpu={cpu:.3f} s "
              f"particle_steps_per_s={state.n * args.steps / wall:.4g} speedup={first / wall:.3f} "
              f"digest={digest(out)} load={os.getloadavg()[0]:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
