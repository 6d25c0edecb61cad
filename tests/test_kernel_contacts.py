"""Issue 2, tests 1, 3 and 4: the contact laws on two disks (eq. 3-7), the tangential spring
and its Coulomb cap, and conservation of the total peculiar momentum."""

import numpy as np
import pytest

import kernel_samples as samples
from floedem import Phase, run_phase
from floedem._kernel import refresh_neighbours

KV, PSTAR = 100.0, 0.00625
R = (0.025, 0.02)  # unequal radii, so that swapping the disks is a real test


def one_step(state, dt=1e-6, **kw):
    """One step of length dt (dt is far below the stable step of these disks), with the
    contact network recorded before it."""
    phase = Phase(duration=dt, interval=dt, snapshot_times=(0.0,), **kw)
    out, res = run_phase(state, phase)
    assert res.steps == 1 and res.dt == dt
    return out, res


def head_on(sep, angle, closing):
    """Two disks along ``angle`` whose peculiar velocities close the gap at ``closing`` m/s."""
    s = samples.two_disks(sep, angle, r=R)
    n = np.array([np.cos(angle), np.sin(angle)])
    s.v = np.stack([0.3 * closing * n, -0.7 * closing * n])
    return s, n


SPEEDS = [-1e-2, -1e-6, 0.0, 1e-5, 6.2e-5, 6.3e-5, 1e-3, 1.0]  # P* / kv = 6.25e-5 m/s
ANGLES = [0.0, 0.7, np.pi / 2, 2.5, -1.9]


@pytest.mark.parametrize("angle", ANGLES)
@pytest.mark.parametrize("closing", SPEEDS)
@pytest.mark.parametrize("rate", [0.0, 0.02, -0.5])
def test_head_on_viscous_plastic_force(angle, closing, rate):
    """eq. (4)-(5): Fn = min(kv * closing speed, P*), none when separating; the closing speed
    includes the isotropic convergence of space, rate * distance."""
    sep = 0.04
    s, n = head_on(sep, angle, closing)
    out, res = one_step(s, strain_rate=(rate, rate), kv=KV, pstar=PSTAR, mu=0.5)
    c = closing + rate * sep
    want = min(KV * c, PSTAR) if c > 0 else 0.0
    snap = res.snapshots[0]
    assert snap["pairs"].tolist() == [[0, 1]]
    assert snap["fn"][0] == pytest.approx(want, rel=1e-12, abs=1e-18)
    assert abs(snap["ft"][0]) <= 1e-12 * PSTAR  # no tangential motion
    np.testing.assert_allclose(snap["normal"][0], n, atol=1e-15)

    # eq. (2): each disk is pushed along the line of centres, j along +n, i along -n
    dt = res.dt
    for disk, sign in ((1, 1.0), (0, -1.0)):
        want_v = s.v[disk] + sign * want * n * dt / s.mass[disk]
        tol = 1e-15 * np.max(np.abs(s.v)) + 1e-12 * PSTAR * dt / s.mass[disk]
        np.testing.assert_allclose(out.v[disk], want_v, rtol=0, atol=tol)
    # eq. (8): one contact, (r_i + r_j) Fn n n / A
    area = s.cell[0] * s.cell[1]
    np.testing.assert_allclose(res.intervals["stress_normal"][0],
                               (R[0] + R[1]) * want * np.outer(n, n) / area,
                               rtol=0, atol=1e-12 * PSTAR * sep / area)
    assert res.intervals["contacts"][0] == 1  # overlapping, with or without a force
    assert res.intervals["failing_fraction"][0] == (1.0 if KV * c >= PSTAR else 0.0)


@pytest.mark.parametrize("closing", [-1.0, -1e-3, 0.0, 1e-3, 1.0])
@pytest.mark.parametrize("cn", [0.0, 0.03])
def test_head_on_elastic_force(closing, cn):
    """Preparation law: Fn = max(0, kn * overlap + cn * closing speed)."""
    sep, kn = 0.04, 10.0
    s, n = head_on(sep, 0.3, closing)
    _, res = one_step(s, law="elastic", kn=kn, cn=cn, mu=0.0)
    want = max(0.0, kn * (R[0] + R[1] - sep) + cn * closing)
    assert res.snapshots[0]["fn"][0] == pytest.approx(want, rel=1e-12, abs=1e-18)


