"""The half-step check of floedem.runs.step_check: the window's change against an analytic
lattice and a NumPy reference, relative to the yield point's mean stress, the flags an
experiment carries, the rule of each scheme, and bad arguments refused."""

import dataclasses
import math
import warnings

import numpy as np
import pytest

import kernel_samples as samples
from floedem import Phase, run_phase, time_step
from floedem.runs import step_check as sc
from floedem.runs.experiment import Experiment, run_experiment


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
