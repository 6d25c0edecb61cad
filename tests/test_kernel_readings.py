"""The readings of the contact model that the paper leaves open (floedem.core.Model,
kernel/cpp/Params.h ModelReading): disks without rotation, eq. (7) capped against the previous
step's normal force, U_t without the strain rate of space. Each against an independent
reference: the explicit pair loop against the slow NumPy reference (tests/reference.py) on
every instruction-set path; the tangentially implicit scheme against the closed form of one
contact and a plain NumPy Gauss-Seidel on the assembled problem; the lagged implicit scheme
against the reference's box LCP. At the defaults the bits are those of the parent build
(kernel/tools/simd_digests.py --compare, not a test here); the validation of the fields."""

import dataclasses
import math

import numpy as np
import pytest

import kernel_samples as samples
import reference
from floedem import Phase, State, _kernel, run_phase
from floedem.core import Model
from test_kernel_implicit import CONVERGED, PSTAR, fixed_step, warm_state
from test_kernel_reference import compare, phase_of

READINGS = {"no rotation": dict(rotation=False),
            "cap on the previous normal force": dict(coulomb_cap="previous"),
            "U_t without the strain rate of space": dict(tangential_space=False)}
TANGENT = dict(CONVERGED, tangential="implicit")


@pytest.mark.parametrize("path", ["scalar", "avx2"])
@pytest.mark.parametrize("reading", READINGS.values(), ids=READINGS.keys())
def test_explicit_reading_matches_the_reference(reading, path, monkeypatch):
    """The explicit pair loop and disk update with each reading against the NumPy reference
    written from the reading's own equations, on both paths (a reading of the pair loop runs
    the scalar loop on every path), in shear, where the strain rate of space matters."""
    if path not in _kernel.simd_paths():
        pytest.skip("no AVX2 on this CPU")
    monkeypatch.setenv("FLOEDEM_SIMD", path)
    state = samples.dense(5, 6, seed=11, speed=0.2, spin=20.0)
    phase = phase_of(state, 5, 10, strain_rate=(40.0, -30.0), mu=0.5, kv=100.0, pstar=1.0,
                     margin=0.01, model=Model(**reading))
    out, res, ref, want = compare(state, phase, 50)
    default = run_phase(state, dataclasses.replace(phase, model=Model()))[1]
    change = np.max(np.abs(res.intervals["stress_tangential"]
                           - default.intervals["stress_tangential"]))
    assert change > 1e-6 * np.max(np.abs(want["stress"]))  # the reading changes the result
    if not reading.get("rotation", True):
        assert np.all(out.omega == 0.0)


def two_disk_state(t_old=4e-4, spin=20.0, fn_old=None):
    angle, sep, r = 0.3, 0.045, (0.02, 0.03)
    state = State.from_kernel(_kernel.refresh_neighbours(
        samples.two_disks(sep, angle=angle, r=r).to_kernel(), 0.01))
    state.ft = np.array([t_old])
    if fn_old is not None:
        state.fn = np.array([fn_old])
    n = np.array([math.cos(angle), math.sin(angle)])
    state.v = np.array([0.5e-4 * n, -0.5e-4 * n])
    state.omega = np.array([spin, 0.0])
    return state, n, np.array([-n[1], n[0]]), sep, np.array(r)


