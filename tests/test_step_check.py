"""The half-step check of floedem.runs.step_check, the flags an experiment carries, the separation
statistics of the run-time-against-error study (floedem.studies.flag_quality: separation,
flag_quality) on synthetic studies with known counts, and the study's tables written whole
or not at all."""

import dataclasses
import math
import runpy
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import kernel_samples as samples
from floedem import Phase, run_phase, time_step
from floedem.data import io
from floedem.runs import step_check as sc
from floedem.data import variables
from floedem.runs.checks import CHATTER_THRESHOLD
from floedem.runs.experiment import Experiment, run_experiment
from floedem.studies import convergence as cv
from floedem.studies import flag_quality as fq
from floedem.studies import stability as st

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"

PSTAR, KV, D = 0.00625, 100.0, samples.MEAN_D


def lattice_phase(rate, dt, state):
    """Isotropic convergence of a hexagonal packing at a safety factor giving the step dt."""
    probe = Phase(duration=1.0, interval=1.0, strain_rate=(rate, rate), kv=KV, pstar=PSTAR, mu=0.5)
    dt_limit = time_step(state, probe)[1]
    return dataclasses.replace(probe, safety_factor=dt * (1 + 1e-9) / dt_limit), dt_limit


@pytest.mark.parametrize("window,interval_steps", [(0.2, 100), (1.0, 30), (0.5, 7)])
def test_lattice_change_is_the_analytic_one(window, interval_steps):
    """Every contact of a hexagonal packing under isotropic convergence stays at P*, so the
    window's stress is the mean of sqrt(3) P* d / a_k^2 over its steps, a_k = a (1 - dt e)^k
    (eq. 1): at dt over m steps and at dt / 2 over 2 m steps the means differ by a known
    amount; sigma1' is zero in both, and so is its change."""
    nx, ny, a, rate, dt = 6, 6, 0.97 * D, 5.0, 1e-6
    state = samples.hexagonal(nx, ny, a, D)
    phase, dt_limit = lattice_phase(rate, dt, state)
    before = state.copy()
    out = sc.half_step_check(state, phase, dt, dt_limit, interval_steps, "x", window=window)
    m = math.ceil(window * interval_steps - 1e-9)
    assert out["step_check_steps"] == m

    def mean_stress(h, steps):
        ak = a * (1 - h * rate) ** np.arange(steps)
        return np.mean(np.sqrt(3.0) * PSTAR * D / ak**2)

    full, half = mean_stress(dt, m), mean_stress(dt / 2, 2 * m)
    want = abs(full - half) / half
    assert want > 1e-7  # the windows do differ
    assert out["step_check_change_mean"] == pytest.approx(want, rel=1e-4)
    assert out["step_check_change_dev"] <= 1e-12
    assert out["step_check_change"] == out["step_check_change_mean"]
    assert out["step_check_failing_change"] == 0.0  # failing throughout, at both steps
    assert out["step_check_unstable"] == 0 and out["step_check_wall_s"] >= 0
    np.testing.assert_array_equal(state.x, before.x)  # the check leaves its state alone
    assert not sc.check_step(out["step_check_change"], chatter=1.0)


def test_disks_apart_change_nothing():
    """No contact, no stress at either step: the change is exactly zero (not 0 / 0)."""
    state = samples.two_disks(0.06, 0.3)
    probe = Phase(duration=1.0, interval=1.0, kv=KV, pstar=PSTAR, strain_rate=(0.02, -0.02))
    dt, dt_limit, _, _ = time_step(state, dataclasses.replace(probe, safety_factor=0.2))
    out = sc.half_step_check(state, probe, dt, dt_limit, 50)
    assert out["step_check_change"] == 0.0 and out["step_check_failing_change"] == 0.0


