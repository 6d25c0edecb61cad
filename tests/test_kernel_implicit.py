"""Issue 13: the implicit viscous-plastic scheme (kernel/cpp/Implicit.h). The normal force is
taken at the velocity it produces, so that a step solves 0 <= F <= P* for
(W + I / (kv dt)) F + u* / dt (u*: separating speeds without the normal forces); checked
against closed forms (two disks, a hexagonal packing, the large-kv limit), the explicit scheme
as dt -> 0, a slow NumPy reference and, where installed, Siconos' Lemke solver."""

import dataclasses
import json
import math
import os
import subprocess
import warnings

import numpy as np
import pytest

import kernel_samples as samples
import reference
from floedem import Phase, SolverError, State, _kernel, implicit_time_step, run_phase, time_step
from floedem.runs.checks import SLIP_THRESHOLD, SlipWarning

PSTAR, D = 0.00625, samples.MEAN_D
CONVERGED = dict(tolerance=1e-13, max_sweeps=100000)  # a solver: block


def fixed_step(state, dt, duration=None, **kw):
    """The implicit scheme at step dt exactly (a safety factor that makes it so)."""
    duration = dt if duration is None else duration
    base = dict(duration=duration, interval=duration, scheme="implicit", **kw)
    limit = implicit_time_step(state, Phase(**base))
    out, res = run_phase(state, Phase(**base, safety_factor=dt / limit * (1 + 1e-9)))
    assert res.dt == pytest.approx(dt, rel=1e-12)
    return out, res


# --------------------------------------------------------------------------------------
# closed forms
# --------------------------------------------------------------------------------------

# (kv, closing speed of the disks' peculiar velocities, strain rate, the force's regime)
TWO_DISK_CASES = {
    "creeping": (5.0, 1e-4, (0.02, -0.01), "interior"),
    "creeping, no deformation": (20.0, 2e-4, (0.0, 0.0), "interior"),
    "failing": (100.0, 0.05, (0.02, -0.01), "P*"),
    "separating": (100.0, -0.01, (0.02, 0.02), "zero"),
}


