"""Calibration of the stop criterion: variant names, the fit and its root on synthetic scans
with known roots, the rounding, the confirmation's tolerance, the check against the config,
and one small variant run against a direct run."""

import dataclasses
import logging
import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from floedem.studies import calibration as cal
from floedem.data import io
from floedem.runs import samples
from floedem.analysis import yield_point
from floedem.runs.experiment import Experiment, run_experiment

TARGET = 6.9


# --- variant names ---------------------------------------------------------------------

@pytest.mark.parametrize("name, expected", [
    ("compaction_mu=own", ("compaction_mu", None)),
    ("compaction_mu=none", ("compaction_mu", None)),
    ("compaction_mu=null", ("compaction_mu", None)),
    ("compaction_mu=0", ("compaction_mu", 0.0)),
    ("kn=1e+06", ("kn", 1.0e6)),
    ("stop_pressure=0.0407", ("stop_pressure", 0.0407)),
])
def test_variant_names_parse(name, expected):
    assert cal.parse_variant(name) == expected


def test_an_integer_parameter_stays_an_integer():
    param, value = cal.parse_variant("n_disks=500")
    assert (param, value, type(value)) == ("n_disks", 500, int)


@pytest.mark.parametrize("name, message", [
    ("kn=own", "only compaction_mu"), ("kn=abc", "'abc' is not a number"),
    ("stop_presure=0.04", "stop_presure"), ("kn", "not <preparation parameter>"),
])
def test_bad_variant_names_are_refused(name, message):
    with pytest.raises(ValueError, match=message):
        cal.parse_variant(name)


def test_variant_names_round_trip():
    for param, value in (("compaction_mu", None), ("compaction_mu", "own"), ("kn", 1e5),
                         ("compaction_rate", 0.3), ("stop_pressure", 0.0407)):
        name = cal.variant_name(param, value)
        assert cal.parse_variant(name) == (param, None if value in (None, "own") else value)
    assert cal.variant_name("compaction_mu", None) == "compaction_mu=own"
    assert cal.variant_name("kn", 1e6) == "kn=1e+06"
    with pytest.raises(ValueError, match="only compaction_mu"):
        cal.variant_name("kn", None)


def test_the_own_friction_variant_is_a_null_compaction_mu():
    cfg = cal.variant_preparation({"n_disks": 100, "stop_pressure": 0.04}, "compaction_mu=own")
    prep = samples.Preparation.from_config(cfg)
    assert prep.compaction_mu is None and prep.stop_pressure == 0.04 and prep.n_disks == 100


# --- the fit and its root ----------------------------------------------------------------

# dev(s) = 2 + 100 s + 500 s^2: 500 s^2 + 100 s - 4.9 = 0 at the target 6.9
QUADRATIC_ROOT = (-100 + math.sqrt(100**2 + 4 * 500 * 4.9)) / (2 * 500)  # 0.0407125...
SCAN = np.array([0.025, 0.03, 0.035, 0.04, 0.045, 0.05, 0.06])


def quadratic(s):
    return 2 + 100 * s + 500 * s**2


def test_the_root_of_a_known_quadratic_is_found_and_rounded():
    fit = cal.fit_root(SCAN, quadratic(SCAN), TARGET, degree=2, digits=3)
    assert fit["root"] == pytest.approx(QUADRATIC_ROOT, rel=1e-10)
    assert fit["chosen"] == 0.0407
    assert fit["coefficients"] == pytest.approx([2, 100, 500], rel=1e-8)
    assert fit["rms"] < 1e-10
    assert cal.evaluate_fit(fit, QUADRATIC_ROOT) == pytest.approx(TARGET, rel=1e-12)


def test_a_straight_line_through_a_noisy_linear_scan():
    # dev = 60 s + 4.5 (root 0.04): a least-squares line recovers it within the noise
    rng = np.random.default_rng(3)
    dev = 60 * SCAN + 4.5 + rng.normal(0, 0.01, SCAN.size)
    fit = cal.fit_root(SCAN, dev, TARGET, degree=1, digits=3)
    assert fit["root"] == pytest.approx(0.04, abs=3e-4)
    assert fit["chosen"] == round(fit["root"], 4)


