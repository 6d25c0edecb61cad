"""Every kind of netCDF file the programme writes (samples, experiments of either scheme,
yield curves) passes the IOOS compliance checker against CF-1.8, the Conventions the files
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


KINDS = {
    "sample fill": lambda st, p: io.write_sample(st["fill"], p / "fill.nc"),
    "sample relax": lambda st, p: io.write_sample(st["relax"], p / "relax.nc"),
    "experiment explicit, snapshot": lambda st, p: _experiment(st["relax"], p,
                                                               snapshot_times=(0.002,)),
    "experiment implicit, records": lambda st, p: _experiment(
        st["relax"], p, kv=2000.0, safety_factor=3.0, scheme="implicit", record_intervals=(0, -1),
        solver={"tangential": "implicit", "max_sweeps": 10, "fail_factor": float("inf")}),
    "yield curve": lambda st, p: _yield_curve(st["relax"], p),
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