@pytest.mark.parametrize("closing", [-1e-3, 2e-5, 1e-3])
@pytest.mark.parametrize("law", ["viscous_plastic", "elastic"])
def test_swapping_the_two_disks_changes_nothing(closing, law):
    """The same pair with the indices exchanged: the same force on each disk, the same
    stress, the same contact (its normal reversed), with tangential motion and spin."""
    sep, angle = 0.042, 1.1
    s, n = head_on(sep, angle, closing)
    t = np.array([-n[1], n[0]])
    s.v[1] += 3e-4 * t
    s.omega[:] = [0.01, -0.03]
    kw = dict(law=law, kv=KV, pstar=PSTAR, mu=0.4, kn=10.0, strain_rate=(0.3, 0.1))
    swapped = s.copy()
    for name in ("x", "v", "omega", "radius", "mass", "inertia"):
        setattr(swapped, name, getattr(s, name)[::-1].copy())
    out, res = one_step(s, **kw)
    out2, res2 = one_step(swapped, **kw)
    tol = dict(rtol=1e-14, atol=1e-20)
    np.testing.assert_allclose(out2.v[::-1], out.v, **tol)
    np.testing.assert_allclose(out2.omega[::-1], out.omega, **tol)
    np.testing.assert_allclose(out2.x[::-1], out.x, **tol)
    # the changes themselves, which the forces make (1e-9: they are small against v)
    np.testing.assert_allclose((out2.v - swapped.v)[::-1], out.v - s.v, rtol=1e-9, atol=0)
    np.testing.assert_allclose((out2.omega - swapped.omega)[::-1], out.omega - s.omega,
                               rtol=1e-9, atol=0)
    for k in ("stress", "stress_normal", "stress_tangential"):
        np.testing.assert_allclose(res2.intervals[k], res.intervals[k], **tol)
    a, b = res.snapshots[0], res2.snapshots[0]
    assert b["fn"][0] == pytest.approx(a["fn"][0], rel=1e-14)
    assert b["ft"][0] == pytest.approx(a["ft"][0], rel=1e-14)  # on j along t: t flips too
    np.testing.assert_allclose(b["normal"][0], -a["normal"][0], atol=1e-15)
    if law == "viscous_plastic" and closing > 0:
        assert a["fn"][0] > 0 and a["ft"][0] != 0


def sliding_pair(ut, source, drift=0.0, centre=None):
    """Two heavy disks (velocities and spins stay constant to ~1e-14) pressed together at
    P*, with the tangential relative velocity ``ut`` at the contact from translation or from
    spin, and a common drift speed (which moves the pair without changing its relative
    motion)."""
    sep, angle = 0.044, 0.4
    s = samples.two_disks(sep, angle, r=R, heavy=1e13, centre=centre)
    n = np.array([np.cos(angle), np.sin(angle)])
    t = np.array([-n[1], n[0]])
    s.v = np.stack([0.5e-3 * n, -0.5e-3 * n]) + drift * np.array([0.8, 0.6])
    if source == "translation":
        s.v[1] += ut * t
    else:  # Ut = U.t - w_i r_i - w_j r_j
        s.omega[:] = -ut / (R[0] + R[1])
    return s


def spring_forces(s, dt, steps, ks, mu, fn):
    """eq. (6)-(7) for two disks moving at constant velocities and spins (no strain rate):
    the separation at step k is s0 + k dt (v_j - v_i), so the contact normal turns slowly
    when the disks slide past each other, and Ut with it."""
    sep0 = s.x[1] - s.x[0]
    sep0 -= s.cell * np.round(sep0 / s.cell)
    u = s.v[1] - s.v[0]
    ft, out = 0.0, []
    for k in range(steps):
        sep = sep0 + k * dt * u
        n = sep / np.linalg.norm(sep)
        t = np.array([-n[1], n[0]])
        ut = u @ t - s.omega[0] * R[0] - s.omega[1] * R[1]
        ft = float(np.clip(ft - ks * dt * ut, -mu * fn, mu * fn))
        out.append(ft)
    return np.array(out)


