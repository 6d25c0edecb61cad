"""The separation statistics of the run-time-against-error study (floedem.studies.flag_quality:
separation, flag_quality, flag_summary) on synthetic studies with known counts, per scheme."""

import math

import numpy as np
import pandas as pd
import pytest

from floedem.runs import step_check as sc
from floedem.runs.checks import CHATTER_THRESHOLD
from floedem.studies import convergence as cv
from floedem.studies import flag_quality as fq
from synthetic_studies import synthetic_implicit_case, synthetic_study, synthetic_study_cases


def test_separation_counts_a_known_frame():
    err = np.array([0.0, 0.001, 0.004, 0.006, 0.009, 0.02, 0.05, 0.3])
    val = np.array([1e-6, 5e-3, 2e-3, 1.0, 1e-6, 4e-3, math.nan, 0.1])
    # high (> 1%): 0.02 (4e-3), 0.05 (NaN: unflagged), 0.3 (0.1); quiet (< 0.5%): the first 3
    s = fq.separation(err, val, 3e-3)
    assert s == dict(threshold=3e-3, missed=1, missed_within_chaos=0, false_flags=1,
                     false_flags_failing_off=0, n_high=3, n_quiet=3)
    s = fq.separation(err, val, 1e-9)
    assert (s["missed"], s["false_flags"]) == (1, 3)
    s = fq.separation(err, val, 0.05)
    assert (s["missed"], s["false_flags"]) == (2, 0)


def test_flag_quality_on_a_synthetic_study():
    study = synthetic_study()
    judged = fq.judged_runs(study)
    assert len(judged) == 8 and set(judged.kind) == {"sweep", "bisection"}
    t = fq.flag_quality(study, thresholds=[1e-9, 1e-3])
    row = lambda name, thr: t[(t.indicator == name) & np.isclose(t.threshold, thr)].iloc[0]  # noqa: E731
    ch = row("chatter", CHATTER_THRESHOLD)
    assert (ch.missed, ch.false_flags, ch.n_high, ch.n_quiet, ch.own) == (1, 2, 2, 5, 1)
    step = row("step_check", 1e-3)
    assert (step.missed, step.false_flags, step.own) == (0, 2, 0)
    assert row("step_check", 1e-9).false_flags == 5
    # the flag: the change where the run chatters (above 1e-4), or a safety factor above 1
    flag = row("flagged", 1e-3)
    assert (flag.missed, flag.false_flags) == (0, 1)  # the change without chatter is left out
    assert row("flagged", 1e-9).false_flags == 2      # the two quiet runs that chatter
    # the window columns are the step check times the window
    w = row("step_change_w0.2", 1e-3)
    assert (w.missed, w.false_flags) == (1, 2)  # 4e-3 * 0.2 is under 1e-3
    sf = row("safety_factor", 1.0)
    assert (sf.missed, sf.false_flags, sf.own) == (2, 0, 1)
    assert list(t.columns) == ["indicator", "threshold", "missed", "missed_within_chaos",
                               "false_flags", "false_flags_failing_off", "n_high", "n_quiet",
                               "own", "scheme", "domain"]
    assert set(t.domain) == {"study"}  # no programme's runs given
    assert set(t.scheme) == {"explicit"} and "slip" not in set(t.indicator)


def test_flag_summary_of_a_synthetic_study():
    s = fq.flag_summary(synthetic_study(), "step_check", "step_check_change", 1e-3)
    assert (s["step_check_missed"], s["step_check_false_flags"]) == (0, 2)
    # of the quiet runs flagged, one lies below its case's accuracy limit (0.4)
    assert s["step_check_false_flags_below_limit"] == 1
    assert s["step_check_quiet_max"] == pytest.approx(5e-2)
    assert s["step_check_high_min"] == pytest.approx(4e-3)
    assert s["step_check_gap"] == 0
    assert s["step_check_unflagged_max_error"] == pytest.approx(0.004)