@pytest.mark.parametrize("case", TWO_DISK_CASES)
def test_two_disks_one_step_closed_form(case):
    """One contact: the scalar box problem. With u* the separating speed at the old velocity
    (eq. 3 with the deformation of space) and a = kv dt (1/m_1 + 1/m_2), backward Euler gives
    F = clamp(-kv u* / (1 + a), 0, P*); the tangential force is the spring -ks dt u_t capped at
    mu F (no history, so the warm start's cap is zero), and eq. (2) moves the disks by it."""
    kv, closing, rate, regime = TWO_DISK_CASES[case]
    angle, sep, dt, mu, ks = 0.3, 0.045, 1e-5, 0.5, 2.5e5
    state = samples.two_disks(sep, angle=angle, r=(0.02, 0.03))
    n = np.array([math.cos(angle), math.sin(angle)])
    t = np.array([-n[1], n[0]])
    state.v = np.array([0.5 * closing * n, -0.5 * closing * n])
    out, res = fixed_step(state, dt, kv=kv, mu=mu, ks=ks, strain_rate=rate, solver=CONVERGED)

    m1, m2 = state.mass
    d = sep * n
    space = -np.array(rate) * d  # eps_s . (x_2 - x_1)
    u_star = -closing + space @ n
    ut = space @ t
    a = kv * dt * (1 / m1 + 1 / m2)
    f = min(PSTAR, max(0.0, -kv * u_star / (1 + a)))
    assert {"interior": 0 < f < PSTAR, "P*": f == PSTAR, "zero": f == 0}[regime]
    ft = float(np.clip(-ks * dt * ut, -mu * f, mu * f))
    force = f * n + ft * t  # on disk 2
    assert out.fn[0] == pytest.approx(f, rel=1e-12, abs=1e-18)
    assert out.ft[0] == pytest.approx(ft, rel=1e-12, abs=1e-18)
    np.testing.assert_allclose(out.v[1], state.v[1] + dt * force / m2, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(out.v[0], state.v[0] - dt * force / m1, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(out.omega, -np.array([0.02, 0.03]) * ft * dt / state.inertia,
                               rtol=1e-12, atol=1e-18)
    area = state.cell[0] * state.cell[1]
    np.testing.assert_allclose(res.intervals["stress_normal"][0], 0.05 * f * np.outer(n, n) / area,
                               rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(res.intervals["stress_tangential"][0],
                               0.05 * ft * np.outer(n, t) / area, rtol=1e-12, atol=1e-18)
    assert res.intervals["failing_fraction"][0] == (1.0 if regime == "P*" else 0.0)
    # the solved force satisfies the law at the velocity it produced
    u_new = (out.v[1] - out.v[0]) @ n + space @ n
    if regime == "interior":
        assert f == pytest.approx(-kv * u_new, rel=1e-10)
    elif regime == "P*":
        assert -kv * u_new >= PSTAR
    else:
        assert u_new >= 0


@pytest.mark.parametrize("nx,ny", [(4, 4), (6, 6)])
@pytest.mark.parametrize("kv", [100.0, 1.0])
@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_hexagonal_packing_under_isotropic_convergence(nx, ny, kv, mu):
    """Every disk has six neighbours closing at e a; by symmetry the forces on a disk cancel,
    so its velocity stays zero and each contact carries F = min(kv e a, P*) exactly: P* at
    kv = 100 (every contact failing), kv e a at kv = 1 (creeping). The interval average of
    sigma_xx = sigma_yy = sqrt(3) F d / a_k^2 over the shrinking lattice a_k = L_x,k / nx."""
    a, rate, dt, steps = 0.97 * D, 0.02, 1e-5, 20
    state = samples.hexagonal(nx, ny, a, D)
    out, res = fixed_step(state, dt, duration=steps * dt, kv=kv, mu=mu,
                          strain_rate=(rate, rate), solver=CONVERGED)
    lx = state.cell[0] * (1 - dt * rate) ** np.arange(steps)
    ak = lx / nx
    force = np.minimum(kv * rate * ak, PSTAR)
    assert (np.all(force == PSTAR) if kv == 100.0 else np.all(force < PSTAR))
    want = np.mean(np.sqrt(3.0) * force * D / ak**2)
    s = res.intervals["stress"][0]
    assert s[0, 0] == pytest.approx(want, rel=1e-10)
    assert s[1, 1] == pytest.approx(want, rel=1e-10)
    assert abs(s[0, 1]) <= 1e-10 * want and abs(s[1, 0]) <= 1e-10 * want
    assert res.intervals["failing_fraction"][0] == (1.0 if kv == 100.0 else 0.0)
    assert res.intervals["contacts"][0] == 3 * nx * ny
    np.testing.assert_allclose(out.fn, force[-1], rtol=1e-10)
    assert np.max(np.abs(out.v)) <= 1e-12


def test_implicit_tends_to_explicit_as_the_step_shrinks():
    """Both schemes are first order and consistent with the same equations: at the same step
    their difference shrinks linearly with dt (kv = 100, a small dense sample, 2 ms)."""
    state = samples.dense(8, 8, seed=3, speed=0.05, spin=2.0)
    duration = 2e-3
    kw = dict(kv=100.0, mu=0.5, strain_rate=(0.5, -0.5))
    explicit = Phase(duration=duration, interval=duration, **kw)
    _, explicit_limit, _, _ = time_step(state, explicit)
    diffs = []
    for steps in (100, 200, 400, 800):
        dt = duration / steps
        _, ex = run_phase(state, dataclasses.replace(
            explicit, safety_factor=dt / explicit_limit * (1 + 1e-9)))
        _, im = fixed_step(state, dt, duration=duration, **kw, solver=CONVERGED)
        assert ex.steps == im.steps == steps
        s = ex.intervals["stress"]
        diffs.append(np.max(np.abs(im.intervals["stress"] - s)) / np.max(np.abs(s)))
    ratios = np.array(diffs[:-1]) / np.array(diffs[1:])
    assert np.all((ratios > 1.6) & (ratios < 2.6)), (diffs, ratios)  # first order
    assert diffs[-1] < 2e-4


@pytest.mark.parametrize("kv", [1e4, 1e5, 1e6])
def test_large_kv_gives_a_rigid_contact(kv):
    """Without the plastic cap (P* out of reach) the contact becomes rigid as kv grows: after
    one step the disks' closing speed is U / (1 + a), a = kv dt W -> infinity, so the
    collision is perfectly inelastic (momentum conserved, relative normal speed -> 0)."""
    closing, dt = 0.1, 1e-5
    state = samples.two_disks(0.049)
    state.v = np.array([[0.5 * closing, 0.0], [-0.5 * closing, 0.0]])
    out, _ = fixed_step(state, dt, kv=kv, pstar=1e3, mu=0.0, solver=CONVERGED)
    a = kv * dt * np.sum(1.0 / state.mass)
    rel = out.v[0, 0] - out.v[1, 0]  # closing speed after the step
    assert rel == pytest.approx(closing / (1 + a), rel=1e-9)
    assert rel < closing / a
    np.testing.assert_allclose(state.mass @ out.v, state.mass @ state.v, atol=1e-15)


def test_large_kv_two_disks_decelerate_at_the_plastic_limit():
    """Two disks approaching at U with kv = 1e6: the contact fails (F = P*) every step while
    it closes, so the relative speed falls linearly at W P* (W = 1/m_1 + 1/m_2) and the disks
    stop after U / (W P*); then the contact is rigid (closing speed below P* / kv)."""
    closing, dt, kv = 0.05, 1e-5, 1e6
    state = samples.two_disks(0.049)
    state.v = np.array([[0.5 * closing, 0.0], [-0.5 * closing, 0.0]])
    w = float(np.sum(1.0 / state.mass))
    stop = closing / (w * PSTAR)
    n_steps = int(stop / dt) + 20
    out, res = fixed_step(state, dt, duration=n_steps * dt, kv=kv, mu=0.5, solver=CONVERGED)
    assert abs(out.v[0, 0] - out.v[1, 0]) <= PSTAR / kv
    assert out.fn[0] < PSTAR  # no longer failing
    # per step: the failing steps removed dt W P* each, the last one the rest
    failing_steps = res.intervals["failing_fraction"][0] * n_steps
    assert failing_steps == pytest.approx(stop / dt, abs=1.0)


# --------------------------------------------------------------------------------------
# independent references for one step
# --------------------------------------------------------------------------------------


def warm_state(seed, nx=5, ny=5, speed=0.05, spin=5.0):
    """A dense sample with a neighbour block, contact history and warm-start forces."""
    state = State.from_kernel(_kernel.refresh_neighbours(
        samples.dense(nx, ny, seed=seed, speed=speed, spin=spin).to_kernel(), 0.1 * D))
    rng = np.random.default_rng(seed)
    p = state.pairs.shape[0]
    state.fn = rng.uniform(0.0, PSTAR, p) * (rng.random(p) < 0.7)
    state.ft = rng.uniform(-0.3, 0.3, p) * state.fn
    return state


def problem(state):
    """The reference at the state, and the warm-start forces by pair."""
    ref = reference.Reference.from_state(state)
    warm = {(int(a), int(b)): float(f) for (a, b), f in zip(state.pairs, state.fn)}
    return ref, warm


LAW = dict(kv=2000.0, mu=0.5, strain_rate=(0.5, -0.2))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_one_step_matches_the_numpy_reference(seed):
    """The kernel's step (coloured, over-relaxed, warm-started sweeps) against the reference's
    plain projected Gauss-Seidel on the assembled matrix: the problem has one solution."""
    state = warm_state(seed)
    dt = 2e-5
    out, res = fixed_step(state, dt, solver=dict(CONVERGED, relaxation=1.5), **LAW)
    ref, warm = problem(state)
    law = reference.Law(kv=LAW["kv"], mu=LAW["mu"], ex=0.5, ey=-0.2, dt=dt, pstar=PSTAR)
    r = ref.implicit_step(law, warm)
    assert 0 < r["failing"] < r["contacts"] and np.sum(r["F"] == 0) > 0  # all three regimes
    got = {(int(a), int(b)): float(f) for (a, b), f in zip(out.pairs, out.fn)}
    np.testing.assert_allclose([got[p] for p in r["pairs"]], r["F"], rtol=1e-9, atol=1e-12 * PSTAR)
    np.testing.assert_allclose(out.v, ref.v, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(out.omega, ref.w, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res.intervals["stress_normal"][0], r["sigma_n"], rtol=1e-9)
    np.testing.assert_allclose(res.intervals["stress_tangential"][0], r["sigma_t"], rtol=1e-9,
                               atol=1e-12 * np.max(np.abs(r["sigma_n"])))


SICONOS = "/usr/bin/python3"
SICONOS_SCRIPT = """
import json, sys
import numpy as np
import siconos.numerics as sn
d = np.load(sys.argv[1])
a, q, upper = d["A"], d["q"], float(d["upper"])
m = len(q)
# box problem 0 <= F <= P* as an LCP in z = (F, lam): w = (A F + q + lam, P* - F) >= 0,
# z >= 0, z . w = 0 (lam > 0 only where F = P*, where it is -(A F + q))
M = np.block([[a, np.eye(m)], [-np.eye(m), np.zeros((m, m))]])
qq = np.concatenate([q, np.full(m, upper)])
z, w = np.zeros(2 * m), np.zeros(2 * m)
info = sn.lcp_lexicolemke(sn.LCP(M, qq), z, w, sn.SolverOptions(sn.SICONOS_LCP_LEMKE))
print(json.dumps({"info": int(info), "F": z[:m].tolist()}))
"""


def siconos_available() -> bool:
    if not os.path.exists(SICONOS):
        return False
    return subprocess.run([SICONOS, "-c", "import siconos.numerics"],
                          capture_output=True).returncode == 0


@pytest.mark.skipif(not siconos_available(),
                    reason="Siconos (Debian's python3-siconos, `make siconos`) not installed")
@pytest.mark.parametrize("seed", [4, 5])
def test_one_step_matches_siconos_lemke(seed, tmp_path):
    """The same step's normal forces from Siconos 4.4's lexicographic Lemke (a pivoting LCP
    solver, nothing like Gauss-Seidel) on the box problem written as an LCP."""
    state = warm_state(seed, 4, 4)
    dt = 2e-5
    out, _ = fixed_step(state, dt, **LAW, solver=CONVERGED)
    ref, warm = problem(state)
    law = reference.Law(kv=LAW["kv"], mu=LAW["mu"], ex=0.5, ey=-0.2, dt=dt, pstar=PSTAR)
    prob = ref.implicit_problem(law, warm)
    f = tmp_path / "problem.npz"
    np.savez(f, A=prob["A"], q=prob["q"], upper=PSTAR)
    run = subprocess.run([SICONOS, "-c", SICONOS_SCRIPT, str(f)], capture_output=True,
                         text=True, check=True)
    sol = json.loads(run.stdout.strip().splitlines()[-1])
    assert sol["info"] == 0
    lemke = np.array(sol["F"])
    c = prob["c"]
    assert 5 <= len(lemke) and 0 < np.sum(lemke >= PSTAR * (1 - 1e-12)) < len(lemke)
    assert np.sum(lemke <= 1e-12 * PSTAR) > 0
    got = {(int(a), int(b)): float(f) for (a, b), f in zip(out.pairs, out.fn)}
    kernel = [got[(int(a), int(b))] for a, b in zip(c["i"], c["j"])]
    np.testing.assert_allclose(kernel, lemke, rtol=1e-8, atol=1e-10 * PSTAR)


# --------------------------------------------------------------------------------------
# the solver's settings, its failure, bad input
# --------------------------------------------------------------------------------------


def dense_phase(**kw):
    return Phase(**dict(dict(duration=4e-4, interval=2e-4, kv=2000.0, mu=0.5,
                             strain_rate=(0.5, -0.5), scheme="implicit", safety_factor=0.5), **kw))


def test_a_solve_far_from_its_tolerance_fails_loudly():
    state = samples.dense(6, 6, seed=7)
    phase = dense_phase(solver=dict(max_sweeps=1, tolerance=1e-12, fail_factor=10.0))
    with pytest.raises(SolverError, match=r"step 0 .*residual of .* P\* after 1 sweeps.*"
                                          r"tolerance of 1e-12 P\*") as err:
        run_phase(state, phase)
    assert err.value.step == 0 and err.value.residual > 1e-11 and err.value.tolerance == 1e-12
    # the same with the failure off: a fixed number of sweeps, its residual reported
    _, res = run_phase(state, dataclasses.replace(
        phase, solver=dataclasses.replace(phase.solver, fail_factor=math.inf)))
    assert res.solver_sweeps_max == 1 and res.solver_sweeps_mean == 1.0
    assert res.solver_residual_max > 1e-11
    assert np.all(res.intervals["solver_sweeps"] == 1.0)


def test_solver_statistics_and_tolerance():
    """Sweeps stop at the tolerance: every step's final residual is under it, and a tighter
    tolerance needs more sweeps."""
    state = samples.dense(6, 6, seed=7)
    stats = {}
    for tol in (1e-3, 1e-6):
        _, res = run_phase(state, dense_phase(solver=dict(tolerance=tol)))
        iv = res.intervals
        assert res.solver_residual_max <= tol
        assert np.all(iv["solver_residual"] <= tol)
        assert np.all(iv["solver_sweeps_max"] >= iv["solver_sweeps"])
        assert res.solver_sweeps_max == np.max(iv["solver_sweeps_max"])
        stats[tol] = res.solver_sweeps_mean
    assert stats[1e-6] > stats[1e-3] >= 1


BAD_PHASES = {
    "unknown scheme": (dict(scheme="semi-implicit"), r"scheme.*semi-implicit"),
    "scheme capitalised": (dict(scheme="Implicit"), r"scheme.*Implicit"),
    "scheme None": (dict(scheme=None), r"scheme.*None"),
    "NaN kv": (dict(kv=math.nan), r"kv.*nan"),
    "negative kv": (dict(kv=-1.0), r"kv.*-1\.0"),
    "infinite kv": (dict(kv=math.inf), r"kv = inf is the zero-compliance limit"),
    "NaN tolerance": (dict(solver=dict(tolerance=math.nan)), r"solver.tolerance.*nan"),
    "negative tolerance": (dict(solver=dict(tolerance=-1e-3)), r"solver.tolerance.*-0\.001"),
    "zero tolerance": (dict(solver=dict(tolerance=0.0)), r"solver.tolerance.*0\.0"),
    "zero sweeps": (dict(solver=dict(max_sweeps=0)), r"solver.max_sweeps.*\b0\b"),
    "negative sweeps": (dict(solver=dict(max_sweeps=-5)), r"solver.max_sweeps.*-5"),
    "fractional sweeps": (dict(solver=dict(max_sweeps=2.5)), r"solver.max_sweeps.*2\.5"),
    "boolean sweeps": (dict(solver=dict(max_sweeps=True)), r"solver.max_sweeps.*True"),
    "zero relaxation": (dict(solver=dict(relaxation=0.0)), r"solver.relaxation.*0\.0"),
    "relaxation 2": (dict(solver=dict(relaxation=2.0)), r"solver.relaxation.*2\.0"),
    "NaN relaxation": (dict(solver=dict(relaxation=math.nan)), r"solver.relaxation.*nan"),
    "fail factor below 1": (dict(solver=dict(fail_factor=0.5)), r"solver.fail_factor.*0\.5"),
    "NaN fail factor": (dict(solver=dict(fail_factor=math.nan)), r"solver.fail_factor.*nan"),
    "elastic law": (dict(law="elastic", kn=1e3), r"implicit scheme is for the viscous-plastic"),
}


@pytest.mark.parametrize("case", BAD_PHASES)
def test_bad_solver_input_is_refused(case):
    kw, pattern = BAD_PHASES[case]
    with pytest.raises(ValueError, match=pattern):
        run_phase(samples.dense(4, 4, seed=1), dense_phase(**kw))


def test_bad_warm_start_is_refused():
    state = warm_state(1)
    state.fn = state.fn.copy()
    state.fn[2] = -1.0
    with pytest.raises(ValueError, match=r"fn must be non-negative.*-1\.0.*pair 2"):
        run_phase(state, dense_phase())
    state.fn = state.fn[:-1]
    with pytest.raises(ValueError, match=r"fn must have shape"):
        run_phase(state, dense_phase())


# --------------------------------------------------------------------------------------
# the step limit and its flag
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("r", [(0.025, 0.025), (0.018, 0.03)])
def test_two_disk_tangential_oscillator_is_stable_up_to_the_rule(r):
    """implicit_time_step is the limit of the explicit tangential spring of two disks,
    omega^2 = ks (1/m_1 + 1/m_2 + r_1^2/I_1 + r_2^2/I_2): just under it the tangential force
    stays bounded, just over it it grows until the Coulomb cap holds it and then flips from
    one cap to the other every step (slip reversals). Heavy disks keep the normal force
    (viscous, P* out of reach) nearly constant."""
    heavy, kv, mu = 1e4, 1.0, 1e3
    state = samples.two_disks(0.98 * sum(r), r=r, heavy=heavy)
    state.v = np.array([[0.005, 0.0], [-0.005, 0.0]])
    state.omega = np.array([0.05, 0.0])
    phase = Phase(duration=1.0, interval=1.0, scheme="implicit", kv=kv, mu=mu, pstar=1e3)
    q = 1.0 / state.mass + state.radius**2 / state.inertia
    assert implicit_time_step(state, phase) == pytest.approx(2 / math.sqrt(2.5e5 * q.sum()),
                                                             rel=1e-14)
    limit = implicit_time_step(state, phase)
    peak = {}
    for sf in (0.97, 1.03):
        dt = sf * limit
        out, res = fixed_step(state, dt, duration=120 * dt, kv=kv, mu=mu, pstar=1e3)
        assert res.above_stable_limit == (sf > 1)
        peak[sf] = (abs(out.ft[0]), res.intervals["slip_reversal"][0], out.fn[0])
    ft0 = 2.5e5 * limit * 0.05 * r[0]  # the first step's spring force
    assert peak[0.97][0] < 20 * ft0 and peak[0.97][1] == 0
    assert peak[1.03][0] == pytest.approx(mu * peak[1.03][2], rel=1e-12)  # at the cap
    assert peak[1.03][1] > 0.3  # reversals on most steps


def test_the_slip_flag_fires_past_the_limit(small_stages):
    """An experiment far past the implicit limit is flagged (a SlipWarning and slip_flagged);
    one at the default safety factor is not."""
    from floedem.runs.experiment import Experiment, run_experiment

    base = dict(kv=2000.0, duration=0.006, interval=0.002, scheme="implicit",
                solver=dict(tolerance=1e-3, relaxation=1.5))
    sample = small_stages["relax"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nor the explicit chatter flag, which does not apply
        ds = run_experiment(sample, Experiment(**base, safety_factor=Phase.safety_factor))
    assert ds.attrs["slip_flagged"] == 0 and ds.attrs["above_stable_limit"] == 0
    assert ds.attrs["chatter_flagged"] == 0 and float(np.max(ds["chatter_fraction"])) > 3e-4
    assert float(np.max(ds["slip_reversal_fraction"].values[1:])) < 0.2 * SLIP_THRESHOLD
    with pytest.warns(SlipWarning, match="SLIP REVERSAL"):
        ds = run_experiment(sample, Experiment(**base, safety_factor=2.0))
    assert ds.attrs["slip_flagged"] == 1 and ds.attrs["above_stable_limit"] == 1


# --------------------------------------------------------------------------------------
# reproducibility and outputs
# --------------------------------------------------------------------------------------


def test_a_run_split_in_two_through_the_state_is_bitwise_one_run():
    state = samples.dense(8, 8, seed=9, speed=0.05, spin=5.0)
    phase = dense_phase(duration=6e-4, interval=2e-4, solver=dict(relaxation=1.3))
    out, res = run_phase(state, phase)
    half, res1 = run_phase(state, dataclasses.replace(phase, duration=4e-4))
    out2, res2 = run_phase(half, dataclasses.replace(phase, duration=2e-4))
    for f in dataclasses.fields(State):
        a, b = getattr(out, f.name), getattr(out2, f.name)
        if isinstance(a, np.ndarray):
            assert a.tobytes() == b.tobytes(), f.name
        else:
            assert a == b, f.name
    for k in res.intervals:
        both = np.concatenate([res1.intervals[k], res2.intervals[k]])
        assert both.tobytes() == np.asarray(res.intervals[k]).tobytes(), k


@pytest.mark.parametrize("path", [p for p in _kernel.simd_paths() if p != "scalar"])
def test_every_instruction_set_path_gives_the_same_bits(path, monkeypatch):
    state = samples.dense(10, 9, seed=2, speed=0.05, spin=5.0)
    phase = dense_phase(snapshot_times=(2e-4,))
    monkeypatch.setenv("FLOEDEM_SIMD", "scalar")
    out0, res0 = run_phase(state, phase)
    monkeypatch.setenv("FLOEDEM_SIMD", path)
    out1, res1 = run_phase(state, phase)
    for f in ("x", "v", "omega", "ft", "fn"):
        assert getattr(out0, f).tobytes() == getattr(out1, f).tobytes(), f
    for k in res0.intervals:
        assert np.asarray(res0.intervals[k]).tobytes() == np.asarray(res1.intervals[k]).tobytes()
    assert res0.snapshots[0]["fn"].tobytes() == res1.snapshots[0]["fn"].tobytes()


def test_snapshot_records_the_implicit_forces():
    state = samples.dense(6, 6, seed=3, speed=0.05)
    phase = dense_phase(duration=1e-5, interval=1e-5, snapshot_times=(0.0,), solver=CONVERGED)
    out, res = run_phase(state, phase)
    assert res.steps == 1
    snap = res.snapshots[0]
    got = {tuple(p): (fn, ft) for p, fn, ft in zip(snap["pairs"].tolist(), snap["fn"], snap["ft"])}
    for p, fn, ft in zip(out.pairs.tolist(), out.fn, out.ft):
        if tuple(p) in got:
            assert got[tuple(p)] == (fn, ft)
        else:
            assert fn == 0.0 and ft == 0.0


def test_experiment_file_and_cli_record_the_scheme(small_stages, tmp_path):
    from floedem import cli
    from floedem.data import io

    sample = tmp_path / "relax.nc"
    io.write_sample(small_stages["relax"], sample)
    out = tmp_path / "exp.nc"
    rc = cli.main(["experiment", "--sample", str(sample), "--output", str(out), "--kv", "2000",
                   "--duration", "0.004", "--interval", "0.002", "--scheme", "implicit",
                   "--safety-factor", "0.5", "--solver-tolerance", "1e-3",
                   "--solver-max-sweeps", "50", "--solver-relaxation", "1.4",
                   "--solver-fail-factor", "20"])
    assert rc == 0
    ds = io.open_dataset(out)
    a = ds.attrs
    assert (a["scheme"], a["solver_tolerance"], a["solver_max_sweeps"], a["solver_relaxation"],
            a["solver_fail_factor"]) == ("implicit", 1e-3, 50, 1.4, 20.0)
    assert 1 <= a["solver_sweeps_mean"] <= a["solver_sweeps_max"] <= 50
    assert 0 < a["solver_residual_max"] <= 1e-3
    assert a["slip_flagged"] == 0
    assert a["dt_limit"] == pytest.approx(implicit_time_step(
        small_stages["relax"].state, Phase(duration=1, interval=1, scheme="implicit")))
    for v in ("solver_sweeps", "solver_sweeps_max", "solver_residual", "slip_reversal",
              "slip_reversal_fraction"):
        assert ds[v].sizes["interval"] == 2 and "units" in ds[v].attrs and "long_name" in ds[v].attrs
    assert cli.main(["experiment", "--sample", str(sample), "--output", str(out),
                     "--scheme", "implicit", "--solver-relaxation", "2.5"]) == 1


def test_the_warm_start_survives_a_sample_file(tmp_path):
    """State.fn is stored with the contact history, so a run continues bitwise from a file."""
    from floedem.data import io

    state = warm_state(3, 6, 6)
    phase = dense_phase(duration=2e-4, interval=2e-4)
    mid, _ = run_phase(state, phase)
    assert np.any(mid.fn > 0)
    path = tmp_path / "mid.nc"
    io.write_sample(io.Sample(mid, {"stage": "relax", "n_disks": mid.n, "seed": 0, "mu": 0.5}), path)
    back = io.read_sample(path).state
    assert back.fn.tobytes() == mid.fn.tobytes()
    a, _ = run_phase(mid, phase)
    b, _ = run_phase(back, phase)
    assert a.x.tobytes() == b.x.tobytes() and a.fn.tobytes() == b.fn.tobytes()


def test_bench_implicit_reports_its_fields(capsys):
    """The benchmark's JSON (results/benchmarks/implicit.json) on a small, short case."""
    from floedem.bench import implicit as bench_implicit

    assert bench_implicit.main(["--n", "100", "--duration", "0.004", "--ratio", "1"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    (run,) = out["runs"]
    for k in ("kernel_s", "steps", "iterations_per_step", "rel_error_mean", "rel_error_dev"):
        assert math.isfinite(run[k]), k
    assert run["kv"] == 2000.0 and run["ratio"] == 1.0
    assert 0 < run["iterations_per_step"] <= 5 and run["steps"] < run["reference_steps"] / 100
    assert run["rel_error_mean"] < 0.01 and run["rel_error_dev"] < 0.01
    assert out["implicit"]["solver_fail_factor"] == "inf"