def numpy_change(state, phase, dt, dt_limit, steps, orientation):
    """A slow reference: the two windows run as plain phases, principal stresses by
    eigenvalues, the changes by hand."""
    values = []
    for factor, n in ((1.0, steps), (0.5, 2 * steps)):
        ph = dataclasses.replace(phase, duration=steps * dt, interval=steps * dt,
                                 safety_factor=factor * dt / dt_limit, snapshot_times=())
        _, res = run_phase(state.copy(), ph)
        assert res.steps == n
        t = res.intervals["stress"][-1]
        w, vec = np.linalg.eigh(0.5 * (t + t.T))
        on_x = w[np.argmax(np.abs(vec[0]))]  # the principal stress nearer the x axis
        on_y = w[1 - np.argmax(np.abs(vec[0]))]
        c, v = (on_x, on_y) if orientation == "x" else (on_y, on_x)
        values.append(((c + v) / 2, (c - v) / 2))
    (p1, s1), (p2, s2) = values
    return abs(p1 - p2) / abs(p2), abs(s1 - s2) / abs(p2)


@pytest.mark.parametrize("orientation", ["x", "y"])
def test_change_matches_a_numpy_reference(small_stages, orientation):
    sample = small_stages["relax"]
    exp = Experiment(kv=KV, duration=0.004, interval=0.002, safety_factor=0.6,
                     orientation=orientation, step_check=False)
    phase = exp.phase()
    end, res = run_phase(sample.state.copy(), phase)
    out = sc.half_step_check(end, phase, res.dt, res.dt_limit, res.interval_steps, orientation)
    mean, dev = numpy_change(end, phase, res.dt, res.dt_limit, out["step_check_steps"], orientation)
    assert out["step_check_change_mean"] == pytest.approx(mean, rel=1e-9, abs=1e-15)
    assert out["step_check_change_dev"] == pytest.approx(dev, rel=1e-9, abs=1e-15)