@pytest.mark.parametrize("source", ["translation", "rotation"])
@pytest.mark.parametrize("ut,regime", [(1e-4, "sticking"), (-2e-4, "sticking"),
                                       (1e-2, "sliding"), (-5e-2, "sliding")])
def test_tangential_spring_and_coulomb_cap(source, ut, regime):
    """eq. (6)-(7): Ft^n = Ft^{n-1} - ks dt Ut while |Ft| < mu Fn, then Ft = -sign(Ut) mu |Fn|."""
    dt, steps, ks, mu = 1e-6, 20, 2.5e5, 0.5
    s = sliding_pair(ut, source)
    times = tuple(k * dt for k in range(steps))
    phase = Phase(duration=steps * dt, interval=dt, kv=KV, pstar=PSTAR, ks=ks, mu=mu,
                  snapshot_times=times)
    out, res = run_phase(s, phase)
    assert res.dt == dt
    fn = np.array([snap["fn"][0] for snap in res.snapshots])
    ft = np.array([snap["ft"][0] for snap in res.snapshots])
    np.testing.assert_array_equal(fn, PSTAR)  # failing: closing at 1e-3 m/s, kv = 100
    springs = -ks * dt * ut * np.arange(1, steps + 1)  # the increments at constant Ut
    if regime == "sticking":
        assert np.all(np.abs(springs) < mu * PSTAR)
        np.testing.assert_allclose(ft, springs, rtol=1e-6)
        np.testing.assert_allclose(ft, spring_forces(s, dt, steps, ks, mu, PSTAR), rtol=1e-10)
    else:
        capped = np.abs(springs) > mu * PSTAR
        assert np.count_nonzero(capped) >= steps - 1
        np.testing.assert_array_equal(ft[capped], -np.sign(ut) * mu * PSTAR)
        np.testing.assert_allclose(ft[~capped], springs[~capped], rtol=1e-6)
    assert out.ft[0] == ft[-1]  # the history the state carries on


@pytest.mark.parametrize("ut_spin", [0.0, 0.3, -1.0])
@pytest.mark.parametrize("ut_slide", [0.0, 1e-3, -2e-2])
def test_tangential_force_and_torques_on_both_disks(ut_slide, ut_spin):
    """One step with light disks: Ft = clamp(-ks dt Ut, mu Fn) acts on j along t and on i
    against t; each disk p turns by -r_p Ft dt / I_p."""
    dt, ks, mu, sep, angle = 1e-6, 2.5e5, 0.5, 0.043, 2.2
    s = samples.two_disks(sep, angle, r=R)
    n = np.array([np.cos(angle), np.sin(angle)])
    t = np.array([-n[1], n[0]])
    closing = 3e-5  # creeping: Fn = kv * closing < P*
    s.v = np.stack([closing * n, ut_slide * t])
    s.omega[:] = [0.2, -ut_spin]
    ut = ut_slide - s.omega[0] * R[0] - s.omega[1] * R[1]
    fn = KV * closing
    ft = float(np.clip(-ks * dt * ut, -mu * fn, mu * fn))
    out, res = one_step(s, dt=dt, kv=KV, pstar=PSTAR, ks=ks, mu=mu)
    snap = res.snapshots[0]
    assert snap["fn"][0] == pytest.approx(fn, rel=1e-10)
    assert snap["ft"][0] == pytest.approx(ft, rel=1e-9, abs=1e-12 * fn)
    f_on_j = fn * n + ft * t
    for disk, sign in ((1, 1.0), (0, -1.0)):
        want = s.v[disk] + sign * f_on_j * dt / s.mass[disk]
        tol = 1e-15 * np.max(np.abs(s.v)) + 1e-10 * np.max(np.abs(f_on_j)) * dt / s.mass[disk]
        np.testing.assert_allclose(out.v[disk], want, rtol=0, atol=tol)
        want_w = s.omega[disk] - R[disk] * ft * dt / s.inertia[disk]
        tol_w = 1e-15 * np.max(np.abs(s.omega)) + 1e-9 * abs(R[disk] * ft * dt / s.inertia[disk])
        assert abs(out.omega[disk] - want_w) <= tol_w
    # the tangential part of eq. (8): (r_i + r_j) Ft n_a t_b / A
    area = s.cell[0] * s.cell[1]
    np.testing.assert_allclose(res.intervals["stress_tangential"][0],
                               (R[0] + R[1]) * ft * np.outer(n, t) / area,
                               rtol=1e-9, atol=1e-12 * fn * sep / area)


