"""The implicit scheme's benchmark (docs/implicit.md): ``python -m floedem.bench.implicit``.

One relaxed sample (``floedem.runs.samples.prepare``, N disks, mu, seed) runs each kv and
strain-rate ratio twice: with the implicit scheme at the given step and solver settings, and
with the explicit scheme at a small safety factor (the converged reference). The error
measures are those of the run-time-against-error study, both relative to the reference's
mean stress p = (sigma_c + sigma_v) / 2 of the yield-curve point (the mean of the interval
averages after the first): ``rel_error_mean`` = |d p| / p and ``rel_error_dev`` =
|d sigma1'| / p, sigma1' = (sigma_c - sigma_v) / 2 (sigma1' itself is near zero in isotropic
convergence). ``kernel_s`` is the kernel's wall time (``wall_time_s``), ``cpu_s`` the
process time of the same call (less sensitive to a busy machine); ``iterations_per_step``
the mean projected Gauss-Seidel sweeps per step. The last line printed is one JSON object
(written also to ``--output`` if given), the fields of ``results/benchmarks/implicit.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from typing import Sequence

from ..core import EXPLICIT, IMPLICIT, SolverSettings
from ..data import io
from ..runs import samples
from ..analysis import yield_point
from ..runs.checks import ChatterWarning, SlipWarning, slip_statistic
from ..runs.experiment import Experiment, run_experiment


def run(sample: io.Sample, exp: Experiment) -> dict:
    """One experiment's cost and yield-curve point."""
    t0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ChatterWarning)
        warnings.simplefilter("ignore", SlipWarning)
        ds = run_experiment(sample, exp)
    cpu = time.process_time() - t0
    p = yield_point(ds)
    a = ds.attrs
    return dict(kernel_s=float(a["wall_time_s"]), cpu_s=cpu, steps=int(a["steps"]),
                dt=float(a["dt"]), iterations_per_step=float(a["solver_sweeps_mean"]),
                iterations_max=int(a["solver_sweeps_max"]),
                residual_max=float(a["solver_residual_max"]),
                mean=0.5 * (p["sigma_c"] + p["sigma_v"]), dev=p["sigma_dev"],
                failing_fraction=p["failing_fraction"], slip=slip_statistic(ds),
                slip_flagged=int(a.get("slip_flagged", 0)))


def errors(ref: dict, got: dict) -> dict:
    """The error measures of a run against the reference (both relative to its mean stress)."""
    p = ref["mean"]
    return dict(rel_error_mean=abs(got["mean"] - p) / p, rel_error_dev=abs(got["dev"] - ref["dev"]) / p,
                rel_error_failing=abs(got["failing_fraction"] - ref["failing_fraction"])
                / ref["failing_fraction"] if ref["failing_fraction"] > 0 else math.nan)


def compare(sample: io.Sample, kv: float, ratio: float, implicit: dict, reference_sf: float,
            duration: float, interval: float, mu: float) -> dict:
    base = dict(mu=mu, kv=kv, e_c=0.02, e_v=0.02 * ratio, duration=duration,
                interval=interval)
    ref = run(sample, Experiment(**base, safety_factor=reference_sf))
    got = run(sample, Experiment(**base, scheme=IMPLICIT, **implicit))
    return dict(
        kv=kv, ratio=ratio, kernel_s=got["kernel_s"], cpu_s=got["cpu_s"], steps=got["steps"],
        dt=got["dt"], iterations_per_step=got["iterations_per_step"],
        iterations_max=got["iterations_max"], residual_max=got["residual_max"],
        **errors(ref, got), slip=got["slip"], slip_flagged=got["slip_flagged"],
        reference_kernel_s=ref["kernel_s"], reference_cpu_s=ref["cpu_s"],
        reference_steps=ref["steps"], reference_safety_factor=reference_sf)


# the settings the scan tries (``--scan``): explicit at its safety factors (eq. 10), implicit
# at safety factors of floedem.implicit_time_step with a fixed sweep count (omega 1) or a
# tolerance (1e-3 P*, omega 1.4)
SCAN_EXPLICIT = (0.2, 0.3, 0.5)
SCAN_IMPLICIT = (0.5, 0.6, 0.8)
SCAN_SOLVERS = {"3 sweeps": SolverSettings(max_sweeps=3, relaxation=1.0, fail_factor=math.inf),
                "5 sweeps": SolverSettings(max_sweeps=5, relaxation=1.0, fail_factor=math.inf),
                "tol 1e-3": SolverSettings(tolerance=1e-3, max_sweeps=200, relaxation=1.4,
                                           fail_factor=100.0)}


