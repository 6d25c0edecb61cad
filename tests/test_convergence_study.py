"""The run-time-against-error study's records (floedem.studies.convergence): the table and
the frames of runs and cases of each scheme from synthetic case files, and the settings of the
implicit cases refused where they make no sense."""

import math

import pandas as pd
import pytest
import xarray as xr

from floedem.studies import convergence as cv
from synthetic_studies import synthetic_case, synthetic_implicit_case


def test_the_table_gains_the_scheme_and_keeps_the_explicit_rows():
    a = synthetic_case(100.0, 1000, [("sweep", 0.1, 0.0, 0.0, 1e-6), ("sweep", 0.5, 0.02, 1e-2, 1e-2)])
    b = synthetic_case(2000.0, 1000, [("sweep", 0.1, 0.0, 0.0, 1e-7), ("sweep", 1.0, 0.003, 0.2, 2e-2)])
    explicit = cv.table(cv.combine([a, b], 1000))
    both = cv.table(cv.combine([a, b, synthetic_implicit_case()], 1000))
    assert list(both.columns) == cv.TABLE_COLUMNS
    assert list(both.columns[:12]) == ["kv", "ratio", "N", "safety_factor", "neighbour_margin",
                                       "wall_s", "steps", "rel_error_mean", "rel_error_dev",
                                       "rel_error", "step_check_change", "flagged"]
    assert list(both.scheme) == ["explicit"] * 4 + ["implicit"] * 5  # the explicit rows first
    pd.testing.assert_frame_equal(both.iloc[:4], explicit)           # and unchanged
    assert both.solver_max_sweeps.iloc[:4].isna().all()
    assert both.solver_relaxation.iloc[:4].isna().all()
    imp = both.iloc[4:]
    assert list(imp.safety_factor) == [0.2, 0.5, 0.7, 1.0, 1.5]
    # an older case file (before the scheme) reads as explicit
    old = a.drop_vars(["scheme", "slip", "solver_max_sweeps", *cv.SOLVER_NUMBERS])
    old.attrs.pop("scheme")
    pd.testing.assert_frame_equal(cv.table(cv.combine([old], 1000)), cv.table(cv.combine([a], 1000)))


def test_runs_and_cases_of_one_scheme():
    ds = cv.combine([synthetic_case(100.0, 1000, [("sweep", 0.1, 0.0, 0.0, 1e-6)]),
                     synthetic_implicit_case()], 1000)
    assert set(cv.runs_frame(ds).scheme) == {"explicit", "implicit"}
    assert len(cv.runs_frame(ds, "implicit")) == 5 and len(cv.runs_frame(ds, "explicit")) == 1
    cases = cv.cases_frame(ds)
    assert list(cases.scheme) == ["explicit", "implicit"]
    assert list(cases.solver) == ["", "5 sweeps, omega 1"]
    assert list(cv.cases_frame(ds, "implicit").kv) == [2000.0]


def test_implicit_settings_refuse_bad_values():
    good = dict(safety_factors=(0.5, 1.0), solver=dict(max_sweeps=5, relaxation=1.0))
    cv.ImplicitSettings(**good).validate()
    assert math.isinf(cv.ImplicitSettings(**good).solver.fail_factor)  # the study never fails
    for change, match in ((dict(solver=dict(max_sweeps=0)), "solver.max_sweeps"),
                          (dict(solver=dict(relaxation=2.0)), "solver.relaxation"),
                          (dict(solver=dict(tolerance=-1.0)), "solver.tolerance"),
                          (dict(safety_factors=(0.5,)), "safety_factors")):
        with pytest.raises(ValueError, match=match):
            cv.ImplicitSettings(**{**good, **change}).validate()


def test_combined_strings_keep_their_width_through_a_file(tmp_path):
    """A case read back from its file carries its strings' width as their encoding; the
    combined study must not cut the longer strings of later cases to it (the tangentially
    implicit variant's solver_tangential, "implicit", after the explicit cases' "")."""
    from synthetic_studies import synthetic_implicit_case, synthetic_study_cases

    cases = [*synthetic_study_cases(), synthetic_implicit_case(tangential="implicit")]
    read = []
    for k, c in enumerate(cases):
        c.to_netcdf(tmp_path / f"c{k}.nc")
        read.append(xr.load_dataset(tmp_path / f"c{k}.nc"))
    cv.combine(read, 1000).to_netcdf(tmp_path / "all.nc")
    back = xr.load_dataset(tmp_path / "all.nc")
    assert set(back["solver_tangential"].values.astype(str)) == {"", "implicit"}
    assert set(back["kind"].values.astype(str)) >= {"sweep", "bisection"}