@pytest.mark.parametrize("centre", [None, (0.0, 0.0), (0.5, 0.25)],
                         ids=["mid-cell", "at a corner", "on an edge"])
def test_tangential_history_survives_neighbour_refreshes(centre):
    """A sticking pair drifting fast across the periodic boundaries, with a skin so thin that
    the list is rebuilt every few steps: its Ft still follows the spring increments."""
    dt, steps, ks, mu, ut = 1e-6, 200, 2.5e5, 0.5, 1e-5
    s = sliding_pair(ut, "translation", drift=2.0, centre=centre)
    phase = Phase(duration=steps * dt, interval=dt, kv=KV, pstar=PSTAR, ks=ks, mu=mu,
                  margin=0.001)
    out, res = run_phase(s, phase)
    assert res.refreshes >= 10
    assert out.pairs.tolist() == [[0, 1]]
    want = spring_forces(s, dt, steps, ks, mu, PSTAR)[-1]
    assert abs(want) < mu * PSTAR
    np.testing.assert_allclose(out.ft, [want], rtol=1e-10)
    # the binding that rebuilds the list keeps the history too
    again = refresh_neighbours(out.to_kernel(), 0.01)
    assert again["pairs"].tolist() == [[0, 1]] and again["ft"][0] == out.ft[0]


def test_opening_contact_drops_its_history():
    s = sliding_pair(1e-4, "translation")
    kw = dict(kv=KV, pstar=PSTAR, mu=0.5, margin=1.0)
    mid, _ = run_phase(s, Phase(duration=1e-5, interval=1e-6, **kw))
    assert mid.ft[0] != 0.0
    n = np.array([np.cos(0.4), np.sin(0.4)])
    mid.v = np.stack([-50.0 * n, 50.0 * n])  # the disks part by 1e-4 m per step
    out, res = run_phase(mid, Phase(duration=2e-5, interval=1e-6, **kw))
    assert res.intervals["contacts"][0] == 1 and res.intervals["contacts"][-1] == 0
    assert out.pairs.tolist() == [[0, 1]]  # still listed (wide skin), but no longer touching
    assert out.ft[0] == 0.0 and out.fstate[0] == 0


@pytest.mark.parametrize("law", ["viscous_plastic", "elastic"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_total_peculiar_momentum_stays_zero(law, seed):
    """Contact forces come in equal and opposite pairs, so sum m v stays at its initial
    value (zero here) to round-off, through deformation, friction and neighbour refreshes."""
    s = samples.dense(8, 8, seed=seed, speed=0.1, spin=10.0)
    p0 = np.sum(s.mass[:, None] * s.v, axis=0)
    scale0 = np.sum(s.mass * np.linalg.norm(s.v, axis=1))
    assert np.all(np.abs(p0) < 1e-15 * scale0)
    kw = dict(kv=100.0, pstar=0.5) if law == "viscous_plastic" else dict(kn=2e3, cn=0.01)
    phase = Phase(duration=0.005, interval=0.001, law=law, mu=0.5, strain_rate=(20.0, -10.0),
                  safety_factor=0.2, margin=0.02, **kw)
    state = s
    for _ in range(3):
        state, res = run_phase(state, phase)
        p = np.sum(state.mass[:, None] * state.v, axis=0)
        scale = np.sum(state.mass * np.linalg.norm(state.v, axis=1))
        assert res.refreshes > 1
        assert np.all(np.abs(p) <= 1e-13 * scale), (p, scale)
        # the exchanged momentum is far from zero: the test is not trivial
        assert np.max(np.abs(state.v - s.v)) > 0.1 * np.max(np.abs(s.v))