def test_flag_quality_per_scheme():
    study = cv.combine([*(synthetic_study_cases()), synthetic_implicit_case()], 1000)
    t = fq.flag_quality(study, thresholds=[1e-9, 1e-3])
    assert list(dict.fromkeys(t.scheme)) == ["explicit", "implicit"]
    # the explicit rows are those of the explicit study alone
    alone = fq.flag_quality(synthetic_study(), thresholds=[1e-9, 1e-3])
    pd.testing.assert_frame_equal(t[t.scheme == "explicit"].reset_index(drop=True), alone)
    imp = t[t.scheme == "implicit"]
    row = lambda name, thr: imp[(imp.indicator == name) & np.isclose(imp.threshold, thr)].iloc[0]  # noqa: E731
    # judged on the implicit runs alone: 2 past 1%, 3 under 0.5%
    for name in ("chatter", "slip", "step_check", "chattering_step_check", "flagged"):
        assert (row(name, 1e-9).n_high, row(name, 1e-9).n_quiet) == (2, 3), name
    # the explicit rule applied to the implicit runs: 2 false flags (0.2 and 0.7), and 1.0
    # (a change of 4e-3) missed
    r = row("chattering_step_check", sc.STEP_CHECK_THRESHOLD)
    assert (r.missed, r.false_flags, r.own) == (1, 2, 1)
    # slip reversals at their threshold (1e-3): no miss, no false flag
    r = row("slip", 1e-3)
    assert (r.missed, r.false_flags, r.own) == (0, 0, 1)
    r = row("slip", 1e-9)
    assert (r.missed, r.false_flags) == (0, 2)
    # the experiments' flag, by the implicit rule: the change alone above 5e-3 (0.2, 0.7
    # flagged while quiet; 1.0 missed at a change of 4e-3), or above the stable limit (1.5)
    r = row("flagged", sc.STEP_CHECK_THRESHOLD)
    assert (r.missed, r.false_flags, r.own) == (1, 2, 1)
    judged = fq.judged_runs(study, "implicit")
    assert list(judged.flag_value) == [6e-3, 2e-3, 8e-3, 4e-3, math.inf]


def test_flag_quality_tangential_variant_apart():
    """The tangentially implicit variant is judged apart from the lagged implicit scheme, and
    its steps past a safety factor of 1 are no stable-limit flag (it has no stable limit)."""
    lagged = synthetic_implicit_case()
    variant = synthetic_implicit_case(tangential="implicit")
    study = cv.combine([*(synthetic_study_cases()), lagged, variant], 1000)
    t = fq.flag_quality(study, thresholds=[1e-9, 1e-3])
    assert list(dict.fromkeys(t.scheme)) == ["explicit", "implicit", "implicit_tangential"]
    pd.testing.assert_frame_equal(
        t[t.scheme == "implicit"].reset_index(drop=True),
        fq.flag_quality(cv.combine([*(synthetic_study_cases()), lagged], 1000),
                        thresholds=[1e-9, 1e-3]).query("scheme == 'implicit'").reset_index(drop=True))
    judged = fq.judged_runs(study, "implicit_tangential")
    assert list(judged.flag_value) == [6e-3, 2e-3, 8e-3, 4e-3, 1e-2]  # 1.5: its change alone
    table = cv.table(study)
    assert list(dict.fromkeys(table.solver_tangential)) == ["", "lagged", "implicit"]


def test_a_miss_within_its_own_chaos_floor_is_counted_apart():
    err = np.array([0.02, 0.03, 0.015, 0.001])
    val = np.array([1e-4, 1e-4, 1e-2, 1e-4])
    # the first two are missed; the second's twin differs by 0.8% (> 0.5%): round-off's
    twin = np.array([1e-4, 8e-3, 9e-3, math.nan])
    s = fq.separation(err, val, 5e-3, twin=twin)
    assert (s["missed"], s["missed_within_chaos"], s["false_flags"]) == (2, 1, 0)
    assert fq.separation(err, val, 5e-3)["missed_within_chaos"] == 0  # no twins: none


