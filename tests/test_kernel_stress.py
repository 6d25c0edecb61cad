"""Issue 2, tests 2 and 6: the Cundall stress (eq. 8) of a hexagonal packing with every
contact at P*, and the symmetries of the stress (translation modulo the cell, x <-> y)."""

import numpy as np
import pytest

import kernel_samples as samples
import reference
from floedem import Phase, run_phase

PSTAR, KV, D = 0.00625, 100.0, samples.MEAN_D


@pytest.mark.parametrize("nx,ny", [(4, 4), (6, 6), (9, 12)])
@pytest.mark.parametrize("spacing", [0.9, 0.98, 0.999])
@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_hexagonal_packing_at_the_plastic_limit(nx, ny, spacing, mu):
    """Every disk has six neighbours closing at rate * a, kv * rate * a > P*: all 3N contacts
    fail and sigma_xx = sigma_yy = sqrt(3) P* d / a^2, sigma_xy = sigma_yx = 0 (eq. 8, docs/model.md section 5)."""
    a, rate = spacing * D, 0.02
    assert KV * rate * a > PSTAR
    state = samples.hexagonal(nx, ny, a, D)
    dt = 1e-6  # one step: the stress of the lattice as given
    _, res = run_phase(state, Phase(duration=dt, interval=dt, strain_rate=(rate, rate),
                                    kv=KV, pstar=PSTAR, mu=mu))
    iv = res.intervals
    assert iv["contacts"][0] == 3 * nx * ny
    assert iv["coordination"][0] == 6.0
    assert iv["failing_fraction"][0] == 1.0
    want = np.sqrt(3.0) * PSTAR * D / a**2
    s = iv["stress"][0]
    assert s[0, 0] == pytest.approx(want, rel=1e-13)
    assert s[1, 1] == pytest.approx(want, rel=1e-13)
    assert abs(s[0, 1]) <= 1e-14 * want and abs(s[1, 0]) <= 1e-14 * want
    # no tangential motion: any tangential force is round-off
    np.testing.assert_allclose(iv["stress_tangential"][0], 0.0, rtol=0, atol=1e-15 * want)


@pytest.mark.parametrize("steps", [10, 200])
def test_hexagonal_packing_stress_averaged_over_a_shrinking_cell(steps):
    """The lattice stays perfect while the cell converges; the interval average is the mean
    of sqrt(3) P* d / a_k^2 over its steps, a_k = L_x,k / nx with L shrinking by
    (1 - dt rate) each step (eq. 1)."""
    nx, ny, a, rate, dt = 6, 6, 0.97 * D, 0.5, 1e-6
    state = samples.hexagonal(nx, ny, a, D)
    # a safety factor that makes the step dt
    safety = dt * (1 + 1e-9) / reference.oscillator_dt(2.5e5, KV, state.mass[0])
    out, res = run_phase(state, Phase(duration=steps * dt, interval=steps * dt,
                                      safety_factor=safety, strain_rate=(rate, rate), kv=KV,
                                      pstar=PSTAR, mu=0.5))
    assert res.dt == pytest.approx(dt, rel=1e-12) and res.steps == steps
    lx = state.cell[0] * (1 - dt * rate) ** np.arange(steps)
    want = np.mean(np.sqrt(3.0) * PSTAR * D / (lx / nx) ** 2)
    s = res.intervals["stress"][0]
    assert s[0, 0] == pytest.approx(want, rel=1e-12)
    assert s[1, 1] == pytest.approx(want, rel=1e-12)
    assert abs(s[0, 1]) <= 1e-13 * want and abs(s[1, 0]) <= 1e-13 * want
    assert res.intervals["failing_fraction"][0] == 1.0
    assert out.cell[0] == pytest.approx(state.cell[0] * (1 - dt * rate) ** steps, rel=1e-13)


