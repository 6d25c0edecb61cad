"""Numerical stability stress tests (the fast ones; the limits themselves are found by
`snakemake -j2 benchmarks`, results/tables/stability.csv), and the error estimates of the
run-time-against-error study.

- In the elastic phase the kernel's InstabilityError fires, on a finite state, before any
  non-finite value, across a sweep of large safety factors.
- The viscous-plastic phase cannot blow up: far past its limit it stays finite, and the
  chatter flag (floedem.runs.checks) marks it; run_experiment warns.
- Extreme but valid parameters, in short runs, complete with finite output or raise
  InstabilityError; never a crash or NaN.
- A long run (ten times the paper's duration) on a small sample keeps the kinetic energy
  bounded, every disk in the cell and the contact count smooth.
"""

import dataclasses
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

import kernel_samples as samples
from floedem import InstabilityError, Phase, State, run_phase, time_step
from floedem.runs import checks, stress_error
from floedem.studies import convergence as cv
from floedem.runs.experiment import Experiment, run_experiment

KS = 2.5e5


def steps_phase(state, phase, steps, n_intervals=1):
    """``phase`` lasting ``steps`` time steps at its own safety factor."""
    unit = phase.safety_factor * time_step(state, phase)[1]
    duration = steps * unit
    return dataclasses.replace(phase, duration=duration, interval=duration / n_intervals)


def finite_run(state, phase):
    """Run; return ("completed", result, state) with every output finite, or ("unstable",
    error, None) for an InstabilityError at a finite step after finite intervals. Anything
    else fails the test."""
    seen = []
    try:
        out, res = run_phase(state, phase, seen.append)
    except InstabilityError as e:
        assert e.step >= 0 and math.isfinite(e.time)
        assert all(math.isfinite(float(v)) for info in seen for v in info.values())
        return "unstable", e, None
    for name, a in res.intervals.items():
        assert np.all(np.isfinite(np.asarray(a))), name
    for name in ("x", "v", "omega", "cell", "ft"):
        assert np.all(np.isfinite(getattr(out, name))), name
    return "completed", res, out


# --------------------------------------------------------------------------------------
# the elastic phase blows up loudly
# --------------------------------------------------------------------------------------

LARGE_FACTORS = (0.8, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0, 100.0, 1e3, 1e4)


@pytest.mark.parametrize("cn", [0.0, 25.0, 2000.0])
def test_instability_fires_before_any_nonfinite_value(cn):
    state = samples.dense(8, 8, seed=7, spacing=0.93)
    outcomes = {}
    for sf in LARGE_FACTORS:
        phase = Phase(duration=1.0, interval=1.0, law="elastic", kn=KS, ks=KS, cn=cn, mu=0.5,
                      strain_rate=(0.02, -0.02), safety_factor=sf)
        status, info, _ = finite_run(state.copy(), steps_phase(state, phase, 400, 4))
        if status == "unstable":
            # caught while every value was still finite: a disk moved too far in one step
            assert "non-finite" not in info.what, (sf, info.what)
        outcomes[sf] = status
    assert all(outcomes[sf] == "unstable" for sf in LARGE_FACTORS if sf >= 2.0), outcomes


# --------------------------------------------------------------------------------------
# the viscous-plastic phase fails silently, and the chatter flag catches it
# --------------------------------------------------------------------------------------


def test_viscous_plastic_past_its_limit_stays_finite():
    state = samples.dense(8, 8, seed=7, spacing=0.93)
    for sf in (1.0, 2.0, 5.0, 20.0):
        for kv in (25.0, 2000.0):
            phase = Phase(duration=1.0, interval=1.0, kv=kv, strain_rate=(0.02, -0.02),
                          safety_factor=sf)
            status, _, _ = finite_run(state.copy(), steps_phase(state, phase, 400, 2))
            assert status == "completed", (sf, kv)


