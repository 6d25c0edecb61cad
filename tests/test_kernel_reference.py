"""Issue 2, test 7: the kernel against the slow all-pairs NumPy reference (tests/reference.py),
about 20 disks and 100 steps, to 1e-10 relative; and eq. (10), the time step."""

import math

import numpy as np
import pytest

import kernel_samples as samples
import reference
from floedem import Phase, run_phase, time_step

RTOL = 1e-10
SIZES = {"20 disks, all-pairs list": (5, 4), "30 disks, cell grid": (5, 6)}


def law_of(phase: Phase, dt: float) -> reference.Law:
    ex, ey = phase.strain_rate
    return reference.Law(law=phase.law, ex=ex, ey=ey, kv=phase.kv, ks=phase.ks,
                         pstar=phase.pstar, mu=phase.mu, kn=phase.kn, cn=phase.cn, dt=dt,
                         servo_pressure=phase.servo_pressure, drag=phase.drag,
                         rotation=phase.model.rotation, coulomb_cap=phase.model.coulomb_cap,
                         tangential_space=phase.model.tangential_space)


def dt_limit(state, phase) -> float:
    """eq. (10) for the lightest disk, from the reference (k = ks, c = kv when viscous-plastic;
    k = kn, or the stiffer of kn and ks with friction, c = cn when elastic)."""
    m = float(np.min(state.mass))
    if phase.law == "viscous_plastic":
        return reference.oscillator_dt(phase.ks, phase.kv, m)
    k = max(phase.kn, phase.ks) if phase.mu > 0 else phase.kn
    return reference.oscillator_dt(k, phase.cn, m)


def phase_of(state, n_intervals, interval_steps, safety_factor=0.5, **kw) -> Phase:
    """A phase of exactly n_intervals x interval_steps steps."""
    probe = Phase(duration=1.0, interval=1.0, **kw)
    dt = safety_factor * dt_limit(state, probe) * (1 - 1e-6)
    interval = interval_steps * dt
    return Phase(duration=n_intervals * interval, interval=interval,
                 safety_factor=safety_factor, **kw)


def assert_close(name, a, b, scale):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, name
    err = np.max(np.abs(a - b), initial=0.0)
    assert err <= RTOL * scale, f"{name}: max error {err:.3g} over scale {scale:.3g}"


def compare(state, phase, expect_steps):
    dt, _, interval_steps, n_intervals = time_step(state, phase)
    assert n_intervals * interval_steps == expect_steps
    ref = reference.Reference.from_state(state)
    want = ref.run(law_of(phase, dt), n_intervals, interval_steps)
    out, res = run_phase(state, phase)
    got = res.intervals
    assert res.steps == expect_steps

    # counts are integers per step: they must agree exactly (a missed contact shows here)
    np.testing.assert_array_equal(got["contacts"] * interval_steps,
                                  want["contacts"] * interval_steps)
    np.testing.assert_array_equal(got["chatter"] * interval_steps,
                                  want["chatter"] * interval_steps)
    assert_close("failing_fraction", got["failing_fraction"], want["failing_fraction"], 1.0)
    assert_close("coordination", got["coordination"], want["coordination"], 1.0)

    s = np.max(np.abs(want["stress"]))
    assert s > 0
    for k in ("stress", "stress_normal", "stress_tangential"):
        assert_close(k, got[k], want[k], s)
    ke = np.max(want["kinetic_energy"])
    assert_close("kinetic_energy", got["kinetic_energy"], want["kinetic_energy"], ke)
    assert_close("kinetic_energy_end", got["kinetic_energy_end"], want["kinetic_energy_end"], ke)
    vmax = np.max(want["speed_max_end"])
    assert_close("speed_max_end", got["speed_max_end"], want["speed_max_end"], vmax)
    lmax = np.max(want["cell"])
    assert_close("cell", got["cell"], want["cell"], lmax)
    assert_close("area_fraction", got["area_fraction"], want["area_fraction"], 1.0)
    assert_close("time", got["time"], want["time"], want["time"][-1])
    # the census at each interval end
    np.testing.assert_array_equal(got["overlaps"], want["overlaps"])
    np.testing.assert_array_equal(got["unloaded_overlaps"], want["unloaded_overlaps"])
    assert_close("overlap_mean", got["overlap_mean"], want["overlap_mean"], 1.0)
    assert_close("open_area", got["open_area"], want["open_area"], np.max(want["cell"]) ** 2)
    assert_close("open_area_fraction", got["open_area_fraction"], want["open_area_fraction"], 1.0)

    # the final state: positions modulo the cell, velocities, spins, contact history
    d = out.x - ref.x
    d -= out.cell * np.round(d / out.cell)
    assert_close("x (mod cell)", d, np.zeros_like(d), samples.MEAN_D)
    assert_close("v", out.v, ref.v, np.max(np.abs(ref.v)))
    assert_close("omega", out.omega, ref.w, np.max(np.abs(ref.w)))
    assert np.all((out.x >= -lmax) & (out.x <= 2 * lmax))
    ft_ref = {(int(i), int(j)): f for i, j, f in zip(ref.i, ref.j, ref.ft) if f != 0.0}
    ft_got = {(int(i), int(j)): f for (i, j), f in zip(out.pairs, out.ft) if f != 0.0}
    assert set(ft_got) == set(ft_ref)
    fscale = max(phase.pstar, max(np.abs(list(ft_ref.values())), default=0.0))
    for pair, f in ft_ref.items():
        assert abs(ft_got[pair] - f) <= RTOL * fscale, pair
    return out, res, ref, want