@pytest.mark.parametrize("reading", ["no rotation", "U_t without the strain rate of space"])
def test_tangent_implicit_one_contact_closed_form(reading):
    """One contact, one step of the tangentially implicit scheme (the closed form of
    tests/test_kernel_tangent.py): without rotation b loses r^2/I, U_t its spin term and the
    spins stay zero; without the strain rate of space U_t loses (ex dx, ey dy) . t."""
    kv, mu, ks, dt, rate = 5.0, 0.5, 2.5e5, 1e-4, (0.02, -0.01)
    state, n, t, sep, r = two_disk_state()
    model = Model(**READINGS[reading])
    out, _ = fixed_step(state, dt, kv=kv, mu=mu, ks=ks, strain_rate=rate, solver=TANGENT,
                        model=model)
    m, inertia = state.mass, state.inertia
    space = -np.array(rate) * sep * n
    rotation = model.rotation
    un0 = -1e-4 + space @ n
    ut0 = (space @ t if model.tangential_space else 0.0) - (state.omega[0] * r[0] if rotation else 0.0)
    a = kv * dt * np.sum(1 / m)
    b = ks * dt * dt * (np.sum(1 / m) + (np.sum(r ** 2 / inertia) if rotation else 0.0))
    f = min(PSTAR, max(0.0, -kv * un0 / (1 + a)))
    ft = float(np.clip((4e-4 - ks * dt * ut0) / (1 + b), -mu * f, mu * f))
    assert out.fn[0] == pytest.approx(f, rel=1e-12)
    assert out.ft[0] == pytest.approx(ft, rel=1e-12)
    if rotation:
        np.testing.assert_allclose(out.omega, state.omega - r * ft * dt / inertia, rtol=1e-12)
    else:
        assert np.all(out.omega == 0.0)


@pytest.mark.parametrize("seed", [1, 2])
def test_tangent_implicit_cap_on_the_previous_normal_force(seed):
    """Two steps of the tangentially implicit scheme with the cap on the previous step's normal
    force: the first (no previous step) is the default's step; the second matches plain
    Gauss-Seidel on the assembled problem with the cap fixed at the first step's forces."""
    dt, law_kw = 2e-4, dict(kv=50.0, mu=0.5, strain_rate=(0.02, -0.01))
    state = warm_state(seed, 5, 5, speed=5e-4, spin=0.05)
    previous = Model(coulomb_cap="previous")
    first, _ = fixed_step(state, dt, solver=TANGENT, **law_kw)
    both, _ = fixed_step(state, dt, duration=2 * dt, solver=TANGENT, model=previous, **law_kw)
    again, _ = fixed_step(first, dt, solver=TANGENT, **law_kw)  # the default's second step
    ref = reference.Reference.from_state(first)
    law = reference.Law(kv=50.0, mu=0.5, ex=0.02, ey=-0.01, dt=dt, pstar=PSTAR)
    prob = ref.tangent_problem(law)
    c = prob["c"]
    keys = [(int(a), int(b)) for a, b in zip(c["i"], c["j"])]
    fn_first = dict(zip(map(tuple, first.pairs.tolist()), first.fn))
    cap_force = np.array([fn_first.get(k, 0.0) for k in keys])
    f, ft, _ = reference.tangent_nsgs(prob, law, cap_force, prob["t_old"], cap_force=cap_force)
    got = {tuple(p): (a, b) for p, a, b in zip(both.pairs.tolist(), both.fn, both.ft)}
    kernel = np.array([got[k] for k in keys])
    np.testing.assert_allclose(kernel[:, 0], f, rtol=1e-8, atol=1e-10 * PSTAR)
    np.testing.assert_allclose(kernel[:, 1], ft, rtol=1e-8, atol=1e-10 * PSTAR)
    assert not np.allclose(both.ft, again.ft, rtol=0, atol=1e-12 * PSTAR)  # the cap mattered


def test_lagged_implicit_cap_on_the_previous_normal_force():
    """The lagged implicit scheme's second step with the cap on the previous normal force:
    the tangential force applied is the spring capped against the warm start's forces (the
    first step's), the normal forces those of the reference's box LCP."""
    dt, law_kw = 2e-5, dict(kv=50.0, mu=0.5, strain_rate=(0.02, -0.01))
    state = warm_state(3, 5, 5, speed=5e-4, spin=0.05)
    previous = Model(coulomb_cap="previous")
    first, _ = fixed_step(state, dt, solver=CONVERGED, **law_kw)
    both, _ = fixed_step(state, dt, duration=2 * dt, solver=CONVERGED, model=previous, **law_kw)
    ref = reference.Reference.from_state(first)
    law = reference.Law(kv=50.0, mu=0.5, ex=0.02, ey=-0.01, dt=dt, pstar=PSTAR)
    warm = {tuple(p): f for p, f in zip(first.pairs.tolist(), first.fn)}
    prob = ref.implicit_problem(law, warm)
    c = prob["c"]
    keys = [(int(a), int(b)) for a, b in zip(c["i"], c["j"])]
    f_n = reference.box_lcp(prob["A"], prob["q"], law.pstar)
    cap = law.mu * np.clip([warm.get(k, 0.0) for k in keys], 0.0, PSTAR)
    f_t = np.clip(prob["ft_trial"], -cap, cap)
    got = {tuple(p): (a, b) for p, a, b in zip(both.pairs.tolist(), both.fn, both.ft)}
    kernel = np.array([got[k] for k in keys])
    np.testing.assert_allclose(kernel[:, 0], f_n, rtol=1e-6, atol=1e-6 * PSTAR)
    np.testing.assert_allclose(kernel[:, 1], f_t, rtol=1e-6, atol=1e-6 * PSTAR)
    assert np.any(np.abs(f_t) < np.abs(np.clip(prob["ft_trial"], -law.mu * f_n, law.mu * f_n)))


