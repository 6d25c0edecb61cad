"""The tangentially implicit variant of the implicit scheme (``solver.tangential = "implicit"``,
kernel/cpp/Implicit.h): the tangential spring at the new velocity too, each contact's 2-D
problem solved exactly in a nonsmooth Gauss-Seidel. Checked against the closed form of one
contact, a slow NumPy Gauss-Seidel on the assembled problem, Siconos' Lemke solver on the
problem written as an LCP (where installed), the two-disk oscillator past the lagged scheme's
limit, and the settings' validation; the lagged default is the scheme of
tests/test_kernel_implicit.py."""

import json
import math
import subprocess

import numpy as np
import pytest

import kernel_samples as samples
import reference
from floedem import Phase, State, _kernel, implicit_time_step, run_phase
from floedem.core import SolverSettings
from test_kernel_implicit import (CONVERGED, PSTAR, SICONOS, fixed_step, siconos_available,
                                  warm_state)

TANGENT = dict(CONVERGED, tangential="implicit")  # a solver: block


@pytest.mark.parametrize("case", ["sticking", "sliding", "sliding back", "failing"])
def test_two_disks_one_step_closed_form(case):
    """One contact: W's 2x2 block is diagonal (normal and tangential rows orthogonal in
    translation, the rotation in the tangential row only), so the step is F = clamp(-kv un0 /
    (1 + a), 0, P*), a = kv dt (1/m_1 + 1/m_2), and T = clamp((T_old - ks dt ut0) / (1 + b),
    -mu F, mu F), b = ks dt^2 (1/m_1 + 1/m_2 + r_1^2/I_1 + r_2^2/I_2): backward Euler of the
    spring, the cap against the new normal force."""
    kv, closing, t_old, spin = {"sticking": (5.0, 1e-4, 1e-3, 0.01),
                                "sliding": (5.0, 1e-4, 0.0, 20.0),
                                "sliding back": (5.0, 1e-4, 4e-4, -20.0),
                                "failing": (100.0, 0.05, 0.0, 5.0)}[case]
    angle, sep, dt, mu, ks, rate, r = 0.3, 0.045, 1e-4, 0.5, 2.5e5, (0.02, -0.01), (0.02, 0.03)
    state = State.from_kernel(_kernel.refresh_neighbours(
        samples.two_disks(sep, angle=angle, r=r).to_kernel(), 0.01))
    assert state.pairs.shape[0] == 1
    state.ft = np.array([t_old])
    n = np.array([math.cos(angle), math.sin(angle)])
    t = np.array([-n[1], n[0]])
    state.v = np.array([0.5 * closing * n, -0.5 * closing * n])
    state.omega = np.array([spin, 0.0])
    out, _ = fixed_step(state, dt, kv=kv, mu=mu, ks=ks, strain_rate=rate, solver=TANGENT)
    m, inertia = state.mass, state.inertia
    space = -np.array(rate) * sep * n
    un0 = -closing + space @ n
    ut0 = space @ t - spin * r[0]
    a = kv * dt * np.sum(1 / m)
    b = ks * dt * dt * (np.sum(1 / m) + np.sum(np.array(r) ** 2 / inertia))
    f = min(PSTAR, max(0.0, -kv * un0 / (1 + a)))
    trial = (t_old - ks * dt * ut0) / (1 + b)
    ft = float(np.clip(trial, -mu * f, mu * f))
    assert {"sticking": abs(trial) < mu * f, "sliding": trial > mu * f,
            "sliding back": trial < -mu * f, "failing": f == PSTAR}[case]
    assert out.fn[0] == pytest.approx(f, rel=1e-12)
    assert out.ft[0] == pytest.approx(ft, rel=1e-12)
    force = f * n + ft * t
    np.testing.assert_allclose(out.v[1], state.v[1] + dt * force / m[1], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(out.omega, state.omega - np.array(r) * ft * dt / inertia,
                               rtol=1e-12, atol=1e-15)
    if case == "sticking":  # the spring's law holds at the new velocity
        ut_new = (out.v[1] - out.v[0]) @ t + space @ t - out.omega @ np.array(r)
        assert ft == pytest.approx(t_old - ks * dt * ut_new, rel=1e-9)


# slow enough for every regime: failing, creeping and open normal rows, sticking and sliding
LAW = dict(kv=50.0, mu=0.5, strain_rate=(0.02, -0.01))


def one_step(seed, dt, nx=5, ny=5):
    state = warm_state(seed, nx, ny, speed=5e-4, spin=0.05)
    out, res = fixed_step(state, dt, solver=TANGENT, **LAW)
    ref = reference.Reference.from_state(state)
    law = reference.Law(kv=LAW["kv"], mu=LAW["mu"], ex=0.02, ey=-0.01, dt=dt, pstar=PSTAR)
    prob = ref.tangent_problem(law)
    c = prob["c"]
    got = {(int(a), int(b)): (float(f), float(g))
           for (a, b), f, g in zip(out.pairs, out.fn, out.ft)}
    kernel = np.array([got[(int(a), int(b))] for a, b in zip(c["i"], c["j"])])
    warm = {(int(a), int(b)): float(f) for (a, b), f in zip(state.pairs, state.fn)}
    warm_f = np.array([warm.get((int(a), int(b)), 0.0) for a, b in zip(c["i"], c["j"])])
    return state, out, law, prob, kernel, warm_f


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("dt", [2e-5, 2e-4])
def test_one_step_matches_the_numpy_gauss_seidel(seed, dt):
    """The kernel's step (coloured, over-relaxed, warm-started sweeps) against plain nonsmooth
    Gauss-Seidel on the assembled problem, and the velocities and spins it produces, at a
    step under the lagged scheme's limit and at ten times it."""
    state, out, law, prob, kernel, warm_f = one_step(seed, dt)
    f, ft, _ = reference.tangent_nsgs(prob, law, warm_f, prob["t_old"])
    sliding = np.abs(np.abs(ft) - law.mu * f) <= 1e-12 * PSTAR
    assert np.sum(f >= PSTAR) > 0 and np.sum(f == 0) > 0 and np.sum((f > 0) & (f < PSTAR)) > 0
    assert 0 < np.sum(sliding & (f > 0)) < np.sum(f > 0)  # sticking and sliding contacts
    np.testing.assert_allclose(kernel[:, 0], f, rtol=1e-8, atol=1e-10 * PSTAR)
    np.testing.assert_allclose(kernel[:, 1], ft, rtol=1e-8, atol=1e-10 * PSTAR)
    gen = prob["minv"] * (prob["jac"].T @ np.concatenate([f, ft])) * dt
    vel = np.concatenate([state.v, state.omega[:, None]], axis=1).reshape(-1) + gen
    np.testing.assert_allclose(out.v, vel.reshape(-1, 3)[:, :2], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(out.omega, vel.reshape(-1, 3)[:, 2], rtol=1e-8, atol=1e-9)


SICONOS_SCRIPT = """
import json, sys
import numpy as np
import siconos.numerics as sn
d = np.load(sys.argv[1])
M, q = d["M"], d["q"]
z, w = np.zeros(len(q)), np.zeros(len(q))
info = sn.lcp_lexicolemke(sn.LCP(M, q), z, w, sn.SolverOptions(sn.SICONOS_LCP_LEMKE))
print(json.dumps({"info": int(info), "z": z.tolist()}))
"""


@pytest.mark.skipif(not siconos_available(),
                    reason="Siconos (Debian's python3-siconos, `make siconos`) not installed")
@pytest.mark.parametrize("seed,dt", [(4, 2e-5), (5, 2e-5), (4, 2e-4)])
def test_one_step_matches_siconos_lemke(seed, dt, tmp_path):
    """The same step from Siconos 4.4's lexicographic Lemke (a pivoting method, nothing like
    Gauss-Seidel) on the step written as an LCP (reference.tangent_lcp: the 2-D Coulomb cap
    is polyhedral, T = T+ - T-, the slip rate its multiplier)."""
    _, _, law, prob, kernel, _ = one_step(seed, dt, 4, 4)
    mat, q = reference.tangent_lcp(prob, law)
    f = tmp_path / "problem.npz"
    np.savez(f, M=mat, q=q)
    run = subprocess.run([SICONOS, "-c", SICONOS_SCRIPT, str(f)], capture_output=True,
                         text=True, check=True)
    sol = json.loads(run.stdout.strip().splitlines()[-1])
    assert sol["info"] == 0
    m = len(prob["t_old"])
    z = np.array(sol["z"])
    lemke_f, lemke_t = z[:m], z[m:2 * m] - z[2 * m:3 * m]
    assert 0 < np.sum(lemke_f >= PSTAR * (1 - 1e-12)) < m
    np.testing.assert_allclose(kernel[:, 0], lemke_f, rtol=1e-8, atol=1e-10 * PSTAR)
    np.testing.assert_allclose(kernel[:, 1], lemke_t, rtol=1e-8, atol=1e-10 * PSTAR)


@pytest.mark.parametrize("r", [(0.025, 0.025), (0.018, 0.03)])
def test_two_disk_tangential_oscillator_is_stable_past_the_lagged_limit(r):
    """The two-disk tangential oscillator of test_kernel_implicit's lagged case, which flips
    from cap to cap from 1.03 times implicit_time_step: taken implicitly it stays bounded (no
    slip reversal, the force under a hundredth of the lagged scheme's first spring force) at
    1.03, 3 and 10 times it, and a step past the rule is not above a stable limit (it has
    none)."""
    heavy, kv, mu = 1e4, 1.0, 1e3
    state = samples.two_disks(0.98 * sum(r), r=r, heavy=heavy)
    state.v = np.array([[0.005, 0.0], [-0.005, 0.0]])
    state.omega = np.array([0.05, 0.0])
    phase = Phase(duration=1.0, interval=1.0, scheme="implicit", kv=kv, mu=mu, pstar=1e3)
    limit = implicit_time_step(state, phase)
    ft0 = 2.5e5 * limit * 0.05 * r[0]  # the lagged scheme's first spring force at the limit
    for sf in (1.03, 3.0, 10.0):
        dt = sf * limit
        out, res = fixed_step(state, dt, duration=120 * dt, kv=kv, mu=mu, pstar=1e3,
                              solver=TANGENT)
        assert not res.above_stable_limit
        assert res.intervals["slip_reversal"][0] == 0
        # the lagged scheme's force grows to the cap (about 10 N here) past 1.03: this one
        # decays to the spring's quasi-static share of the closing disks' geometry
        assert abs(out.ft[0]) < 0.01 * ft0


def test_the_lagged_setting_is_the_default():
    """``tangential: lagged`` is today's scheme bit for bit; ``implicit`` a different one."""
    state = samples.dense(6, 6, seed=7)
    phase = dict(duration=4e-4, interval=2e-4, kv=2000.0, mu=0.5, strain_rate=(0.5, -0.5),
                 scheme="implicit", safety_factor=0.5)
    _, default = run_phase(state, Phase(**phase))
    _, lagged = run_phase(state, Phase(**phase, solver=dict(tangential="lagged")))
    _, implicit = run_phase(state, Phase(**phase, solver=dict(tangential="implicit")))
    for name in ("stress", "solver_sweeps", "kinetic_energy"):
        assert np.array_equal(default.intervals[name], lagged.intervals[name]), name
    assert not np.array_equal(default.intervals["stress"], implicit.intervals["stress"])
    assert SolverSettings().tangential == "lagged"


@pytest.mark.parametrize("value", ["explicit", "Implicit", 1, None])
def test_a_bad_tangential_setting_is_refused(value):
    with pytest.raises(ValueError, match=r"solver.tangential must be one of .*got " +
                       repr(value).replace("(", r"\(")):
        run_phase(samples.dense(4, 4, seed=1),
                  Phase(duration=1e-4, interval=1e-4, scheme="implicit",
                        solver=dict(tangential=value)))


@pytest.mark.parametrize("omega_t", [0.0, 1.0, 0.6, 1.7])
def test_one_sweep_over_relaxes_each_row_by_its_own_factor(omega_t):
    """One contact, one sweep from a warm start (F0, T0): each row's scalar problem has its
    exact root g = clamp(-kv un0 / (1 + a)) (normal) and h = (T_old - ks dt ut0) / (1 + b)
    (tangential) whatever the warm start, so the sweep gives F = clamp(F0 + omega (g - F0),
    0, P*) and T = clamp(T0 + omega_t (h - T0), -mu F, mu F), omega_t the
    ``tangential_relaxation`` (0: the ``relaxation``)."""
    angle, sep, dt, mu, ks, kv, rate, r = 0.3, 0.045, 1e-4, 0.5, 2.5e5, 5.0, (0.02, -0.01), (0.02, 0.03)
    omega, f0, t_old, closing, slip = 1.4, 2e-4, 3e-5, 1e-4, -1e-7
    state = State.from_kernel(_kernel.refresh_neighbours(
        samples.two_disks(sep, angle=angle, r=r).to_kernel(), 0.01))
    state.fn, state.ft = np.array([f0]), np.array([t_old])
    n = np.array([math.cos(angle), math.sin(angle)])
    t = np.array([-n[1], n[0]])
    spin = ((-np.array(rate) * sep * n) @ t - slip) / r[0]  # a tangential speed of `slip`
    state.v = np.array([0.5 * closing * n, -0.5 * closing * n])
    state.omega = np.array([spin, 0.0])
    solver = dict(tangential="implicit", max_sweeps=1, relaxation=omega,
                  tangential_relaxation=omega_t, fail_factor=math.inf)
    out, res = fixed_step(state, dt, kv=kv, mu=mu, ks=ks, strain_rate=rate, solver=solver)
    m, inertia = state.mass, state.inertia
    space = -np.array(rate) * sep * n
    un0, ut0 = -closing + space @ n, space @ t - spin * r[0]
    a = kv * dt * np.sum(1 / m)
    b = ks * dt * dt * (np.sum(1 / m) + np.sum(np.array(r) ** 2 / inertia))
    g = min(PSTAR, max(0.0, -kv * un0 / (1 + a)))
    h = (t_old - ks * dt * ut0) / (1 + b)
    f = min(PSTAR, max(0.0, f0 + omega * (g - f0)))
    t0 = min(mu * f0, max(-mu * f0, t_old))
    ft = float(np.clip(t0 + (omega_t or omega) * (h - t0), -mu * f, mu * f))
    assert 0 < f < PSTAR and abs(ft) < mu * f  # the rows inside their bounds: the factors show
    assert res.solver_sweeps_max == 1
    assert out.fn[0] == pytest.approx(f, rel=1e-12)
    assert out.ft[0] == pytest.approx(ft, rel=1e-12)


@pytest.mark.parametrize("omega_t", [1.0, 0.7])
def test_a_tangential_relaxation_solves_the_same_step(omega_t):
    """Solved to convergence, the step does not depend on how the sweeps relax: the normal
    row at omega 1.4 and the tangential row at omega_t give the NumPy Gauss-Seidel's
    solution; ``tangential_relaxation`` 0 is the relaxation's bit for bit."""
    seed, dt = 2, 2e-4
    state, _, law, prob, _, warm_f = one_step(seed, dt)
    f, ft, _ = reference.tangent_nsgs(prob, law, warm_f, prob["t_old"])
    c = prob["c"]
    solver = dict(TANGENT, relaxation=1.4, tangential_relaxation=omega_t)
    out, _ = fixed_step(state, dt, solver=solver, **LAW)
    got = {(int(a), int(b)): (float(x), float(y)) for (a, b), x, y in zip(out.pairs, out.fn, out.ft)}
    kernel = np.array([got[(int(a), int(b))] for a, b in zip(c["i"], c["j"])])
    np.testing.assert_allclose(kernel[:, 0], f, rtol=1e-8, atol=1e-10 * PSTAR)
    np.testing.assert_allclose(kernel[:, 1], ft, rtol=1e-8, atol=1e-10 * PSTAR)
    same, _ = fixed_step(state, dt, solver=dict(TANGENT, relaxation=1.4), **LAW)
    zero, _ = fixed_step(state, dt, solver=dict(TANGENT, relaxation=1.4,
                                                tangential_relaxation=0.0), **LAW)
    assert np.array_equal(same.fn, zero.fn) and np.array_equal(same.ft, zero.ft)


@pytest.mark.parametrize("value", [-0.5, 2.0, math.nan, math.inf])
def test_a_bad_tangential_relaxation_is_refused(value):
    with pytest.raises(ValueError, match=r"solver.tangential_relaxation must lie in \(0, 2\)"):
        SolverSettings(tangential_relaxation=value).validate()


@pytest.mark.parametrize("theta", [1.0, 0.75, 0.5])
def test_the_spring_weighs_the_new_velocity_by_theta(theta):
    """One contact, sticking: T = T_old - ks dt ((1 - theta) ut0 + theta ut(v)), ut(v) = ut0 +
    dt (1/m_1 + 1/m_2 + r_1^2/I_1 + r_2^2/I_2) T, so T = (T_old - ks dt ut0) / (1 + theta b):
    backward Euler at theta = 1, the trapezoidal rule at 0.5 (``tangential_theta``)."""
    angle, sep, dt, mu, ks, kv, rate, r = 0.3, 0.045, 1e-4, 0.5, 2.5e5, 5.0, (0.02, -0.01), (0.02, 0.03)
    t_old, closing, slip = 1e-5, 1e-4, -1e-7
    state = State.from_kernel(_kernel.refresh_neighbours(
        samples.two_disks(sep, angle=angle, r=r).to_kernel(), 0.01))
    state.ft = np.array([t_old])
    n = np.array([math.cos(angle), math.sin(angle)])
    t = np.array([-n[1], n[0]])
    spin = ((-np.array(rate) * sep * n) @ t - slip) / r[0]
    state.v = np.array([0.5 * closing * n, -0.5 * closing * n])
    state.omega = np.array([spin, 0.0])
    solver = dict(TANGENT, tangential_theta=theta)
    out, _ = fixed_step(state, dt, kv=kv, mu=mu, ks=ks, strain_rate=rate, solver=solver)
    m, inertia = state.mass, state.inertia
    space = -np.array(rate) * sep * n
    ut0 = space @ t - spin * r[0]
    b = ks * dt * dt * (np.sum(1 / m) + np.sum(np.array(r) ** 2 / inertia))
    ft = (t_old - ks * dt * ut0) / (1 + theta * b)
    assert abs(ft) < mu * out.fn[0]  # sticking
    assert out.ft[0] == pytest.approx(ft, rel=1e-10)
    ut_new = (out.v[1] - out.v[0]) @ t + space @ t - out.omega @ np.array(r)
    assert ft == pytest.approx(t_old - ks * dt * ((1 - theta) * ut0 + theta * ut_new), rel=1e-9)


def test_theta_one_is_backward_euler_bit_for_bit():
    state = samples.dense(6, 6, seed=7)
    phase = dict(duration=4e-4, interval=2e-4, kv=2000.0, mu=1.0, strain_rate=(0.02, -0.02),
                 scheme="implicit", safety_factor=3.0)  # slow: some contacts stick
    _, default = run_phase(state, Phase(**phase, solver=dict(tangential="implicit")))
    _, one = run_phase(state, Phase(**phase, solver=dict(tangential="implicit",
                                                         tangential_theta=1.0)))
    _, half = run_phase(state, Phase(**phase, solver=dict(tangential="implicit",
                                                          tangential_theta=0.5)))
    for name in ("stress", "solver_sweeps", "kinetic_energy"):
        assert np.array_equal(default.intervals[name], one.intervals[name]), name
    assert not np.array_equal(default.intervals["stress"], half.intervals["stress"])


@pytest.mark.parametrize("value", [0.4, 1.1, math.nan])
def test_a_bad_tangential_theta_is_refused(value):
    with pytest.raises(ValueError, match=r"solver.tangential_theta must lie in \[0.5, 1\]"):
        SolverSettings(tangential_theta=value).validate()