def test_chatter_is_flagged_and_warned(small_stages):
    sample = small_stages["relax"]
    exp = Experiment(kv=100.0, duration=0.004, interval=0.002, safety_factor=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error", checks.ChatterWarning)
        calm = run_experiment(sample, exp)
    assert calm.attrs["chatter_flagged"] == 0 and not checks.check_chatter(calm)
    with pytest.warns(checks.ChatterWarning, match="CHATTER.*safety factor 2"):
        loud = run_experiment(sample, dataclasses.replace(exp, safety_factor=2.0))
    assert loud.attrs["chatter_flagged"] == 1
    assert checks.check_chatter(loud) and checks.chatter_statistic(loud) > checks.CHATTER_THRESHOLD
    with pytest.raises(checks.ChatterError, match="exceeds the threshold"):
        checks.check_chatter(loud, strict=True)
    assert np.all(np.isfinite(loud["stress"].values))


# --------------------------------------------------------------------------------------
# extreme but valid parameters
# --------------------------------------------------------------------------------------


def polydisperse(n, seed, ratio=20.0):
    """Diameters log-uniform over a factor ``ratio`` at random positions, area fraction 0.8."""
    rng = np.random.default_rng(seed)
    d = samples.MEAN_D * ratio ** rng.uniform(-0.75, 0.25, n)
    side = math.sqrt(np.sum(np.pi * d**2 / 4) / 0.8)
    cell = np.array([side, side])
    return State.from_disks(rng.random((n, 2)) * cell, 0.5 * d, cell)


BASE = dict(kv=100.0, mu=0.5, pstar=0.00625, strain_rate=(0.02, -0.02))
EXTREMES = {
    "kv 1": dict(kv=1.0),
    "kv 1e5": dict(kv=1e5),
    "mu 0": dict(mu=0.0),
    "mu 10": dict(mu=10.0),
    "P* 1e-6": dict(pstar=1e-6),
    "P* 1": dict(pstar=1.0),
    "rates 1e-6": dict(strain_rate=(1e-6, 1e-6)),
    "rates 1 convergent": dict(strain_rate=(1.0, 1.0)),
    "rates 1 divergent": dict(strain_rate=(-1.0, -1.0)),
    "rates 1 shear": dict(strain_rate=(1.0, -1.0)),
    "everything at once": dict(kv=1e5, mu=10.0, pstar=1e-6, strain_rate=(1.0, -1.0)),
    "everything, other end": dict(kv=1.0, mu=0.0, pstar=1.0, strain_rate=(-1e-6, 1.0)),
}
SYSTEMS = {
    "N 16": lambda: samples.dense(4, 4, seed=3),
    "N 2000": lambda: samples.dense(50, 40, seed=3),
    "polydisperse x20": lambda: polydisperse(400, seed=5),
}


@pytest.mark.parametrize("system", SYSTEMS.keys())
@pytest.mark.parametrize("law", ["viscous_plastic", "elastic"])
@pytest.mark.parametrize("extreme", EXTREMES.keys())
def test_extreme_parameters_complete_or_raise(system, law, extreme):
    state = SYSTEMS[system]()
    params = dict(BASE, **EXTREMES[extreme])
    if law == "elastic":
        params.update(kn=KS, cn=params.pop("kv"), pstar=params["pstar"])
    phase = Phase(duration=1.0, interval=1.0, law=law, safety_factor=0.5, **params)
    status, _, _ = finite_run(state, steps_phase(state, phase, 2000, 2))
    assert status in ("completed", "unstable")


# --------------------------------------------------------------------------------------
# a long run
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("kv, paper_duration, interval, sf", [
    (100.0, 0.1, 0.02, 0.3),
    (2000.0, 0.03, 0.006, 0.3),
])
def test_long_run_stays_bounded_in_the_cell_and_smooth(small_stages, kv, paper_duration,
                                                       interval, sf):
    """Ten times the paper's duration in pure shear on the small prepared sample."""
    state = small_stages["relax"].state.copy()
    cell0 = state.cell.copy()
    phase = Phase(duration=10 * paper_duration, interval=interval, kv=kv, mu=0.5,
                  strain_rate=(0.02, -0.02), safety_factor=sf)
    status, res, out = finite_run(state, phase)
    assert status == "completed"
    iv = res.intervals
    ke = np.asarray(iv["kinetic_energy"])[1:]
    assert ke.max() <= 10 * np.median(ke), ke          # no growth, no burst
    contacts = np.asarray(iv["contacts"])
    assert contacts.min() > 0.5 * state.n               # the network holds
    assert np.max(np.abs(np.diff(contacts)) / contacts[1:]) < 0.05, contacts
    out, _ = run_phase(out, dataclasses.replace(phase, duration=interval))  # it continues
    expected = cell0 * np.exp(-np.array(phase.strain_rate) * (10 * paper_duration + interval))
    np.testing.assert_allclose(out.cell, expected, rtol=1e-4)
    rel = out.x / out.cell
    assert np.all((rel > -0.25) & (rel < 1.25)), "a disk escaped the cell"


# --------------------------------------------------------------------------------------
# the error estimates of the study
# --------------------------------------------------------------------------------------


def test_richardson_recovers_a_first_order_error():
    h = [0.02, 0.05, 0.1]
    err = [0.0, 3e-3 * (0.05 - 0.02), 3e-3 * (0.1 - 0.02)]  # e(h) - e(h0), first order
    r = cv.richardson(h, err)
    assert r["richardson_first_order"] == pytest.approx(3e-3 * 0.02)
    assert r["observed_order"] == pytest.approx(1.0, abs=1e-6)
    assert r["richardson_observed"] == pytest.approx(3e-3 * 0.02, rel=1e-5)
    quad = [0.0, 0.05**2 - 0.02**2, 0.1**2 - 0.02**2]
    assert cv.richardson(h, quad)["observed_order"] == pytest.approx(2.0, abs=1e-6)
    assert math.isnan(cv.richardson(h, [0.0, 1e-3, 5e-4])["observed_order"])  # noise


def test_pure_shear_error_relative_to_the_mean_stress():
    """Pure shear, reference sigma_c = 3, sigma_v = 1 (p = 2, sigma1' = 1): a run at 3.03,
    0.97 is 1% off by the old measure (0.03 over the larger principal stress 3) but 3% off in
    sigma1'; relative to the mean stress its deviatoric error is 0.03 / 2 = 1.5%, the old one
    times sigma_c / p = 1.5, and its mean stress is exact."""
    old = max(abs(3.03 - 3.0), abs(0.97 - 1.0)) / 3.0
    mean, dev = stress_error.rel_errors(3.03, 0.97, 3.0, 1.0)
    assert old == pytest.approx(0.01)
    assert mean == pytest.approx(0.0, abs=1e-15) and dev == pytest.approx(0.015)
    assert stress_error.rel_error(3.03, 0.97, 3.0, 1.0) == pytest.approx(old * 1.5)
    # an error of the mean stress alone: both principal stresses up by 0.02
    mean, dev = stress_error.rel_errors(3.02, 1.02, 3.0, 1.0)
    assert mean == pytest.approx(0.01) and dev == pytest.approx(0.0, abs=1e-15)


def test_isotropic_error_is_finite_where_sigma1_prime_is_zero():
    """Isotropic convergence: sigma1' of the reference is 0, the error relative to the mean
    stress (2) is finite: 0.02 / 2."""
    mean, dev = stress_error.rel_errors(2.02, 1.98, 2.0, 2.0)
    assert mean == pytest.approx(0.0, abs=1e-15) and dev == pytest.approx(0.01)
    assert stress_error.rel_errors(2.0, 2.0, 2.0, 2.0) == (0.0, 0.0)


def test_errors_of_arrays_and_of_a_zero_reference():
    c, v = np.array([0.52, 0.5, 0.0]), np.array([0.1, 0.14, 0.0])
    mean, dev = stress_error.rel_errors(c, v, 0.5, 0.1)  # divergence: p_ref = 0.3 of its own window
    np.testing.assert_allclose(mean, [0.01 / 0.3, 0.02 / 0.3, 1.0])
    np.testing.assert_allclose(dev, [0.01 / 0.3, 0.02 / 0.3, 0.2 / 0.3])
    np.testing.assert_array_equal(stress_error.rel_error(c, v, 0.5, 0.1), np.maximum(mean, dev))
    assert stress_error.rel_errors(0.0, 0.0, 0.0, 0.0) == (0.0, 0.0)  # no stress, no error
    assert stress_error.rel_errors(1e-3, 0.0, 0.0, 0.0)[0] == math.inf


def test_the_checks_import_neither_the_experiment_nor_the_studies():
    """No import loop: the flags and the half-step check import no experiment and no study,
    the experiment imports no study."""
    def loaded(module):
        code = f"import sys, {module}; print(' '.join(sorted(sys.modules)))"
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True).stdout.split()
        return {m for m in out if m.startswith("floedem.")}

    for module in ("floedem.runs.checks", "floedem.runs.stress_error"):
        assert not loaded(module) & {"floedem.runs.experiment", "floedem.studies", "floedem.runs.step_check"}
    assert "floedem.runs.experiment" not in loaded("floedem.runs.step_check")
    assert not {m for m in loaded("floedem.runs.experiment") if m.startswith("floedem.studies")}