@pytest.mark.parametrize("x, digits, expected", [
    (0.0407125, 3, 0.0407), (0.04075, 2, 0.041), (123456.0, 3, 123000.0), (0.000123456, 2, 0.00012),
    (0.0399999, 3, 0.04),
])
def test_rounding_to_significant_digits(x, digits, expected):
    assert cal.round_significant(x, digits) == expected


def test_a_target_outside_the_scan_is_an_error_naming_the_range():
    with pytest.raises(ValueError, match=r"outside the fitted range .* extend calibration.stop_pressure"):
        cal.fit_root(SCAN, quadratic(SCAN), 20.0, degree=2, digits=3)


def test_a_fit_that_is_not_monotone_is_an_error():
    # a parabola with its minimum inside the scan has two roots there
    dev = 7 + 2000 * (SCAN - 0.04) ** 2 - 0.2
    with pytest.raises(ValueError, match="not monotone"):
        cal.fit_root(SCAN, dev, TARGET, degree=2, digits=3)


def test_too_few_scan_points_for_the_degree():
    with pytest.raises(ValueError, match="needs more than 2 distinct"):
        cal.fit_root([0.03, 0.05], [6.0, 7.5], TARGET, degree=2, digits=3)


# --- tolerance ---------------------------------------------------------------------------

@pytest.mark.parametrize("mean, se, meets", [
    (TARGET * 1.019, 0.01, True), (TARGET * 0.981, 0.01, True),     # within 2%
    (TARGET * 1.021, 0.01, False), (TARGET * 0.979, 0.01, False),   # outside 2%, se 0.14%
    (TARGET * 1.025, 0.2, True),                                    # se 2.9% widens the band
    (TARGET * 1.030, 0.2, False),
])
def test_the_confirmation_tolerance(mean, se, meets):
    assert cal.meets_tolerance(mean, se, TARGET, 0.02) is meets


def test_the_band_is_the_larger_of_tolerance_and_standard_error():
    assert cal.tolerance_band(TARGET, 0.069, 0.02) == 0.02
    assert cal.tolerance_band(TARGET, 0.207, 0.02) == pytest.approx(0.03)


# --- summary, table, check -----------------------------------------------------------------

def variant_dataset(dev, overlap=0.03):
    """A variant file's content with these pure-shear values (seeds x orientations)."""
    dev = np.asarray(dev, dtype=float)
    seeds = np.arange(1, dev.shape[0] + 1)
    ds = xr.Dataset(coords=dict(seed=seeds, orientation=["x", "y"]))
    ds["dev_pure_shear"] = (("seed", "orientation"), dev)
    ds["dev_pure_shear_normal"] = (("seed", "orientation"), 0.8 * dev)
    ds["dev_pure_shear_tangential"] = (("seed", "orientation"), 0.2 * dev)
    for name, value in dict(pressure_isotropic=25.0, area_fraction=0.9, coordination=5.0,
                            coordination_no_rattlers=5.1, overlap_mean=overlap,
                            overlap_max=3 * overlap).items():
        ds[name] = ("seed", np.full(seeds.size, value))
    return ds


def test_summary_statistics_over_seeds_and_orientations():
    dev = [[6.8, 7.0], [6.7, 7.1], [6.9, 6.95]]
    row = cal.summarize({"stop_pressure=0.04": variant_dataset(dev)}, TARGET, 0.05).iloc[0]
    flat = np.ravel(dev)
    assert row.dev_pure_shear == pytest.approx(flat.mean(), rel=1e-14)
    assert row.dev_pure_shear_std == pytest.approx(np.std(flat, ddof=1), rel=1e-14)
    assert row.dev_pure_shear_se == pytest.approx(np.std(flat, ddof=1) / math.sqrt(6), rel=1e-14)
    assert row.n_runs == 6 and row.n_seeds == 3 and row.sensible
    assert row.misfit == pytest.approx(flat.mean() / TARGET - 1, rel=1e-12)
    own = cal.summarize({"compaction_mu=own": variant_dataset(dev, overlap=0.06)}, TARGET, 0.05).iloc[0]
    assert own.parameter == "compaction_mu" and math.isnan(own.value) and not own.sensible