@pytest.mark.parametrize("size", SIZES.values(), ids=SIZES.keys())
@pytest.mark.parametrize("rate", [(0.0, 0.0), (20.0, 20.0), (40.0, -30.0)],
                         ids=["no strain", "convergence", "shear"])
@pytest.mark.parametrize("mu", [0.0, 0.5], ids=["mu=0", "mu=0.5"])
def test_viscous_plastic_matches_reference(size, rate, mu):
    # P* = 1 N lets the viscous law creep and fail in the same sample; margin 0.01 <d>
    # makes the list refresh often
    state = samples.dense(*size, seed=11, speed=0.2, spin=20.0)
    phase = phase_of(state, 10, 10, strain_rate=rate, mu=mu, kv=100.0, pstar=1.0, margin=0.01)
    _, res, _, want = compare(state, phase, 100)
    assert res.refreshes > 1
    failing = np.mean(want["failing_fraction"])
    assert 0.0 < failing < 1.0  # both creeping and failing contacts occur


@pytest.mark.parametrize("size", SIZES.values(), ids=SIZES.keys())
@pytest.mark.parametrize("rate", [(0.0, 0.0), (20.0, 20.0), (40.0, -30.0)],
                         ids=["no strain", "convergence", "shear"])
@pytest.mark.parametrize("mu,cn", [(0.0, 0.0), (0.5, 0.0), (0.5, 0.3)],
                         ids=["mu=0", "mu=0.5", "mu=0.5 damped"])
def test_elastic_matches_reference(size, rate, mu, cn):
    # the step is small enough that the deepest initial overlaps do not throw disks apart
    state = samples.dense(*size, seed=12, speed=0.2, spin=20.0)
    phase = phase_of(state, 10, 10, safety_factor=0.1, law="elastic", strain_rate=rate, mu=mu,
                     kn=2.5e4, cn=cn, margin=0.01)
    compare(state, phase, 100)


@pytest.mark.parametrize("drag", [0.0, 300.0], ids=["no drag", "drag"])
def test_preparation_servo_and_drag_match_reference(drag):
    state = samples.dense(5, 6, seed=13, speed=0.05)
    phase = phase_of(state, 10, 10, safety_factor=0.1, law="elastic", strain_rate=(50.0, 50.0),
                     mu=0.3, kn=2.5e4, cn=0.1, servo_pressure=2.0, drag=drag)
    compare(state, phase, 100)