def _at_ratio(case, ratio):
    case = case.copy()
    case["ratio"] = ("run", np.full(case.sizes["run"], float(ratio)))
    return case


def test_flag_quality_judges_the_programmes_runs_apart():
    """``domain = programme``: only the runs of a scheme at a kv and ratio the programme runs
    it at (here the variant at kv = 2000 from ratio -1 to 1, not at -2.5)."""
    inside = _at_ratio(synthetic_implicit_case(tangential="implicit"), -1.0)
    outside = _at_ratio(synthetic_implicit_case(tangential="implicit"), -2.5)
    outside["rel_error"] = outside["rel_error"] * 3   # its quiet runs past the tolerance
    domains = [dict(scheme="implicit_tangential", kv=2000.0, max_sweeps=5, ratios=[-1.0, 1.0])]
    study = cv.combine([*(synthetic_study_cases()), inside, outside], 1000)
    t = fq.flag_quality(study, thresholds=[1e-3], domains=domains)
    assert set(t[t.scheme == "explicit"].domain) == {"study"}  # the programme runs no explicit
    var = t[t.scheme == "implicit_tangential"]
    prog = var[var.domain == "programme"].drop(columns="domain").reset_index(drop=True)
    alone = fq.flag_quality(cv.combine([*(synthetic_study_cases()), inside], 1000),
                            thresholds=[1e-3]).query("scheme == 'implicit_tangential'")
    pd.testing.assert_frame_equal(prog, alone.drop(columns="domain").reset_index(drop=True))
    study_rows = var[var.domain == "study"]
    assert (study_rows.n_high.iloc[0], study_rows.n_quiet.iloc[0]) == (5, 4)  # 3 + 2, 1 + 3
    assert (prog.n_high.iloc[0], prog.n_quiet.iloc[0]) == (2, 3)
    judged = fq.judged_runs(study, "implicit_tangential")
    assert list(fq.in_domain(judged, domains)) == [True] * 5 + [False] * 5
    other_solver = [dict(domains[0], max_sweeps=20)]  # the programme's sweeps are its own
    assert not fq.in_domain(judged, other_solver).any()


def test_false_flags_on_runs_whose_failing_fraction_is_off_are_counted_apart():
    err = np.array([0.001, 0.002, 0.003, 0.02])
    val = np.array([1e-2, 1e-2, 1e-4, 1e-2])
    failing = np.array([0.05, 0.4, 0.5, 0.3])  # the second is 40% off: wrong, if not in stress
    s = fq.separation(err, val, 5e-3, failing=failing)
    assert (s["false_flags"], s["false_flags_failing_off"], s["missed"]) == (2, 1, 0)
    assert fq.separation(err, val, 5e-3)["false_flags_failing_off"] == 0


@pytest.mark.parametrize("base, expected", [
    ({}, [("implicit", 2000.0, 200, [-5.0, -1.5]), ("implicit_tangential", 25.0, 20, [-1.0, 1.0]),
          ("implicit_tangential", 100.0, 10, [-1.0, 1.0]),
          ("implicit_tangential", 2000.0, 10, [-1.0, 1.0])]),
    ("config/quick.yaml", [("explicit", 100.0, 0, [-1.0, 1.0]),
                           ("implicit", 2000.0, 200, [-5.0, -2.0]),
                           ("implicit_tangential", 25.0, 20, [-1.0, 1.0]),
                           ("implicit_tangential", 2000.0, 10, [-1.0, 1.0])]),
])
def test_the_programmes_domains_of_the_shipped_configs(base, expected):
    import yaml

    from floedem.workflow.convergence import flag_domains
    from workflow_runs import ROOT, merged_config

    config = merged_config(yaml.safe_load((ROOT / base).read_text()) if base else {})
    got = [(d["scheme"], d["kv"], d["max_sweeps"], pytest.approx(d["ratios"]))
           for d in flag_domains(config)]
    assert got == expected