@pytest.mark.parametrize("scheme,solver", [("explicit", None), ("implicit", CONVERGED),
                                           ("implicit", TANGENT)],
                         ids=["explicit", "implicit lagged", "implicit tangential"])
def test_the_defaults_are_the_model(scheme, solver):
    """Model() is the model: a phase given it explicitly gives the bits of one without."""
    state = warm_state(4, 5, 5, speed=5e-4, spin=0.05)
    kw = dict(duration=1e-3, interval=5e-4, strain_rate=(0.02, -0.02), mu=0.5, kv=50.0,
              scheme=scheme, safety_factor=0.5)
    if solver:
        kw["solver"] = solver
    a, ra = run_phase(state, Phase(**kw))
    b, rb = run_phase(state, Phase(**kw, model=Model(rotation=True, coulomb_cap="current",
                                                      tangential_space=True)))
    for k in ("stress", "stress_tangential"):
        assert np.array_equal(ra.intervals[k], rb.intervals[k])
    assert np.array_equal(a.omega, b.omega) and np.array_equal(a.ft, b.ft)


@pytest.mark.parametrize("model,match", [
    (dict(rotation="no"), "model.rotation"),
    (dict(coulomb_cap="last"), "model.coulomb_cap"),
    (dict(tangential_space=0), "model.tangential_space"),
])
def test_bad_readings_are_refused(model, match):
    state = samples.dense(4, 4, seed=3)
    with pytest.raises(ValueError, match=match):
        run_phase(state, Phase(duration=1e-4, interval=1e-4, model=Model(**model)))


def test_unknown_reading_and_elastic_law_are_refused():
    with pytest.raises(ValueError, match="model.spin is not a model reading"):
        Model.of({"spin": False})
    state = samples.dense(4, 4, seed=3)
    with pytest.raises(ValueError, match="viscous-plastic law only"):
        run_phase(state, Phase(duration=1e-4, interval=1e-4, law="elastic", kn=2.5e4,
                               model=Model(rotation=False)))


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
@pytest.mark.parametrize("reading", READINGS.values(), ids=READINGS.keys())
def test_a_reading_gives_the_same_bits_on_two_threads(reading, scheme):
    """Kernel/cpp/Threaded.h's promise holds for every reading: 2 threads (576 disks, more than
    256 a thread) give the bits of one, the state and the stresses."""
    state = samples.dense(24, 24, seed=21, speed=0.05, spin=5.0)
    kw = dict(duration=2e-3, interval=1e-3, strain_rate=(0.02, -0.02), mu=0.5, kv=100.0,
              scheme=scheme, safety_factor=0.5 if scheme == "explicit" else 2.0,
              model=Model(**reading))
    if scheme == "implicit":
        kw["solver"] = dict(tangential="implicit", max_sweeps=20, fail_factor=math.inf)
    one, r1 = run_phase(state, Phase(**kw))
    two, r2 = run_phase(state, Phase(**kw, threads=2))
    for k in ("stress", "stress_normal", "stress_tangential"):
        assert np.array_equal(r1.intervals[k], r2.intervals[k]), k
    for k in ("x", "v", "omega", "ft", "fn"):
        assert np.array_equal(getattr(one, k), getattr(two, k)), k