def test_continued_state_matches_reference():
    """The reference picks up the kernel's contact history, and the two agree from there."""
    state = samples.dense(5, 6, seed=14, speed=0.2, spin=20.0)
    kw = dict(strain_rate=(10.0, -10.0), mu=0.5, kv=100.0, pstar=1.0, margin=0.05)
    mid, _ = run_phase(state, phase_of(state, 5, 10, **kw))
    assert np.count_nonzero(mid.ft) > 0
    compare(mid, phase_of(mid, 10, 10, **kw), 100)


@pytest.mark.parametrize("seed", [21, 22])
def test_no_contact_missed_under_strong_deformation(seed):
    """Per-step contact counts equal the all-pairs reference while the cell stretches by
    about 35 % along y and shrinks along x, with a skin of 0.005 <d>."""
    state = samples.dense(6, 6, seed=seed, speed=0.5, spin=20.0)
    phase = phase_of(state, 300, 1, strain_rate=(100.0, -100.0), mu=0.5, kv=100.0, pstar=1.0,
                     margin=0.005)
    out, res, _, want = compare(state, phase, 300)
    assert out.cell[1] / state.cell[1] > 1.3
    assert res.refreshes > 10
    assert np.ptp(want["contacts"]) > 5  # contacts open and close along the way


def test_snapshots_match_reference():
    state = samples.dense(5, 6, seed=15, speed=0.2, spin=20.0)
    phase0 = phase_of(state, 2, 20, strain_rate=(10.0, 5.0), mu=0.5, kv=100.0, pstar=1.0)
    dt = phase0.interval / 20
    phase = Phase(**{**phase0.__dict__, "snapshot_times": (0.0, 17 * dt, 39 * dt)})
    _, res = run_phase(state, phase)
    ref = reference.Reference.from_state(state)
    steps = ref.run(law_of(phase, dt), 2, 20)["steps"]
    assert [s["step"] for s in res.snapshots] == [0, 17, 39]
    for snap in res.snapshots:
        c = steps[snap["step"]]["record"]
        np.testing.assert_array_equal(snap["pairs"], np.stack([c["i"], c["j"]], axis=1))
        np.testing.assert_allclose(snap["normal"], c["n"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(snap["fn"], c["fn"], rtol=0, atol=RTOL * phase.pstar)
        np.testing.assert_allclose(snap["ft"], c["ft"], rtol=0, atol=RTOL * phase.pstar)
        # the contact point lies on the line of centres, in the middle of the overlap
        a = state.radius[c["i"]] - 0.5 * (c["reach"] - c["dist"])
        d = snap["point"] - (c["xi"] + a[:, None] * c["n"])
        d -= c["cell"] * np.round(d / c["cell"])
        np.testing.assert_allclose(d, 0.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(snap["cell"], c["cell"], rtol=1e-14)
        assert snap["time"] == pytest.approx(snap["step"] * dt, rel=1e-12)


@pytest.mark.parametrize("law,k,c", [("viscous_plastic", 2.5e5, 100.0),
                                     ("viscous_plastic", 2.5e5, 2000.0),
                                     ("elastic", 1e4, 0.0), ("elastic", 1e4, 0.5)])
def test_time_step_is_eq10_times_safety_factor(law, k, c):
    state = samples.dense(5, 4, seed=16)
    kw = (dict(ks=k, kv=c) if law == "viscous_plastic" else dict(kn=k, cn=c, mu=0.0))
    phase = Phase(duration=0.02, interval=0.002, law=law, safety_factor=0.3, **kw)
    dt, limit, interval_steps, n_intervals = time_step(state, phase)
    m = float(np.min(state.mass))
    w, z = math.sqrt(k / m), c / (2 * math.sqrt(k * m))
    assert limit == pytest.approx((2 / w) * (math.sqrt(1 + z * z) - z), rel=1e-12)
    assert n_intervals == 10
    assert interval_steps == math.ceil(0.002 / (0.3 * limit))
    assert dt == pytest.approx(0.002 / interval_steps, rel=1e-15)
    assert dt <= 0.3 * limit
