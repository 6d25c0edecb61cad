"""Every kind of netCDF file the programme writes (samples, experiments of either scheme,
yield curves, and one cheap file of each study: a convergence case, the combined
run-time-against-error file, a limit job's runs, the model sensitivity's per-run values) passes the IOOS compliance checker against CF-1.8, the Conventions the files
declare, with no error (high priority): integers as int32 (CF-1.8 has no int64), no fill value
on a coordinate variable; every writer goes through :func:`floedem.data.io.write_atomic`,
which stores integers so."""

import json

import numpy as np
import pytest
import xarray as xr

from floedem.data import io


def cf_errors(path, tmp_path) -> list:
    """The checker's high-priority messages for the file at ``path`` (its warnings, such as a
    missing ``history``, are not errors)."""
    from compliance_checker.runner import CheckSuite, ComplianceChecker

    CheckSuite.load_all_available_checkers()
    report = tmp_path / "cf.json"
    ComplianceChecker.run_checker(str(path), ["cf:1.8"], 0, "normal",
                                  output_filename=str(report), output_format="json")
    result = json.loads(report.read_text())["cf:1.8"]
    return [msg for item in result["high_priorities"] for msg in item["msgs"]]


def _experiment(sample, tmp_path, **kw):
    from floedem.runs.experiment import Experiment, run_experiment

    ds = run_experiment(sample, Experiment(e_v=-0.02, duration=0.004, interval=0.002, **kw))
    return io.write_atomic(ds, tmp_path / "run.nc")


def _yield_curve(sample, tmp_path):
    from floedem.analysis import assemble

    run = _experiment(sample, tmp_path)
    return io.write_atomic(assemble([run], "damping", "kv"), tmp_path / "damping.nc",
                           inputs=[run])


_BASE = dict(mu=0.5, kv=100.0, e_c=0.02, e_v=-0.02, orientation="x", duration=0.004,
             interval=0.002, margin=0.1)


def _convergence_case(sample, tmp_path):
    """A case of the run-time-against-error study (two safety factors, a perturbed twin)."""
    from floedem.studies.convergence import CaseSettings, run_case

    ds = run_case(sample, dict(_BASE), CaseSettings(
        safety_factors=(0.1, 0.2), perturbations=(1e-12,), perturbation_safety_factor=0.2,
        step_check_windows=(1.0, 0.2)))
    return io.write_atomic(ds, tmp_path / "case.nc")


def _runtime_vs_error(sample, tmp_path):
    """The study's combined file (rule runtime_vs_error), of one case."""
    from floedem.studies.convergence import combine

    case = _convergence_case(sample, tmp_path)
    return io.write_atomic(combine([io.open_dataset(case)], 100), tmp_path / "rve.nc",
                           inputs=[case])


def _limit_runs(sample, tmp_path):
    """One job's runs of the infinite-viscosity limit (rule limit_implicit)."""
    from floedem.studies.limit import LimitStudy, run_set

    study = LimitStudy(ratios=(-1.0,), seeds=(1,), kv=(2000.0, 1e4, 1e5), duration=0.004,
                       long_duration=0.004)
    return io.write_atomic(run_set(sample, study, [(2000.0, -1.0)], "implicit"),
                           tmp_path / "limit.nc")


def _model_sensitivity(tmp_path):
    """The model-sensitivity study's per-run values (rule model_sensitivity), from two
    variants of synthetic runs (its writer is the study's own)."""
    from floedem.studies import sensitivity as sens
    from test_sensitivity import PSTAR, variant_dataset

    base = [np.random.default_rng(5).uniform(1, 2, (3, 2, 3)) * PSTAR for _ in range(4)]
    variants = {"default": variant_dataset(*base),
                "inertia_factor=2": variant_dataset(*[b * 1.1 for b in base])}
    table, per_run = sens.summarize(variants, stress_arm=False)
    sens.write(table, per_run, tmp_path / "ms.csv", tmp_path / "ms.nc", inputs=[])
    return tmp_path / "ms.nc"


KINDS = {
    "sample fill": lambda st, p: io.write_sample(st["fill"], p / "fill.nc"),
    "sample relax": lambda st, p: io.write_sample(st["relax"], p / "relax.nc"),
    "experiment explicit, snapshot": lambda st, p: _experiment(st["relax"], p,
                                                               snapshot_times=(0.002,)),
    "experiment implicit, records": lambda st, p: _experiment(
        st["relax"], p, kv=2000.0, safety_factor=3.0, scheme="implicit", record_intervals=(0, -1),
        solver={"tangential": "implicit", "max_sweeps": 10, "fail_factor": float("inf")}),
    "yield curve": lambda st, p: _yield_curve(st["relax"], p),
    "study: convergence case": lambda st, p: _convergence_case(st["relax"], p),
    "study: runtime_vs_error": lambda st, p: _runtime_vs_error(st["relax"], p),
    "study: limit runs": lambda st, p: _limit_runs(st["relax"], p),
    "study: model sensitivity": lambda st, p: _model_sensitivity(p),
}


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_of_file_is_cf_1_8(kind, small_stages, tmp_path):
    path = KINDS[kind](small_stages, tmp_path)
    assert cf_errors(path, tmp_path) == []


def test_int64_is_written_as_int32_and_beyond_it_refused(tmp_path):
    ds = xr.Dataset({"n": ("k", np.array([1, 2], dtype=np.int64)),
                     "u": ("k", np.array([1, 2], dtype=np.uint32))},
                    coords={"k": np.arange(2, dtype=np.int64), "x": ("k", [0.5, 1.5])})
    back = io.open_dataset(io.write_atomic(ds, tmp_path / "a.nc"))
    assert {k: back[k].dtype for k in ("n", "u", "k")} == dict.fromkeys(("n", "u", "k"),
                                                                          np.int32)
    assert back["n"].values.tolist() == [1, 2]
    ds["n"] = ("k", np.array([1, 2**40], dtype=np.int64))
    with pytest.raises(ValueError, match="variable 'n': values beyond int32"):
        io.write_atomic(ds, tmp_path / "b.nc")
