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
    assert s == dict(threshold=3e-3, missed=1, false_flags=1, n_high=3, n_quiet=3)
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
    assert list(t.columns) == ["indicator", "threshold", "missed", "false_flags", "n_high",
                               "n_quiet", "own", "scheme"]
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
