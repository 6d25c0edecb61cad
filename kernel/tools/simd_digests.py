"""sha256 digests of every output array of a fixed set of kernel runs, on every instruction-set
path this CPU has, to show that a change to the kernel leaves every bit where it was.

    python kernel/tools/simd_digests.py [--out FILE] [--compare FILE] [--threads T]

Runs each case on every path (``FLOEDEM_SIMD`` = scalar, avx2, avx512), checks that the
paths agree, and prints one line per case (its digest over every array of the final state,
the interval series, the snapshots and the run's counts; or over the error of a failing
run). ``--out`` writes the digests, array by array, as JSON; ``--compare`` checks them
against such a file written by another build (for example the parent commit's, installed in
a second virtual environment) and exits 1 on any difference, naming the arrays (arrays that
only the new build writes are listed, and are no difference). ``--threads T`` runs every
kernel call of every case, the preparation's included, on T threads (``Phase.threads``, which
must leave every bit where it was: kernel/cpp/Threaded.h).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys

import numpy as np

from floedem import _kernel
from floedem.bench import kernel as bench
from floedem.runs import samples
from floedem.core import InstabilityError, Phase, State, run_phase

BENCH_N = 1000      # the benchmark's smallest sample (floedem.bench.kernel.make_sample)
ODD_N = 133         # a sample whose disk count leaves a remainder after blocks of eight
BENCH_STEPS = 400


def _digest(value) -> str:
    a = np.ascontiguousarray(value)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def _arrays(state: State, res=None) -> dict:
    out = {f"state.{k}": _digest(v) for k, v in vars(state).items() if v is not None}
    if res is not None:
        out.update({f"interval.{k}": _digest(v) for k, v in sorted(res.intervals.items())})
        for n, snap in enumerate(res.snapshots):
            out.update({f"snapshot{n}.{k}": _digest(v) for k, v in sorted(snap.items())})
        out["run"] = _digest(np.array([res.steps, res.refreshes, res.interval_steps,
                                       res.n_intervals], dtype=np.int64))
        out["run.dt"] = _digest(np.array([res.dt, res.dt_limit]))
        out["run.status"] = hashlib.sha256(res.status.encode()).hexdigest()
    return out


def _error(phase: Phase, state: State) -> dict:
    try:
        run_phase(state, phase)
    except InstabilityError as e:
        return {"error": _digest(np.array([e.step, e.disk], dtype=np.int64)),
                "error.time": _digest(np.array([e.time])),
                "error.what": hashlib.sha256(str(e).encode()).hexdigest()}
    raise RuntimeError("the run was expected to fail")


def cases():
    """(name, function of nothing -> {array: digest}) for every case; each makes its own
    sample on the current path, so the preparation runs are covered too."""
    def sample(n):
        if n == BENCH_N:
            return bench.make_sample(n)
        prep = samples.Preparation(n_disks=n)
        state, _ = samples.compact(samples.fill(prep, 3), prep, 0.5)
        return state

    def run(n, **kw):
        def f():
            s = sample(n)
            out, res = run_phase(s, Phase(**kw))
            return _arrays(out, res)
        return f

    def bench_run():
        s = sample(BENCH_N)
        d = _arrays(s)
        out, res = run_phase(s, bench.bench_phase(s, BENCH_STEPS))
        d.update({f"bench.{k}": v for k, v in _arrays(out, res).items()})
        return d

    def relaxed():
        prep = samples.Preparation(n_disks=ODD_N, relax_max_time=0.05, rest_speed=1.0)
        s = sample(ODD_N)
        out, _ = samples.relax(s, prep, 0.5)
        return _arrays(out)

    def unstable(mu):
        def f():
            s = sample(ODD_N)
            # just above the stable step: fails after a few steps, inside a block of eight
            return _error(Phase(duration=0.5, interval=0.05, law="elastic", kn=2.5e5, cn=0.0,
                                mu=mu, safety_factor=1.05), s)
        return f

    def coincident():
        s = sample(ODD_N)
        s = s.without_history()
        s.x[20] = s.x[7]
        return _error(Phase(duration=1e-3, interval=1e-3), s)

    common = dict(duration=0.02, interval=0.005, snapshot_times=(0.0075,))
    return [
        ("bench sample and phase (N = 1000)", bench_run),
        ("viscous-plastic, mu = 0.5", run(ODD_N, kv=100.0, mu=0.5, strain_rate=(0.02, -0.02),
                                          **common)),
        ("viscous-plastic, mu = 0", run(ODD_N, kv=2000.0, mu=0.0, strain_rate=(0.02, 0.01),
                                        **common)),
        ("implicit, lagged tangential force, mu = 0.5",
         run(ODD_N, kv=100.0, mu=0.5, strain_rate=(0.02, -0.02), scheme="implicit",
             safety_factor=0.5, **common)),
        ("implicit, tangentially implicit, mu = 1", run(
            ODD_N, kv=100.0, mu=1.0, strain_rate=(0.02, -0.02), scheme="implicit",
            safety_factor=5.0, solver=dict(tangential="implicit", max_sweeps=20,
                                           fail_factor=float("inf")), **common)),
        ("viscous-plastic, failing contacts", run(BENCH_N, kv=100.0, mu=0.5, pstar=0.001,
                                                  strain_rate=(2.0, -1.0), **common)),
        ("elastic, drag, mu = 0.3", run(ODD_N, law="elastic", kn=2e3, cn=0.01, mu=0.3,
                                        drag=20.0, strain_rate=(1.0, 1.0),
                                        safety_factor=0.2, **common)),
        ("elastic, drag, servo, mu = 0", run(ODD_N, law="elastic", kn=2e3, cn=0.01, mu=0.0,
                                             drag=50.0, strain_rate=(3.0, 3.0),
                                             servo_pressure=5.0, safety_factor=0.2, **common)),
        ("relaxation (viscous-plastic, drag)", relaxed),
        ("unstable, mu = 0", unstable(0.0)),
        ("unstable, mu = 0.5", unstable(0.5)),
        ("coincident centres", coincident),
    ]


def run_all(log=print) -> dict:
    paths = list(_kernel.simd_paths())
    result = {"paths": paths, "cases": {}}
    for name, f in cases():
        per_path = {}
        for p in paths:
            os.environ["FLOEDEM_SIMD"] = p
            try:
                per_path[p] = f()
            finally:
                del os.environ["FLOEDEM_SIMD"]
        ref = per_path[paths[0]]
        for p in paths[1:]:
            bad = sorted(k for k in set(ref) | set(per_path[p]) if ref.get(k) != per_path[p].get(k))
            if bad:
                raise RuntimeError(f"{name}: the {p} path differs from {paths[0]} in {bad}")
        total = hashlib.sha256(json.dumps(ref, sort_keys=True).encode()).hexdigest()
        result["cases"][name] = {"digest": total, "arrays": ref}
        log(f"{total[:16]}  {name} ({len(ref)} arrays, paths {', '.join(paths)} agree)")
    return result


def compare(new: dict, old: dict) -> list:
    """The differences between two results of run_all, as lines. An array that only the new
    build writes moves no old bit: it is not a difference (see :func:`added`)."""
    out = []
    for name in sorted(set(new["cases"]) | set(old["cases"])):
        a, b = new["cases"].get(name), old["cases"].get(name)
        if a is None or b is None:
            out.append(f"{name}: only in the {'old' if a is None else 'new'} digests")
            continue
        bad = sorted(k for k in b["arrays"] if a["arrays"].get(k) != b["arrays"][k])
        if bad:
            out.append(f"{name}: {', '.join(bad)} differ")
    return out


def added(new: dict, old: dict) -> list:
    """The arrays that only the new build writes, per case both have, as lines."""
    out = []
    for name in sorted(set(new["cases"]) & set(old["cases"])):
        extra = sorted(set(new["cases"][name]["arrays"]) - set(old["cases"][name]["arrays"]))
        if extra:
            out.append(f"{name}: {', '.join(extra)} added")
    return out


def on_threads(threads: int) -> None:
    """Every later kernel call on ``threads`` threads, whatever its Phase says."""
    run = _kernel.run_phase

    def threaded(state, params, progress):
        params.threads = threads
        return run(state, params, progress)

    _kernel.run_phase = threaded


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", help="write the digests here (JSON)")
    ap.add_argument("--compare", help="digests written by another build (JSON)")
    ap.add_argument("--threads", type=int, default=1,
                    help="every kernel call on this many threads (default 1)")
    a = ap.parse_args(argv)
    if a.threads != 1:
        on_threads(a.threads)
    result = run_all()
    if a.out:
        with open(a.out + ".tmp", "w") as fh:
            json.dump(result, fh, indent=1, sort_keys=True)
        os.replace(a.out + ".tmp", a.out)
    if a.compare:
        with open(a.compare) as fh:
            before = json.load(fh)
        diff = compare(result, before)
        for line in added(result, before) + diff:
            print(line)
        print("the same bits as" if not diff else "DIFFERENT from", a.compare)
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