PHASES = {
    "viscous-plastic": dict(kv=100.0, pstar=0.5, mu=0.5, strain_rate=(30.0, -10.0)),
    "elastic": dict(law="elastic", kn=2e3, cn=0.01, mu=0.3, strain_rate=(5.0, 25.0)),
}


def run(state, kw):
    phase = Phase(duration=2e-3, interval=5e-4, safety_factor=0.3, **kw)
    return run_phase(state, phase)


@pytest.mark.parametrize("law", PHASES)
@pytest.mark.parametrize("seed", [3, 4])
@pytest.mark.parametrize("shift", [(0.37, 0.81), (0.5, 0.0), (-0.013, 0.999)])
def test_translation_modulo_the_cell_leaves_stress_unchanged(law, seed, shift):
    """Translating every disk by the same vector (and wrapping) moves the contacts, not their
    forces: the stresses agree to round-off, and positions stay translated with the cell."""
    state = samples.dense(8, 8, seed=seed, speed=0.1, spin=10.0)
    moved = state.copy()
    moved.x = state.x + np.array(shift) * state.cell
    moved.x -= state.cell * np.floor(moved.x / state.cell)
    out, res = run(state, PHASES[law])
    out2, res2 = run(moved, PHASES[law])
    assert res.steps == res2.steps > 50
    scale = np.max(np.abs(res.intervals["stress"]))
    assert scale > 0
    for k in ("stress", "stress_normal", "stress_tangential"):
        np.testing.assert_allclose(res2.intervals[k], res.intervals[k], rtol=0,
                                   atol=1e-12 * scale)
    np.testing.assert_array_equal(res2.intervals["contacts"], res.intervals["contacts"])
    # the translation is carried by the homogeneous deformation: it stays a fixed fraction
    # of the cell
    d = out2.x - out.x - np.array(shift) * out.cell
    d -= out.cell * np.round(d / out.cell)
    assert np.max(np.abs(d)) <= 1e-12 * D
    np.testing.assert_allclose(out2.v, out.v, rtol=0, atol=1e-10 * np.max(np.abs(out.v)))


@pytest.mark.parametrize("law", PHASES)
@pytest.mark.parametrize("seed", [5, 6])
def test_exchanging_x_and_y_exchanges_the_stresses(law, seed):
    """The mirror image through x = y, with the strain rates exchanged: sigma_xx <-> sigma_yy,
    sigma_xy <-> sigma_yx. The mirror reverses the sense of rotation, so spins change sign."""
    state = samples.dense(8, 6, seed=seed, speed=0.1, spin=10.0, stretch=1.2)
    assert state.cell[0] != state.cell[1]
    mirror = state.copy()
    mirror.x = state.x[:, ::-1].copy()
    mirror.v = state.v[:, ::-1].copy()
    mirror.cell = state.cell[::-1].copy()
    mirror.omega = -state.omega
    kw = dict(PHASES[law])
    ex, ey = kw["strain_rate"]
    out, res = run(state, kw)
    out2, res2 = run(mirror, {**kw, "strain_rate": (ey, ex)})
    scale = np.max(np.abs(res.intervals["stress"]))
    assert scale > 0 and np.max(np.abs(res.intervals["stress_tangential"])) > 1e-3 * scale
    for k in ("stress", "stress_normal", "stress_tangential"):
        swapped = res.intervals[k][:, ::-1, ::-1]  # xx <-> yy, xy <-> yx
        np.testing.assert_allclose(res2.intervals[k], swapped, rtol=0, atol=1e-12 * scale)
    assert not np.allclose(res.intervals["stress"][:, 0, 0], res.intervals["stress"][:, 1, 1])
    np.testing.assert_allclose(out2.x[:, ::-1], out.x, rtol=0, atol=1e-13)
    np.testing.assert_allclose(out2.omega, -out.omega, rtol=0,
                               atol=1e-12 * np.max(np.abs(out.omega)))
    np.testing.assert_allclose(out2.ft, -out.ft, rtol=0, atol=1e-12 * np.max(np.abs(out.ft)))
