"""The readings of the model on the friction set (floedem.studies.readings): the sphere masses,
what each reading changes, a small friction set run per reading and its table, the
recalibration rule and its check. The kernel's readings themselves: tests/test_kernel_readings.py."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from floedem.core import EXPLICIT, Model
from floedem.runs import samples
from floedem.runs.experiment import Experiment
from floedem.studies import readings as rd
from floedem.studies import sensitivity as sens


def test_sphere_masses_keep_the_mean_mass(small_stages):
    state = small_stages["relax"].state
    out = rd.sphere_masses(state)
    assert np.mean(out.mass) == pytest.approx(np.mean(state.mass), rel=1e-12)
    np.testing.assert_allclose(out.mass / out.radius ** 3, out.mass[0] / out.radius[0] ** 3,
                               rtol=1e-12)
    np.testing.assert_allclose(out.inertia, 0.4 * out.mass * out.radius ** 2, rtol=1e-15)
    assert np.array_equal(state.mass, np.pi * state.radius ** 2)  # the input is untouched
    assert out.mass.min() < state.mass.min()  # the lightest disks lighter: a smaller step


def test_each_reading_changes_one_thing():
    exp = Experiment(scheme="implicit", safety_factor=5.0, solver=dict(tangential="implicit"))
    assert rd.READINGS["default"].experiment(exp) == exp
    assert rd.READINGS["no_rotation"].experiment(exp).model == Model(rotation=False)
    assert rd.READINGS["cap_previous"].experiment(exp).model == Model(coulomb_cap="previous")
    assert rd.READINGS["ut_no_space"].experiment(exp).model == Model(tangential_space=False)
    assert rd.READINGS["ut_no_space"].contradicts == "eq. (3)"
    step = rd.READINGS["eq10_step"].experiment(exp)
    assert (step.scheme, step.safety_factor, step.model) == (EXPLICIT, 1.0, Model())
    assert rd.READINGS["sphere_mass"].experiment(exp) == exp
    assert {n for n, r in rd.READINGS.items() if r.masses == "sphere"} == {"sphere_mass"}


def test_names_and_config():
    assert rd.split_name("no_rotation") == ("no_rotation", False)
    assert rd.split_name("cap_previous_recalibrated") == ("cap_previous", True)
    with pytest.raises(ValueError, match="unknown reading variant"):
        rd.split_name("spin")
    s = sens.Sensitivity.from_config({"recalibrate": [{"reading": "eq10_step",
                                                       "stop_pressure": [0.03, 0.04]}]})
    assert s.reading_variants() == ["default", *s.readings, "eq10_step_recalibrated"]
    assert s.recalibrate == {"eq10_step": (0.03, 0.04)}
    for change, message in ((dict(readings=("spin",)), "unknown reading 'spin'"),
                            (dict(readings=("no_rotation",), recalibrate={"eq10_step": [0.03, 0.04]}),
                             "not one of sensitivity.readings"),
                            (dict(recalibration_threshold=0.0), "recalibration_threshold"),
                            (dict(recalibrate={"eq10_step": [0.03]}), "recalibrate.eq10_step"),
                            (dict(recalibrate={"spin": [0.03, 0.04]}), "unknown reading 'spin'"),
                            (dict(recalibrate="eq10_step"), "must map readings")):
        with pytest.raises(ValueError, match=message):
            sens.Sensitivity(**{**dataclasses.asdict(sens.Sensitivity()), **change}).validate()
    for bad in (["eq10_step"], [{"reading": "eq10_step"}],
                [{"reading": "eq10_step", "stop_pressure": [0.03, 0.04]}] * 2):
        with pytest.raises(ValueError, match="sensitivity.recalibrate"):
            sens.Sensitivity.from_config({"recalibrate": bad})


@pytest.fixture(scope="module")
def small_sets(small_prep, small_stages):
    """The default and the no-rotation reading on a small friction set: two mu, one seed."""
    by = {(0.5, 1): small_stages["relax"],
          (1.0, 1): samples.prepare_stage("relax", small_prep, 1.0, 1, small_stages["compact"])}
    exp = Experiment(duration=0.006, interval=0.002, e_v=-0.02)
    exps = {mu: dataclasses.replace(exp, mu=mu) for mu in (0.5, 1.0)}
    e_v = (0.02, 0.01, 0.0, -0.01, -0.02)
    return {name: rd.run_friction_set(by, exps, e_v, ("x", "y"), name)
            for name in ("default", "no_rotation", "sphere_mass")}


def test_friction_set_runs_every_rate_and_the_table_reads_them(small_sets):
    yc = small_sets["default"]
    assert list(yc["mu"].values) == [0.5, 1.0]
    assert yc.attrs["n_experiments"] == 20 and yc.attrs["kernel_seconds"] > 0
    assert yc.attrs["model_rotation"] == 1 and small_sets["no_rotation"].attrs["model_rotation"] == 0
    table = rd.reading_table(small_sets, {}, n_boot=20)
    assert len(table) == 6 and set(table.reading) == set(small_sets)
    base = table[table.reading == "default"]
    np.testing.assert_array_equal(base.delta_total, 0.0)
    for row in table.itertuples():
        assert row.paired and not row.recalibrated
        assert row.sigma1_dev_total == pytest.approx(row.sigma1_dev_normal
                                                     + row.sigma1_dev_tangential, rel=1e-12)
        assert row.tangential_share == pytest.approx(row.sigma1_dev_tangential
                                                     / row.sigma1_dev_total)
        assert math.isfinite(row.ellipse_aspect_ratio) and row.kernel_seconds > 0
    paper = table.set_index(["reading", "mu"]).paper_tangential_share
    assert paper["default", 0.5] == pytest.approx(0.84 / 6.90)
    moved = table[table.reading != "default"].delta_tangential.abs()
    assert np.all(moved > 0)  # each reading changes the tangential part
    combined = rd.combined(pd.DataFrame({"variant": ["default"], "flagged": [False]}), table,
                           sens.TABLE_COLUMNS, 0.5)
    assert tuple(combined.columns) == sens.TABLE_COLUMNS and len(combined) == 7
    assert combined.mu.iloc[0] == 0.5 and combined.reading.iloc[0] == ""


def _rows(deltas):
    return pd.DataFrame([dict(reading=r, mu=0.5, recalibrated=False, delta_total=d,
                              delta_total_se=se) for r, (d, se) in deltas.items()])


def test_which_readings_need_recalibration():
    table = _rows({"default": (0.0, 0.0), "no_rotation": (0.5, 0.1), "eq10_step": (0.1, 0.1),
                   "ut_no_space": (-0.3, 0.1)})
    assert rd.needing_recalibration(table, 0.5, 2.0) == ["no_rotation", "ut_no_space"]
    rd.check_recalibrated(table, ["no_rotation", "ut_no_space"], 0.5, 2.0)
    with pytest.raises(ValueError, match="ut_no_space -0.300.*sensitivity.recalibrate"):
        rd.check_recalibrated(table, ["no_rotation"], 0.5, 2.0)


def test_recalibration_finds_the_target(small_prep, monkeypatch):
    """The calibration's machinery on one reading: the chosen stop_pressure's confirming run
    is in the table, its value the rounded root of the fit through the scan."""
    exp = Experiment(duration=0.004, interval=0.002, e_v=-0.02)
    scan = (0.03, 0.04, 0.05)
    runs = {}

    def run_variant(prep, mu, seeds, e, start=None):  # a stress rising with stop_pressure
        runs[prep.stop_pressure] = e.model
        import xarray as xr
        value = 100.0 * prep.stop_pressure + 3.0
        ds = xr.Dataset({k: (("seed", "orientation"), np.full((1, 2), value * f))
                         for k, f in (("dev_pure_shear", 1.0), ("dev_pure_shear_normal", 0.8),
                                      ("dev_pure_shear_tangential", 0.2))})
        for k in ("pressure_isotropic", "area_fraction", "coordination",
                  "coordination_no_rattlers", "overlap_mean", "overlap_max"):
            ds[k] = (("seed",), np.full(1, 0.01))
        ds["flagged"] = (("run",), np.zeros(2, bool))
        return ds

    monkeypatch.setattr(rd.calibration, "run_variant", run_variant)
    monkeypatch.setattr(rd.calibration, "variant_runs", lambda v, *a, **k: {n: False for n in v})
    settings = dict(target=6.9, fit_degree=1, significant_digits=3, tolerance=0.02,
                    overlap_limit=0.05)
    table = rd.recalibrate(dataclasses.asdict(small_prep), "no_rotation", exp, [1], scan,
                           settings)
    assert rd.chosen_stop_pressure(table) == pytest.approx(0.039)
    assert set(runs) == {0.03, 0.04, 0.05, 0.039}
    assert all(m == Model(rotation=False) for m in runs.values())
    assert list(table.role) == ["scan", "scan", "scan", "root", "confirmation"]