def scan(sample: io.Sample, kv: float, ratios, duration: float, interval: float, mu: float,
         reference_sf: float, tolerance: float = 0.01) -> list:
    """Every scheme, step and solver setting of the scan at one kv, against one explicit
    reference per ratio: per setting the largest error over the ratios in each measure, the
    summed process time, and whether it meets ``tolerance`` in both (and is unflagged)."""
    refs = {}
    for r in ratios:
        refs[r] = run(sample, Experiment(mu=mu, kv=kv, e_c=0.02, e_v=0.02 * r, duration=duration,
                                         interval=interval, safety_factor=reference_sf))
    settings = [(EXPLICIT, f"sf {sf:g}", dict(safety_factor=sf)) for sf in SCAN_EXPLICIT]
    settings += [(IMPLICIT, f"sf {sf:g}, {name}", dict(scheme=IMPLICIT, safety_factor=sf, solver=kw))
                 for sf in SCAN_IMPLICIT for name, kw in SCAN_SOLVERS.items()]
    rows = []
    for scheme, label, kw in settings:
        got = {r: run(sample, Experiment(mu=mu, kv=kv, e_c=0.02, e_v=0.02 * r, duration=duration,
                                         interval=interval, **kw)) for r in ratios}
        err = [errors(refs[r], got[r]) for r in ratios]
        row = dict(kv=kv, scheme=scheme, setting=label, steps=got[ratios[0]]["steps"],
                   cpu_s=sum(g["cpu_s"] for g in got.values()),
                   kernel_s=sum(g["kernel_s"] for g in got.values()),
                   rel_error_mean=max(e["rel_error_mean"] for e in err),
                   rel_error_dev=max(e["rel_error_dev"] for e in err),
                   flagged=int(any(g["slip_flagged"] for g in got.values())))
        row["meets"] = int(row["rel_error_mean"] <= tolerance and row["rel_error_dev"] <= tolerance
                           and not row["flagged"])
        rows.append(row)
        print(f"kv {kv:g} {scheme} {label}: {row['steps']} steps, cpu {row['cpu_s']:.3f} s, "
              f"error mean {100 * row['rel_error_mean']:.3f}%, dev "
              f"{100 * row['rel_error_dev']:.3f}%{'' if row['meets'] else ' (misses)'}",
              file=sys.stderr, flush=True)
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    d = Experiment()
    ap = argparse.ArgumentParser(prog="python -m floedem.bench.implicit", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kv", type=float, action="append", help="repeatable (default 2000)")
    ap.add_argument("--ratio", type=float, action="append",
                    help="e_v / e_c, repeatable (default -1 and 1)")
    ap.add_argument("--n", type=int, default=1000, help="disks of the sample")
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--duration", type=float, default=0.03)
    ap.add_argument("--interval", type=float, default=0.002)
    ap.add_argument("--safety-factor", type=float, default=0.6,
                    help="of floedem.implicit_time_step")
    ap.add_argument("--solver-tolerance", type=float, default=d.solver.tolerance)
    ap.add_argument("--solver-max-sweeps", type=int, default=5)
    ap.add_argument("--solver-relaxation", type=float, default=1.0)
    ap.add_argument("--solver-fail-factor", type=float, default=math.inf)
    ap.add_argument("--reference-safety-factor", type=float, default=0.05,
                    help="of eq. (10), the explicit reference")
    ap.add_argument("--scan", action="store_true",
                    help="instead: every scheme, step and solver setting of SCAN_* per kv, "
                         "the fastest meeting 1%% on both measures")
    ap.add_argument("--output", help="also write the JSON object to this file")
    a = ap.parse_args(argv)
    prep = samples.Preparation(n_disks=a.n)
    sample = samples.prepare(prep, a.mu, a.seed)
    implicit = dict(safety_factor=a.safety_factor,
                    solver=SolverSettings(tolerance=a.solver_tolerance, max_sweeps=a.solver_max_sweeps,
                                          relaxation=a.solver_relaxation,
                                          fail_factor=a.solver_fail_factor))
    if a.scan:
        rows = [r for kv in a.kv or [2000.0]
                for r in scan(sample, kv, a.ratio or [-1.0, 1.0], a.duration, a.interval, a.mu,
                              a.reference_safety_factor)]
        out = dict(n_disks=a.n, mu=a.mu, seed=a.seed, duration=a.duration, interval=a.interval,
                   scan=rows)
        if a.output:
            io.write_json_atomic(out, a.output)
        print(json.dumps(out))
        return 0
    rows = []
    for kv in a.kv or [2000.0]:
        for ratio in a.ratio or [-1.0, 1.0]:
            r = compare(sample, kv, ratio, implicit, a.reference_safety_factor, a.duration,
                        a.interval, a.mu)
            rows.append(r)
            print(f"kv {kv:g} ratio {ratio:+g}: implicit {r['kernel_s']:.3f} s ({r['cpu_s']:.3f} "
                  f"s cpu), {r['steps']} steps, {r['iterations_per_step']:.2f} sweeps per step; "
                  f"error mean {100 * r['rel_error_mean']:.3f}%, dev "
                  f"{100 * r['rel_error_dev']:.3f}%; explicit reference "
                  f"{r['reference_kernel_s']:.2f} s, {r['reference_steps']} steps",
                  file=sys.stderr, flush=True)
    flat = dict(safety_factor=implicit["safety_factor"], **implicit["solver"].flat())
    settings = {k: ("inf" if isinstance(v, float) and math.isinf(v) else v)  # strict JSON
                for k, v in flat.items()}
    out = dict(n_disks=a.n, mu=a.mu, seed=a.seed, duration=a.duration, interval=a.interval,
               implicit=settings, runs=rows)
    if a.output:
        io.write_json_atomic(out, a.output)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
