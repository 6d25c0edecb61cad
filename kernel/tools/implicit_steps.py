"""Sweeps per step and stress error against the step for the implicit scheme's variants, one
table row per run (docs/implicit.md, "The tangentially implicit variant"):

    python kernel/tools/implicit_steps.py --kv 2000 --ratios -1 1 \\
        --settings lagged:0.3 tangent:1 tangent:3:max_sweeps=10,fail_factor=inf

A setting is ``SCHEME:SAFETY[:SOLVER]``: SCHEME ``explicit``, ``lagged`` (the implicit scheme,
tangential force lagged) or ``tangent`` (the implicit scheme, ``solver.tangential =
implicit``); SAFETY the safety factor of the scheme's rule (eq. 10, or
floedem.implicit_time_step for both implicit ones); SOLVER ``key=value`` pairs of a
``solver:`` block (floedem.core.SolverSettings). Each kv's duration and interval are the
programme's (config/config.yaml, experiments.timing), e_c = 0.02 1/s, e_v = ratio * e_c, the
samples results/samples/relax/mu<mu>_N1000_seed<seed>.nc. The reference of each case is
the explicit scheme at ``--reference`` (default 0.05); the row ``floor`` is that reference from
positions scaled by 1 + 1e-12, against it (the sensitivity floor the errors are read against).
Errors (%, relative to the reference's mean stress, floedem.runs.stress_error): of the mean
stress, of sigma1' and of sigma1''s tangential-force part; e_fail the failing fraction's
signed change relative to the reference's failing fraction (the summary: its mean over the
cases, so a bias shows); kernel s is the kernel's own wall
time, cpu s the process time of the run (this process alone: read it on a loaded machine);
hstep the half-step check's change (with ``--step-check``), resid the largest final residual
of a step's solve (P*), flg the programme's flag.
``--out FILE`` also writes the rows as JSON lines; with more than one case (seeds x kv x
ratios x orientations) a summary per kv and setting follows. ``--cache FILE`` keeps the
references and floors (JSON lines, keyed by mu, kv, ratio, orientation, seed and the
reference's safety factor) and reuses them on the next call: the explicit scheme is bitwise
reproducible and kept bitwise unchanged by kernel changes (kernel/tools/simd_digests.py), so a
cached reference is the one the call would make; delete the file after a change that moves it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def timing(kv: float) -> dict:
    import yaml

    rows = yaml.safe_load(open(ROOT / "config" / "config.yaml"))["experiments"]["timing"]
    row = next(r for r in rows if float(r["kv"]) == kv)
    return dict(duration=float(row["duration"]), interval=float(row["interval"]))


def parse_setting(text: str) -> dict:
    """``tangent:3:max_sweeps=10,relaxation=1`` -> Experiment fields."""
    parts = text.split(":")
    scheme, sf = parts[0], float(parts[1])
    solver = {}
    for kv in (parts[2].split(",") if len(parts) > 2 and parts[2] else ()):
        k, v = kv.split("=")
        solver[k] = int(v) if k == "max_sweeps" else float(v)
    if scheme == "explicit":
        return dict(safety_factor=sf)
    if scheme not in ("lagged", "tangent"):
        raise SystemExit(f"setting {text!r}: the scheme must be explicit, lagged or tangent")
    solver["tangential"] = "implicit" if scheme == "tangent" else "lagged"
    return dict(scheme="implicit", safety_factor=sf, solver=solver)


def run(sample, base: dict, fields: dict, step_check: bool) -> dict:
    from floedem.analysis import yield_point
    from floedem.runs.experiment import Experiment, run_experiment

    exp = Experiment(**base, **fields, step_check=step_check)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.process_time()
        ds = run_experiment(sample, exp)
        cpu = time.process_time() - t
    p, a = yield_point(ds), ds.attrs
    return dict(sigma_c=p["sigma_c"], sigma_v=p["sigma_v"], tan=p["sigma_dev_tangential"],
                failing=float(p["failing_fraction"]),
                dt=float(a["dt"]), steps=int(a["steps"]),
                sweeps=float(a.get("solver_sweeps_mean", 0.0) or 0.0),
                kernel_s=float(a["wall_time_s"]), cpu_s=cpu, flagged=int(a["flagged"]),
                step_check=float(a.get("step_check_change", math.nan)),
                residual=float(a.get("solver_residual_max", 0.0) or 0.0))


class Cache:
    """References and floors by their inputs and the kernel version (``--cache``)."""

    def __init__(self, path):
        self.path, self.rows = path, {}
        if path and Path(path).exists():
            for text in open(path):
                row = json.loads(text)
                self.rows[row["key"]] = row["run"]

    def get(self, key: dict, make) -> dict:
        text = json.dumps(key, sort_keys=True)
        if text not in self.rows:
            self.rows[text] = make()
            if self.path:
                with open(self.path, "a") as f:
                    f.write(json.dumps(dict(key=text, run=self.rows[text])) + "\n")
        return self.rows[text]


def errors(r: dict, ref: dict) -> dict:
    from floedem.runs.stress_error import rel_errors, relative_to

    mean, dev = rel_errors(r["sigma_c"], r["sigma_v"], ref["sigma_c"], ref["sigma_v"])
    scale = 0.5 * (ref["sigma_c"] + ref["sigma_v"])
    tan = relative_to(abs(r["tan"] - ref["tan"]), scale)
    # the failing fraction relative to its own reference value (not to the mean stress)
    fail = relative_to(r["failing"] - ref["failing"], ref["failing"])
    return dict(err_mean=100 * float(mean), err_dev=100 * float(dev), err_tan=100 * float(tan),
                err_fail=100 * float(fail))


# the table's columns: (row key, heading, width, format)
COLUMNS = (("kv", "kv", 6, "g"), ("ratio", "ratio", 5, "g"), ("setting", "setting", -44, ""),
           ("sf", "sf", 5, "g"), ("dt", "dt", 9, ".3g"), ("steps", "steps", 7, "d"),
           ("sweeps", "sweeps", 6, ".1f"), ("kernel_s", "kern_s", 7, ".3f"),
           ("cpu_s", "cpu_s", 6, ".2f"), ("err_mean", "e_mean%", 7, ".3f"),
           ("err_dev", "e_dev%", 7, ".3f"), ("err_tan", "e_tan%", 7, ".3f"),
           ("err_fail", "e_fail%", 7, "+.2f"),
           ("step_check", "hstep", 7, ".4f"), ("residual", "resid", 7, ".3g"),
           ("flagged", "flg", 3, "d"))


def line(row=None) -> str:
    """One row of the table, or its heading."""
    cells = []
    for key, head, width, fmt in COLUMNS:
        align = "<" if width < 0 else ">"
        cells.append(f"{head if row is None else format(row[key], fmt):{align}{abs(width)}}")
    return " ".join(cells)


def main(argv=None) -> int:
    from floedem.data import io

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kv", type=float, nargs="+", default=[2000.0])
    ap.add_argument("--ratios", type=float, nargs="+", default=[-1.0, 1.0])
    ap.add_argument("--settings", nargs="+", required=True)
    ap.add_argument("--reference", type=float, default=0.05,
                    help="safety factor of the explicit reference (eq. 10)")
    ap.add_argument("--mu", type=float, default=0.5)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--orientations", nargs="+", default=["x"], choices=["x", "y"])
    ap.add_argument("--samples", default=str(ROOT / "results" / "samples" / "relax"))
    ap.add_argument("--no-floor", action="store_true", help="skip the perturbed reference")
    ap.add_argument("--step-check", action="store_true",
                    help="the settings' runs with the half-step check, as the programme runs "
                         "them (its change: column hstep; flagged as the programme flags)")
    ap.add_argument("--out", default=None)
    ap.add_argument("--cache", default=None,
                    help="JSON lines of references and floors, read and extended")
    a = ap.parse_args(argv)
    cache = Cache(a.cache)
    out = open(a.out, "w") if a.out else None
    print(line(), flush=True)
    cases = [(seed, kv, ratio, o) for seed in a.seeds for kv in a.kv for ratio in a.ratios
             for o in a.orientations]
    rows = []
    for seed, kv, ratio, orientation in cases:
        sample = io.read_sample(f"{a.samples}/mu{a.mu:g}_N1000_seed{seed}.nc")
        state = sample.state.copy()
        state.x = state.x * (1.0 + 1e-12)
        perturbed = dataclasses.replace(sample, state=state)
        base = dict(mu=a.mu, kv=kv, e_c=0.02, e_v=0.02 * ratio, orientation=orientation,
                    **timing(kv))
        key = dict(seed=seed, **base, reference=a.reference)
        ref = cache.get(dict(key, what="reference"),
                        lambda: run(sample, base, dict(safety_factor=a.reference), False))
        todo = [] if a.no_floor else [("floor", perturbed, dict(safety_factor=a.reference))]
        todo += [(s, sample, parse_setting(s)) for s in a.settings]
        for name, smp, fields in todo:
            if name == "floor":
                r = cache.get(dict(key, what="floor"), lambda: run(smp, base, fields, False))
            else:
                r = run(smp, base, fields, a.step_check)
            row = dict(seed=seed, orientation=orientation, kv=kv, ratio=ratio, setting=name,
                       sf=fields["safety_factor"],
                       **{k: r[k] for k in ("dt", "steps", "sweeps", "kernel_s", "cpu_s",
                                            "flagged", "step_check", "residual")},
                       **errors(r, ref))
            rows.append(row)
            print(line(row), flush=True)
            if out:
                out.write(json.dumps(row) + "\n")
                out.flush()
    if len(cases) > 1:
        print("\nper kv and setting, over the cases: largest errors (%), flagged, mean cpu s")
        for kv in a.kv:
            for name in (["floor"] if not a.no_floor else []) + list(a.settings):
                g = [r for r in rows if r["kv"] == kv and r["setting"] == name]
                print(f"{kv:>6g} {name:<44} e_mean {max(r['err_mean'] for r in g):6.3f} "
                      f"e_dev {max(r['err_dev'] for r in g):6.3f} "
                      f"e_tan {max(r['err_tan'] for r in g):6.3f} "
                      f"e_fail mean {np.mean([r['err_fail'] for r in g]):+6.2f} "
                      f"flagged {sum(r['flagged'] for r in g):2d}/{len(g)} "
                      f"cpu_s {np.mean([r['cpu_s'] for r in g]):6.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