def synthetic_calibration(confirmation_dev, overlap=0.03):
    """A scan of the known quadratic (3 seeds x 2 orientations, +-0.05 about it) and a
    confirmation with the given values at the chosen value."""
    spread = np.array([[-0.05, 0.05]] * 3)
    variants = {cal.variant_name("stop_pressure", s): variant_dataset(quadratic(s) + spread)
                for s in SCAN}
    scan = list(variants)
    rows = cal.summarize(variants, TARGET, 0.05)
    fit = cal.fit_root(rows.value, rows.dev_pure_shear, TARGET, 2, 3)
    confirmation = cal.variant_name("stop_pressure", fit["chosen"])
    variants[confirmation] = variant_dataset(confirmation_dev, overlap)
    return cal.summarize(variants, TARGET, 0.05), scan, confirmation, fit


def test_the_calibration_table_has_scan_root_and_confirmation():
    summary, scan, confirmation, fit = synthetic_calibration([[6.85, 6.95]] * 3)
    table = cal.calibration_table(summary, scan, confirmation, fit, 0.02, 0.0407)
    assert list(table.role) == ["scan"] * SCAN.size + ["root", "confirmation"]
    assert list(table.columns) == list(cal.TABLE_COLUMNS)
    scan_rows = table[table.role == "scan"]
    assert np.allclose(scan_rows.fitted, quadratic(SCAN), rtol=1e-9)
    assert np.allclose(scan_rows.dev_pure_shear, quadratic(SCAN), rtol=1e-12)
    root = table[table.role == "root"].iloc[0]
    assert root.stop_pressure == pytest.approx(QUADRATIC_ROOT, rel=1e-9)
    c = table[table.role == "confirmation"].iloc[0]
    assert c.stop_pressure == 0.0407 and c.dev_pure_shear == pytest.approx(6.9)
    assert c.meets_tolerance and c.tolerance == 0.02 and c.config_stop_pressure == 0.0407
    assert cal.calibration_problems(table, 0.0407) == []


def test_the_check_names_both_numbers_when_the_config_differs(tmp_path, caplog):
    summary, scan, confirmation, fit = synthetic_calibration([[6.85, 6.95]] * 3)
    table = cal.calibration_table(summary, scan, confirmation, fit, 0.02, 0.06)
    # as rule calibrate reads it: through the CSV file
    table = pd.read_csv(io.write_csv_atomic(table, tmp_path / "calibration.csv"))
    with pytest.raises(ValueError, match=r"stop_pressure = 0\.06, but the calibration chose 0\.0407"):
        cal.check_calibration(table, 0.06)
    cal.check_calibration(table, 0.0407)  # the chosen value passes
    with caplog.at_level(logging.INFO, logger="floedem.studies.calibration"):
        cal.check_calibration(table, 0.06, enforce=False)
    assert any("not enforced" in m and "0.0407" in m and "0.06" in m for m in caplog.messages)


def test_the_check_fails_when_the_confirmation_misses_the_tolerance(tmp_path):
    # 3% low with a standard error of 0.3%: outside 2%
    summary, scan, confirmation, fit = synthetic_calibration([[6.67, 6.71], [6.68, 6.70], [6.69, 6.69]])
    table = cal.calibration_table(summary, scan, confirmation, fit, 0.02, 0.0407)
    table = pd.read_csv(io.write_csv_atomic(table, tmp_path / "calibration.csv"))
    c = table[table.role == "confirmation"].iloc[0]
    assert not c.meets_tolerance and c.misfit == pytest.approx(6.69 / 6.9 - 1, rel=1e-5)
    with pytest.raises(ValueError, match=r"misfit -3\.04%, outside the tolerance of \+-2\.00%"):
        cal.check_calibration(table, 0.0407)


def test_the_check_fails_when_the_samples_are_not_sensible():
    summary, scan, confirmation, fit = synthetic_calibration([[6.85, 6.95]] * 3, overlap=0.07)
    table = cal.calibration_table(summary, scan, confirmation, fit, 0.02, 0.0407)
    with pytest.raises(ValueError, match="not physically sensible"):
        cal.check_calibration(table, 0.0407)