def test_experiment_changes_are_relative_to_its_yield_point_mean_stress(small_stages):
    """The experiment's check divides the window's changes by the mean stress of its
    yield-curve point (half the trace of the stress averaged over the intervals after the
    first), not by the window's own: the NumPy reference times p_window / p_point."""
    from floedem.runs.experiment import run_experiment_state

    sample = small_stages["relax"]
    exp = Experiment(kv=KV, e_v=-0.05, duration=0.006, interval=0.002, safety_factor=0.6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds, end = run_experiment_state(sample, exp)
    a = ds.attrs
    stress = ds["stress"].values
    p_point = 0.5 * (stress[1:, 0, 0].mean() + stress[1:, 1, 1].mean())
    phase = exp.phase()
    mean, dev = numpy_change(end, phase, a["dt"], a["dt_limit"], a["step_check_steps"], "x")
    # the reference's own scale: the half-step window's mean stress
    half = dataclasses.replace(phase, duration=a["step_check_steps"] * a["dt"],
                               interval=a["step_check_steps"] * a["dt"],
                               safety_factor=0.5 * a["dt"] / a["dt_limit"])
    _, res = run_phase(end.copy(), half)
    p_window = 0.5 * np.trace(res.intervals["stress"][-1])
    assert a["step_check_change_mean"] == pytest.approx(mean * p_window / p_point, rel=1e-9)
    assert a["step_check_change_dev"] == pytest.approx(dev * p_window / p_point, rel=1e-9)
    assert a["step_check_change"] == max(a["step_check_change_mean"], a["step_check_change_dev"])


def test_stable_run_is_not_flagged_and_far_past_its_limit_is(small_stages):
    """kv = 2000 at a safety factor of 0.05 (far inside the accuracy limit, about 0.35 in the
    study) flags nothing; at 3 (far past it, and above the oscillator limit) every flag is
    set. The check runs after the experiment: its results are bitwise those without it."""
    sample = small_stages["relax"]
    exp = Experiment(kv=2000.0, duration=0.004, interval=0.002, safety_factor=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        calm = run_experiment(sample, exp)
    a = calm.attrs
    assert a["step_check"] == 1 and a["step_check_change"] < sc.STEP_CHECK_THRESHOLD / 10
    assert (a["step_check_flagged"], a["chatter_flagged"], a["above_stable_limit"],
            a["flagged"]) == (0, 0, 0, 0)
    unchecked = run_experiment(sample, dataclasses.replace(exp, step_check=False))
    assert unchecked["stress"].values.tobytes() == calm["stress"].values.tobytes()
    assert unchecked.attrs["step_check"] == 0 and "step_check_change" not in unchecked.attrs
    with pytest.warns(sc.StepCheckWarning, match="STEP CHECK.*safety factor 3"):
        loud = run_experiment(sample, dataclasses.replace(exp, safety_factor=3.0))
    b = loud.attrs
    assert b["step_check_change"] > sc.STEP_CHECK_THRESHOLD
    assert (b["step_check_flagged"], b["above_stable_limit"], b["flagged"]) == (1, 1, 1)


def test_flagged_without_the_check_is_the_chatter_flag(small_stages):
    sample = small_stages["relax"]
    exp = Experiment(kv=100.0, duration=0.004, interval=0.002, safety_factor=0.9,
                     step_check=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = run_experiment(sample, exp)
    a = ds.attrs
    assert a["step_check_flagged"] == 0 and a["above_stable_limit"] == 0
    assert a["flagged"] == a["chatter_flagged"]


@pytest.mark.parametrize("change,chatter,flagged", [
    (1e-2, 1e-3, True), (1e-2, 1e-5, False), (1e-3, 1e-3, False), (1e-3, 1e-5, False),
    (sc.STEP_CHECK_THRESHOLD, 1.0, False), (1.0, sc.STEP_CHECK_CHATTER, False), (math.inf, 1.0, True)])
def test_a_change_flags_only_where_the_run_chatters(change, chatter, flagged):
    assert sc.check_step(change, chatter) is flagged


@pytest.mark.parametrize("window", [0.0, -0.1, 1.5, math.nan, math.inf])
def test_bad_window_is_refused(window):
    state = samples.two_disks(0.06, 0.3)
    phase = Phase(duration=1.0, interval=1.0, kv=KV, pstar=PSTAR)
    with pytest.raises(ValueError, match="window"):
        sc.half_step_check(state, phase, 1e-5, 1e-4, 10, window=window)


@pytest.mark.parametrize("scale", [math.nan, math.inf])
def test_bad_mean_stress_is_refused(scale):
    state = samples.two_disks(0.06, 0.3)
    phase = Phase(duration=1.0, interval=1.0, kv=KV, pstar=PSTAR)
    with pytest.raises(ValueError, match="mean_stress"):
        sc.half_step_check(state, phase, 1e-5, 1e-4, 10, mean_stress=scale)


@pytest.mark.parametrize("steps", [0, -3, 2.5])
def test_bad_interval_steps_are_refused(steps):
    state = samples.two_disks(0.06, 0.3)
    phase = Phase(duration=1.0, interval=1.0, kv=KV, pstar=PSTAR)
    with pytest.raises(ValueError, match="interval_steps"):
        sc.half_step_check(state, phase, 1e-5, 1e-4, steps)


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_step_check_option_must_be_a_bool(small_stages, value):
    with pytest.raises(ValueError, match="step_check must be True or False"):
        run_experiment(small_stages["relax"], Experiment(step_check=value))


# --------------------------------------------------------------------------------------
# separation statistics on synthetic studies
# --------------------------------------------------------------------------------------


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


def synthetic_case(kv, n, rows, windows=(1.0, 0.2), scheme="explicit", slip=None):
    """One case dataset as floedem.studies.convergence.run_case (or, ``scheme="implicit"``,
    run_implicit_case) writes it, from rows of (kind, safety factor, rel_error, chatter,
    step_check_change), with ``slip`` the slip statistic of each row (default 0); the window
    changes are the step check's times the window (known values)."""
    k = len(rows)
    data = {name: ("run", np.zeros(k)) for name in variables.STUDY_RUN if name not in cv.TEXT}
    data["kind"] = ("run", np.array([r[0] for r in rows]))
    data["scheme"] = ("run", np.full(k, scheme))
    solver = dict(solver_max_sweeps=5, solver_relaxation=1.0, solver_tolerance=1e-3,
                  solver_sweeps_mean=5.0, solver_residual_max=0.1)
    for name, value in solver.items():
        if scheme == "implicit" or name == "solver_max_sweeps":
            data[name] = ("run", np.full(k, value if scheme == "implicit" else 0))
        else:
            data[name] = ("run", np.full(k, math.nan))
    if slip is not None:
        data["slip"] = ("run", np.array(slip, dtype=float))
    data["safety_factor"] = ("run", np.array([r[1] for r in rows], dtype=float))
    data["rel_error"] = ("run", np.array([r[2] for r in rows], dtype=float))
    data["chatter"] = ("run", np.array([r[3] for r in rows], dtype=float))
    data["step_check_change"] = ("run", np.array([r[4] for r in rows], dtype=float))
    data["kv"] = ("run", np.full(k, float(kv)))
    data["N"] = ("run", np.full(k, n))
    for name in variables.STUDY_WINDOW:
        data[name] = (("run", "window"), np.outer([r[4] for r in rows], windows))
    ds = xr.Dataset(data, coords={"window": ("window", np.array(windows, dtype=float))})
    attrs = {name: 1.0 for name in cv.CASE_ATTRS}
    attrs.update(kv=kv, N=n, accuracy_limit=0.3, accuracy_limit_upper=0.4, mu=0.5, e_c=0.02,
                 orientation="x", seed=1, neighbour_margin=0.1, tolerance=0.01,
                 perturbation_safety_factor=0.2, bisection_steps=0,
                 perturbations=np.array([1e-6]), scheme=scheme,
                 solver="5 sweeps, omega 1" if scheme == "implicit" else "")
    ds.attrs.update(attrs)
    return ds


def synthetic_study():
    return cv.combine(synthetic_study_cases(), 1000)


def synthetic_study_cases():
    a = synthetic_case(100.0, 1000, [
        ("sweep", 0.1, 0.0, 1e-8, 1e-6),
        ("sweep", 0.2, 0.001, 1e-6, 0.05),     # quiet, a change without chatter: not the flag
        ("sweep", 0.3, 0.004, 1e-3, 1e-4),     # quiet, chatter flags it, the step check not
        ("sweep", 0.5, 0.02, 1e-2, 1e-2),      # high, both flag it
        ("margin", 0.5, 0.02, 1e-2, 1e-2),     # a repeat: not judged
        ("perturbed", 0.5, 0.02, 0.0, 0.0),    # a floor: not judged
    ])
    b = synthetic_case(2000.0, 1000, [
        ("sweep", 0.1, 0.0, 1e-8, 1e-7),
        ("bisection", 0.35, 0.015, 2e-4, 4e-3),  # high: chatter misses it
        ("sweep", 1.0, 0.003, 0.2, 2e-2),        # quiet past the limit: both flag it
        ("sweep", 2.0, 0.007, 0.3, 3e-2),        # neither quiet nor high
    ])
    return [a, b]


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


def synthetic_implicit_case(ratio=-1.0):
    """An implicit case of kv = 2000 with known errors, changes and slip statistics (rows of
    synthetic_case): quiet runs that chatter with changes around the explicit threshold, and
    runs past the tolerance that slip."""
    ds = synthetic_case(2000.0, 1000, [
        ("sweep", 0.2, 0.0005, 1e-3, 6e-3),   # quiet, chatters, change above 5e-3
        ("sweep", 0.5, 0.002, 1e-3, 2e-3),    # quiet
        ("sweep", 0.7, 0.004, 2e-3, 8e-3),    # quiet, change above 5e-3
        ("sweep", 1.0, 0.02, 3e-3, 4e-3),     # high: slips
        ("sweep", 1.5, 0.05, 1e-2, 1e-2),     # high, above the stable limit
    ], scheme="implicit", slip=[0.0, 1e-5, 2e-4, 5e-3, 0.1])
    ds.attrs["ratio"] = ratio
    return ds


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


def test_the_half_step_rule_per_scheme():
    # explicit: the change counts only where the run chatters (unchanged)
    assert sc.check_step(6e-3, 2e-4) and not sc.check_step(6e-3, 5e-5)
    assert not sc.check_step(4e-3, 1.0)
    # implicit: the change alone, whatever the chatter
    assert sc.check_step(6e-3, 0.0, scheme="implicit")
    assert sc.check_step(6e-3, 1.0, scheme="implicit")
    assert not sc.check_step(4e-3, 1.0, scheme="implicit")
    assert sc.check_step(math.inf, 0.0, scheme="implicit")  # a window that blew up
    np.testing.assert_array_equal(sc.step_flag_value([1e-2, 1e-2], [0.0, 1.0]), [0.0, 1e-2])
    np.testing.assert_array_equal(sc.step_flag_value([1e-2, 1e-2], [0.0, 1.0], "implicit"),
                                  [1e-2, 1e-2])
    with pytest.raises(ValueError, match="scheme"):
        sc.check_step(1.0, 1.0, scheme="semi-implicit")


def test_flag_quality_figure_is_drawn(tmp_path):
    from PIL import Image

    from floedem.plots.convergence import plot_flag_quality

    table = fq.flag_quality(synthetic_study())
    png = plot_flag_quality(table, tmp_path / "flag_quality.png")
    with Image.open(png) as im:
        assert im.size == (3000, 1600)  # 15 x 8 in at 200 dpi
    assert not list(tmp_path.glob(".*.part"))  # written atomically


# --------------------------------------------------------------------------------------
# the study's tables: a failed write leaves the table it would have replaced
# --------------------------------------------------------------------------------------


def synthetic_stability():
    """A stability dataset with the kv of the synthetic study (stability.stability_dataset)."""
    limits = [dict(kv=kv, sf_exception=0.7, sf_exception_upper=0.8,
                   sf_exception_displacement=0.75, sf_exception_displacement_upper=0.85,
                   energy_residual_stable_max=0.01, sf_energy=0.3, sf_energy_upper=0.4,
                   dt_oscillator=1e-4, sf_two_disks=0.5, energy_reference=1.0,
                   exception_before_nonfinite=1,
                   trials=[dict(safety_factor=0.1, step=10, kinetic_energy=1.0, wall_s=0.1,
                                finite_before=1, energy_check=1, energy_residual=0.01,
                                status="completed", what="")])
              for kv in (100.0, 2000.0)]
    vp = {kv: [dict(safety_factor=2.0, status="completed", finite=1, chatter=0.1)]
          for kv in (100.0, 2000.0)}
    large = [dict(kv=100.0, N=1000, safety_factor=0.2, steps=10, wall_s=1.0,
                  particle_steps_per_s=1e7, status="completed")]
    return st.stability_dataset(limits, vp, large, {})


def failing_to_csv(monkeypatch):
    """Every DataFrame.to_csv writes a line of its table, then fails (a full disk)."""
    def to_csv(self, path, *args, **kwargs):
        Path(path).write_text("kv,ratio\n1,")
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(pd.DataFrame, "to_csv", to_csv)


def run_script(name, **snakemake):
    runpy.run_path(str(SCRIPTS / name), init_globals={"snakemake": SimpleNamespace(**snakemake)})


@pytest.mark.parametrize("script", ["runtime_vs_error.py", "stability_table.py"])
def test_a_failed_table_write_leaves_the_old_table(tmp_path, monkeypatch, script):
    """rule runtime_vs_error and rule stability: the table is written whole or not at all (via
    a temporary file, io.write_csv_atomic): a write that fails half-way leaves the table of
    the previous run as it was, and no partial file."""
    study = synthetic_study()
    cases = []
    for k in range(study.sizes["case"]):
        run = study.isel(run=study["case_index"].values == k).drop_vars(
            [v for v in study.data_vars if v.startswith("case_")])
        run.attrs.update({name: float(study[f"case_{name}"].values[k]) for name in cv.CASE_ATTRS})
        run.attrs.update({a: study.attrs[a] for a in ("mu", "e_c", "orientation", "seed",
                                                     "neighbour_margin", "tolerance",
                                                     "perturbation_safety_factor",
                                                     "bisection_steps", "perturbations")})
        cases.append(io.write_atomic(run, tmp_path / f"case{k}.nc"))
    io.write_atomic(study, tmp_path / "study.nc")
    io.write_atomic(synthetic_stability(), tmp_path / "stability.nc")
    table = tmp_path / "tables" / "table.csv"
    table.parent.mkdir()
    jobs = {
        "runtime_vs_error.py": dict(input=cases, params=SimpleNamespace(main_n=1000),
                                    output=SimpleNamespace(nc=str(tmp_path / "out.nc"),
                                                           table=str(table))),
        "stability_table.py": dict(input=SimpleNamespace(study=str(tmp_path / "study.nc"),
                                                         stability=str(tmp_path / "stability.nc")),
                                   params=SimpleNamespace(defaults={100.0: 0.2, 2000.0: 0.3}),
                                   output=[str(table)]),
    }
    job = dict(jobs[script], log=[str(tmp_path / "job.log")])
    run_script(script, **job)  # the previous run's table
    old = table.read_text()
    assert len(old.splitlines()) > 2
    failing_to_csv(monkeypatch)
    with pytest.raises(OSError, match="disk full"):
        run_script(script, **job)
    assert table.read_text() == old
    assert sorted(p.name for p in table.parent.iterdir()) == ["table.csv"]


# --------------------------------------------------------------------------------------
# the config of the implicit cases (convergence.implicit)
# --------------------------------------------------------------------------------------


def _programme():
    import yaml

    root = Path(__file__).resolve().parents[1]
    config = yaml.safe_load((root / "config" / "config.yaml").read_text())
    schema = yaml.safe_load((root / "workflow" / "schemas" / "config.schema.yaml").read_text())
    return config, schema


def test_the_implicit_cases_of_the_config():
    import jsonschema

    from floedem.workflow import convergence as wc
    from floedem.workflow.programme import check_programme

    config, schema = _programme()
    jsonschema.validate(config, schema)
    check_programme(config)
    imp = config["convergence"]["implicit"]
    files = wc.implicit_case_files(config)
    assert len(files) == len(imp["kv"]) * len(config["convergence"]["ratios"]) * len(imp["solvers"])
    assert "results/benchmarks/convergence/implicit_kv2000_ratio-2.5_N1000_solver0.nc" in files
    w = SimpleNamespace(kv="2000", ratio="-2.5", n="1000", solver="1")
    assert wc.implicit_reference(config, w) == "results/benchmarks/convergence/kv2000_ratio-2.5_N1000.nc"
    s = wc.implicit_settings(config, w)
    assert (s["solver"]["max_sweeps"], s["solver"]["relaxation"]) == (5, 1.0)
    cv.ImplicitSettings(**s).validate()
    assert wc.case_base(config, w)["scheme"] == "explicit"  # the reference stays explicit
    # an implicit kv without an explicit case to measure it against
    bad = {**config, "convergence": {**config["convergence"], "implicit": {**imp, "kv": [25, 500]}}}
    with pytest.raises(ValueError, match=r"convergence\.implicit\.kv\[1\]"):
        check_programme(bad)
    twice = {**imp, "solvers": [imp["solvers"][0], dict(imp["solvers"][0])]}
    with pytest.raises(ValueError, match=r"convergence\.implicit\.solvers\[1\]"):
        check_programme({**config, "convergence": {**config["convergence"], "implicit": twice}})
    # a misspelled key is refused by the schema
    typo = {**imp, "solver": imp["solvers"]}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({**config, "convergence": {**config["convergence"], "implicit": typo}},
                            schema)
    without = {k: v for k, v in config["convergence"].items() if k != "implicit"}
    assert wc.implicit_case_files({**config, "convergence": without}) == []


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
