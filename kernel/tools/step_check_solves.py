"""The half-step check of stored implicit experiments, with the run's own solver and with its
solves run to tolerance: how much of a check's change is the capped solve's rather than the
step's (docs/implicit.md, "The half-step check and the solve")?

    python kernel/tools/step_check_solves.py results/experiments/sweep/mu0.5_kv2000_N1000_seed9/ev-0.02_y.nc ...

Each experiment is rerun from its sample (``sample_file``) with its stored settings (the same
bits as the file's arrays, the check off), then the check (floedem.runs.step_check) runs twice
from its final state: with the run's solver, which gives the stored ``step_check_change``
again, and with tolerance ``--tolerance`` (P*) and at most ``--max-sweeps`` sweeps, which
leaves the step's own error. One line per file: the stored change, the two changes and their
wall times.
"""

from __future__ import annotations

import argparse
import dataclasses

from floedem.core import SolverSettings
from floedem.data import io
from floedem.runs.experiment import Experiment, point_mean_stress, run_experiment_state
from floedem.runs.step_check import half_step_check

KEPT = {f.name for f in dataclasses.fields(Experiment)} - {
    "solver", "model", "step_check", "threads", "snapshot_times", "record_intervals"}


def rerun(path):
    """The stored experiment's Experiment, its dataset again and its final state."""
    a = io.open_dataset(path).attrs
    solver = {k[len("solver_"):]: a[k] for k in a
              if k.startswith("solver_") and k[len("solver_"):] in SolverSettings.names()}
    model = {k[len("model_"):]: a[k].item() if hasattr(a[k], "item") else a[k]
             for k in a if k.startswith("model_")}
    model = {k: bool(v) if isinstance(v, int) else v for k, v in model.items()}
    exp = Experiment(**{k: a[k] for k in KEPT if k in a}, solver=solver, model=model,
                     step_check=False)
    ds, state = run_experiment_state(io.read_sample(a["sample_file"]), exp)
    return a, exp, ds, state


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", help="experiment files of the implicit scheme")
    parser.add_argument("--tolerance", type=float, default=1e-6, help="P* (default 1e-6)")
    parser.add_argument("--max-sweeps", type=int, default=2000)
    args = parser.parse_args(argv)
    for path in args.files:
        a, exp, ds, state = rerun(path)
        phase = exp.phase()
        tight = dataclasses.replace(phase, solver=SolverSettings.of(
            phase.solver, tolerance=args.tolerance, max_sweeps=args.max_sweeps,
            fail_factor=float("inf")))
        out = []
        for ph in (phase, tight):
            c = half_step_check(state, ph, ds.attrs["dt"], ds.attrs["dt_limit"],
                                ds.attrs["interval_steps"], exp.orientation,
                                mean_stress=point_mean_stress(ds))
            out.append(f"{c['step_check_change']:.5f} ({c['step_check_wall_s']:.2f} s)")
        print(f"{path}: stored {a['step_check_change']:.5f}, flagged {a['flagged']}; "
              f"the run's solver {out[0]}; to tolerance {out[1]}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
