"""Every kv = 2000 run of the programme with one scheme setting, one JSON line per run: how the
kv = 2000 default was chosen (docs/implicit.md, "The programme's defaults").

    python kernel/tools/kv2000_settings.py SETTING --samples results/samples/relax --out runs.jsonl
    python kernel/tools/kv2000_settings.py --compare runs_implicit.jsonl runs_explicit.jsonl

SETTING is a name of :data:`SETTINGS`. The runs are the damping set's sweep and the divergence
set's rates (mu = 0.5, e_c = 0.02, 0.03 s, both orientations, seeds 1-3, N = 1000) from the
programme's relaxed samples (``snakemake -j2`` makes them). ``--compare`` prints, for the first
file against the second (the reference), the largest errors of the mean stress and of sigma1'
(:func:`floedem.runs.stress_error.rel_errors`), the runs past 1%, the flags and the largest
half-step change.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import warnings

import numpy as np

# each setting: Experiment fields, the solver's as a solver: block (floedem.core.SolverSettings)
FIVE_SWEEPS = dict(tolerance=1e-3, max_sweeps=5, relaxation=1.0, fail_factor=math.inf)
SETTINGS = {
    "explicit0.3": dict(safety_factor=0.3, step_check=False),
    "explicit0.1": dict(safety_factor=0.1, step_check=False),
    "implicit0.3": dict(scheme="implicit", safety_factor=0.3),  # the solver's defaults
    "implicit0.3_s5": dict(scheme="implicit", safety_factor=0.3, solver=FIVE_SWEEPS),
    "implicit0.6_s5": dict(scheme="implicit", safety_factor=0.6, solver=FIVE_SWEEPS),
}
# the tangentially implicit variant (solver.tangential = implicit, docs/implicit.md) at
# safety factors of floedem.implicit_time_step past 1, a fixed number of sweeps
# to the default tolerance at omega = 1 (at the default 1.4 its sweeps can stall, docs/implicit.md)
SETTINGS["tangent0.3_w1"] = dict(scheme="implicit", safety_factor=0.3,
                                 solver=dict(tangential="implicit", relaxation=1.0))
for _sf, _sweeps in ((0.5, 5), (0.5, 10), (0.7, 10), (1, 10), (2, 10), (2, 20), (3, 10), (3, 20),
                     (5, 10), (10, 10), (10, 20)):
    SETTINGS[f"tangent{_sf}_s{_sweeps}"] = dict(
        scheme="implicit", safety_factor=float(_sf),
        solver=dict(max_sweeps=_sweeps, fail_factor=math.inf, tangential="implicit"))
E_V = (0.02, 0.01, 0.005, 0.0, -0.01, -0.02, -0.03, -0.04, -0.05, -0.076, -0.10)


def run(setting: str, samples: str, out: str) -> None:
    from floedem.data import io
    from floedem.analysis import yield_point
    from floedem.runs.checks import chatter_statistic
    from floedem.runs.experiment import Experiment, run_experiment

    with open(out, "w") as f:
        for seed in (1, 2, 3):
            sample = io.read_sample(f"{samples}/mu0.5_N1000_seed{seed}.nc")
            for e_v in E_V:
                for orientation in ("x", "y"):
                    exp = Experiment(mu=0.5, kv=2000.0, e_c=0.02, e_v=e_v,
                                     orientation=orientation, duration=0.03, interval=0.002,
                                     **SETTINGS[setting])
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        ds = run_experiment(sample, exp)
                    p, a = yield_point(ds), ds.attrs
                    f.write(json.dumps(dict(
                        seed=seed, e_v=e_v, orientation=orientation, sigma_c=float(p["sigma_c"]),
                        sigma_v=float(p["sigma_v"]), steps=int(a["steps"]),
                        kernel_s=float(a["wall_time_s"]), flagged=int(a["flagged"]),
                        step_check_change=float(a.get("step_check_change", math.nan)),
                        chatter=chatter_statistic(ds))) + "\n")


def compare(runs: str, reference: str) -> str:
    from floedem.runs.stress_error import rel_errors

    def load(path):
        return {(r["seed"], r["e_v"], r["orientation"]): r for r in map(json.loads, open(path))}

    a, b = load(runs), load(reference)
    keys = sorted(set(a) & set(b))
    mean, dev = rel_errors([a[k]["sigma_c"] for k in keys], [a[k]["sigma_v"] for k in keys],
                           [b[k]["sigma_c"] for k in keys], [b[k]["sigma_v"] for k in keys])
    err = np.maximum(mean, dev)
    return (f"{len(keys)} runs: largest error mean stress {100 * mean.max():.2f}%, sigma1' "
            f"{100 * dev.max():.2f}%, past 1%: {int((err > 0.01).sum())}, flagged: "
            f"{sum(a[k]['flagged'] for k in keys)}, largest half-step change "
            f"{np.nanmax([a[k]['step_check_change'] for k in keys]):.4f}, kernel s per run "
            f"{np.mean([a[k]['kernel_s'] for k in keys]):.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("setting", nargs="?", choices=sorted(SETTINGS))
    ap.add_argument("--samples", default="results/samples/relax")
    ap.add_argument("--out", default=None, help="JSON lines (default: <setting>.jsonl)")
    ap.add_argument("--compare", nargs=2, metavar=("RUNS", "REFERENCE"))
    args = ap.parse_args(argv)
    if args.compare:
        print(compare(*args.compare))
    elif args.setting:
        run(args.setting, args.samples, args.out or f"{args.setting}.jsonl")
    else:
        ap.error("give a setting or --compare")
    return 0


if __name__ == "__main__":
    sys.exit(main())