def test_a_confirmation_at_another_value_is_refused():
    summary, scan, _, fit = synthetic_calibration([[6.85, 6.95]] * 3)
    with pytest.raises(ValueError, match="not at the chosen stop_pressure"):
        cal.calibration_table(summary, scan, scan[3], fit, 0.02, 0.0407)


# --- a variant run ---------------------------------------------------------------------------

def test_a_variant_measures_what_a_direct_run_measures(small_prep, small_stages):
    exp = Experiment(mu=0.5, duration=0.006, interval=0.002)
    ds = cal.run_variant(small_prep, 0.5, [1], exp)
    assert ds["dev_pure_shear"].dims == ("seed", "orientation")
    for o in ("x", "y"):
        direct = yield_point(run_experiment(small_stages["relax"],
                                            dataclasses.replace(exp, e_v=-0.02, orientation=o)))
        got = ds["dev_pure_shear"].sel(seed=1, orientation=o).item()
        assert got == direct["sigma_dev"] / exp.pstar
        parts = [ds[f"dev_pure_shear_{p}"].sel(seed=1, orientation=o).item() for p in ("normal", "tangential")]
        assert sum(parts) == pytest.approx(got, rel=1e-12)
    assert ds["area_fraction"].item() == small_stages["relax"].attrs["area_fraction"]
    assert ds.attrs["prep_compaction_mu"] == 0.0


def with_configured_run(confirmation_dev, configured_dev, configured=0.041):
    """The synthetic calibration with the config at another value than the chosen one, and
    that value's own run."""
    summary, scan, confirmation, fit = synthetic_calibration(confirmation_dev)
    own = cal.summarize({cal.variant_name("stop_pressure", configured):
                         variant_dataset(configured_dev)}, TARGET, 0.05)
    return pd.concat([summary, own], ignore_index=True), scan, confirmation, fit


def test_a_configured_value_within_its_tolerance_stays(caplog):
    """The root moved past the configured value's last digit, but the configured value's own
    run is within the tolerance: no problem, the table shows that run as ``configured``."""
    summary, scan, confirmation, fit = with_configured_run([[6.85, 6.95]] * 3, [[6.95, 7.05]] * 3)
    assert fit["chosen"] == 0.0407
    table = cal.calibration_table(summary, scan, confirmation, fit, 0.02, 0.041)
    own = table[table.role == "configured"].iloc[0]
    assert own.stop_pressure == 0.041 and own.meets_tolerance
    assert own.dev_pure_shear == pytest.approx(7.0)
    assert cal.calibration_problems(table, 0.041) == []
    with caplog.at_level(logging.INFO, logger="floedem.studies.calibration"):
        cal.check_calibration(table, 0.041)
    assert any("0.041 stays" in m for m in caplog.messages)


def test_a_configured_value_outside_its_tolerance_fails_naming_its_run():
    summary, scan, confirmation, fit = with_configured_run([[6.85, 6.95]] * 3, [[7.2, 7.3]] * 3)
    table = cal.calibration_table(summary, scan, confirmation, fit, 0.02, 0.041)
    assert not table[table.role == "configured"].iloc[0].meets_tolerance
    with pytest.raises(ValueError, match=r"chose 0\.0407 .*its own run gives 7\.250 P\*/m\^2, "
                                         r"misfit \+5\.07%, outside the tolerance"):
        cal.check_calibration(table, 0.041)


def test_the_sensitivity_variants_keep_one_order_whatever_the_files_order():
    """Snakemake's merge keeps an overlay's key order, and a config written back by a YAML
    dumper sorts it: the variants (a param of the calibration's table) must not follow."""
    from floedem.workflow import programme

    def config(order):
        values = {"kn": [1.0e6], "compaction_rate": [3.0], "compaction_mu": ["own"]}
        return {"calibration": {"sensitivity": {k: values[k] for k in order}},
                "preparation": {}, "constants": {}}

    a = config(["kn", "compaction_rate", "compaction_mu"])
    b = config(["compaction_mu", "compaction_rate", "kn"])
    assert programme.calibration_sensitivity(a) == programme.calibration_sensitivity(b) == [
        "kn=1e+06", "compaction_rate=3", "compaction_mu=own"]
