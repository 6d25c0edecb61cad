"""Issue 14 (detection quality): the elastic law's energy balance (kernel/cpp/Energy.h).

- Known answers: a head-on collision with a dashpot loses the energy of the analytic
  coefficient of restitution of the linear spring-dashpot without tension, and the kernel's
  dashpot dissipation is that loss, to first order in dt; without the dashpot nothing is
  lost. The affine compression of a hexagonal lattice stores and dissipates what the strain
  does on it, term by term as the geometry gives it.
- Every term of the balance against the slow NumPy reference (tests/reference.py), on a
  dense sample with friction, drag and the pressure servo.
- The check: a stable compaction never trips it, nor a sample at rest; past the stable step
  it fires, naming the energy balance, at a safety factor at or below the one where the
  kinetic energy has grown 100 times, where the half-radius check alone stays silent; the
  same bits and the same failure on every instruction-set path.
"""

import dataclasses
import math

import numpy as np
import pytest

import kernel_samples as samples
from floedem import InstabilityError, Phase, State, _kernel, run_phase, time_step
from floedem.studies import stability as cv
from floedem.runs import samples as prep_samples
from floedem.core import ENERGY_TOLERANCE
from reference import Law, Reference

KN = 2.5e5
ENERGY_KEYS = ("work_strain", "dissipated_normal", "dissipated_slip", "dissipated_drag",
               "elastic_energy_end", "energy_residual_end", "energy_residual_max")


# --------------------------------------------------------------------------------------
# known answers
# --------------------------------------------------------------------------------------

R, V0, GAP = 0.025, 0.1, 1e-4
MASS = math.pi * R * R  # rho = 1, unit thickness


def head_on(cn, sf):
    """Two equal disks meeting head-on at V0 each; one interval covers the whole collision."""
    x = [[0.5 - R - GAP / 2, 0.5], [0.5 + R + GAP / 2, 0.5]]
    state = State.from_disks(x, [R, R], [1.0, 1.0], v=[[V0, 0.0], [-V0, 0.0]])
    phase = Phase(duration=2e-3, interval=2e-3, law="elastic", kn=KN, cn=cn, mu=0.0,
                  safety_factor=sf)
    return state, phase, run_phase(state, phase)


def restitution(zeta):
    """Coefficient of restitution of the linear spring-dashpot without tension (the contact
    ends where the force, not the overlap, reaches zero): Schwager and Poeschel, Granular
    Matter 9 (2007), for zeta < 1/sqrt(2), with beta = zeta w0, w = w0 sqrt(1 - zeta^2)."""
    beta, w = zeta, math.sqrt(1 - zeta * zeta)
    return math.exp(-beta / w * (math.pi - math.atan(2 * beta * w / (w * w - beta * beta))))


def numpy_head_on(state, phase, dt, steps, cn):
    """The dashpot dissipation of the scheme, summed step by step along the line of centres:
    (kn delta - fn) un dt, un from the velocities half a step old (eq. 2 then eq. 1)."""
    x, u = state.x[:, 0].copy(), state.v[:, 0].copy()
    dissipated = 0.0
    for _ in range(steps):
        d = x[1] - x[0]
        f = 0.0
        if d < 2 * R:
            delta, un = 2 * R - d, u[1] - u[0]
            f = max(0.0, KN * delta - cn * un)
            dissipated += (KN * delta - f) * un * dt
        u = u + dt * np.array([-f, f]) / MASS
        x = x + dt * u
    return dissipated, u


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.6])
def test_head_on_collision_loses_what_the_dashpot_dissipates(zeta):
    cn = 2 * zeta * math.sqrt(KN * MASS / 2)  # zeta of the reduced mass m / 2
    state, phase, (out, res) = head_on(cn, 0.01)
    iv = res.intervals
    k0 = MASS * V0**2
    lost = k0 - 0.5 * MASS * np.sum(out.v**2)
    e = (out.v[1, 0] - out.v[0, 0]) / (2 * V0)
    assert e == pytest.approx(restitution(zeta), rel=3e-3)
    dissipated = float(np.sum(iv["dissipated_normal"]))
    # the analytic loss, and the scheme's own loss (within the first-order error of a dashpot
    # that works with the velocity half a step old)
    assert dissipated == pytest.approx(k0 * (1 - restitution(zeta) ** 2), rel=0.02)
    assert dissipated == pytest.approx(lost, rel=0.02)
    assert iv["energy_residual_end"][-1] == pytest.approx(dissipated - lost, abs=1e-12 * k0)
    assert iv["elastic_energy_end"][-1] == 0.0 and iv["work_strain"][-1] == 0.0
    ref, v = numpy_head_on(state, phase, res.dt, res.steps, cn)
    assert dissipated == pytest.approx(ref, rel=1e-9)
    np.testing.assert_allclose(out.v[:, 0], v, rtol=1e-9)
    # first order in dt: half the step, half the gap
    _, _, (out2, res2) = head_on(cn, 0.02)
    lost2 = k0 - 0.5 * MASS * np.sum(out2.v**2)
    gap2 = float(np.sum(res2.intervals["dissipated_normal"])) - lost2
    assert 1.7 < gap2 / (dissipated - lost) < 2.3


def test_head_on_collision_without_dashpot_keeps_its_energy():
    _, _, (out, res) = head_on(0.0, 0.05)
    k0 = MASS * V0**2
    lost = k0 - 0.5 * MASS * np.sum(out.v**2)
    # the leapfrog keeps the energy of the spring; only where the contact begins and ends
    # within a step is a little lost or gained
    assert abs(lost) < 2e-3 * k0
    assert np.sum(res.intervals["dissipated_normal"]) == 0.0
    assert 0 < res.intervals["energy_residual_max"][0] < 0.01
    np.testing.assert_allclose(out.v[:, 0], [-V0, V0], rtol=1e-3)  # e = 1


def test_affine_compression_of_a_lattice_stores_and_dissipates_the_work():
    """A hexagonal lattice of equal disks of diameter d at spacing a just under d, under
    isotropic convergence at rate e: the motion is affine (the forces on every disk cancel),
    so every contact has the separation d_n = a (1 - e dt)^n, the overlap d - d_n, the
    closing speed e d_n, the force fn_n = kn (d - d_n) + cn e d_n, and the strain does
    fn d e dt on it per step."""
    diameter, cn, rate = 0.05, 1.0, 1.0
    a = 0.9999 * diameter
    state = samples.hexagonal(6, 6, a, diameter)
    phase = Phase(duration=0.01, interval=0.01, law="elastic", kn=KN, cn=cn, mu=0.0,
                  strain_rate=(rate, rate), safety_factor=0.1)
    out, res = run_phase(state, phase)
    iv = res.intervals
    dt, steps = res.dt, res.steps
    contacts = 3 * state.n
    d = a * (1 - rate * dt) ** np.arange(steps)
    delta = diameter - d
    fn = KN * delta + cn * rate * d
    work = contacts * np.sum(rate * dt * 0.5 * (fn[:-1] * d[:-1] + fn[1:] * d[1:]))
    dashpot = contacts * np.sum(dt * cn * (rate * d[1:]) ** 2)
    stored = contacts * 0.5 * KN * delta[-1] ** 2
    assert iv["work_strain"][0] == pytest.approx(work, rel=1e-9)
    assert iv["dissipated_normal"][0] == pytest.approx(dashpot, rel=1e-9)
    assert iv["elastic_energy_end"][0] == pytest.approx(stored, rel=1e-9)
    # the continuous answer: the work is the change of the spring energy plus cn e^2 int d^2
    t = (steps - 1) * dt
    springs = 0.5 * KN * ((diameter - a * math.exp(-rate * t)) ** 2 - (diameter - a) ** 2)
    assert iv["work_strain"][0] == pytest.approx(
        contacts * (springs + cn * rate * a * a * (1 - math.exp(-2 * rate * t)) / 2), rel=0.01)
    assert abs(iv["energy_residual_end"][0]) < 1e-4 * iv["work_strain"][0]
    assert np.max(np.abs(out.v)) < 1e-9  # affine: no peculiar motion to speak of


# --------------------------------------------------------------------------------------
# the NumPy reference, term by term
# --------------------------------------------------------------------------------------


def reference_balance(state, law, interval_steps, n_intervals):
    """The balance of kernel/cpp/Energy.h from the reference's steps: per interval, from its
    first step n0 to each step n, K_n = (K_{n-1/2} + K_{n+1/2}) / 2 plus the springs at x_n
    against the flows from n - 1 to n: the strain of step n - 1 against the mean of the
    virials F . dx at n - 1 and n; the dashpot and the Coulomb cap of step n; the drag
    drag dt (K_{n-1/2} + K_{n+1/2}) of steps n - 1 and n, averaged."""
    ref = Reference.from_state(state)
    out = {k: [] for k in ENERGY_KEYS}
    for _ in range(n_intervals):
        sums = dict(work_strain=0.0, dissipated_normal=0.0, dissipated_slip=0.0,
                    dissipated_drag=0.0)
        flow = net = k_max = 0.0
        prev = None
        worst = 0.0
        for step in range(interval_steps):
            k_before = ref.kinetic_energy
            c = ref.step(law)["record"]
            k_after = ref.kinetic_energy
            delta = c["reach"] - c["dist"]
            f = c["fn"][:, None] * c["n"] + c["ft"][:, None] * c["t"]
            now = dict(
                rate=c["rate"], virial=np.sum(f * c["sep"], axis=0),
                normal=law.dt * np.sum((law.kn * delta - c["fn"]) * c["un"]),
                slip=np.sum(c["ft"] * (c["ft_trial"] - c["ft"])) / law.ks,
                drag=law.drag * law.dt * (k_before + k_after))
            stored = np.sum(0.5 * law.kn * delta**2) + np.sum(c["ft"] ** 2) / (2 * law.ks)
            energy = 0.5 * (k_before + k_after) + stored
            if prev is None:
                energy0 = energy
            else:
                work = law.dt * np.dot(prev["rate"], 0.5 * (prev["virial"] + now["virial"]))
                drag = 0.5 * (prev["drag"] + now["drag"])
                net += work - now["normal"] - now["slip"] - drag
                flow += abs(work) + now["normal"] + now["slip"] + drag
                sums["work_strain"] += work
                sums["dissipated_normal"] += now["normal"]
                sums["dissipated_slip"] += now["slip"]
                sums["dissipated_drag"] += drag
            prev = now
            residual = energy - energy0 - net
            k_max = max(k_max, 0.5 * (k_before + k_after))
            scale = flow + k_max + 1e-8 * stored
            worst = max(worst, residual / scale)
        for k, v in sums.items():
            out[k].append(v)
        out["elastic_energy_end"].append(stored)
        out["energy_residual_end"].append(residual)
        out["energy_residual_max"].append(worst)
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("mu, drag, servo", [(0.5, 20.0, 5.0), (0.0, 0.0, 0.0)])
def test_every_term_matches_the_numpy_reference(mu, drag, servo):
    state = samples.dense(5, 6, seed=41, spacing=0.93, speed=0.2, spin=10.0)
    phase = Phase(duration=1.0, interval=1.0, law="elastic", kn=2e3, cn=0.02, mu=mu,
                  drag=drag, strain_rate=(3.0, 1.5), servo_pressure=servo, safety_factor=0.2)
    dt = time_step(state, phase)[0]
    phase = dataclasses.replace(phase, duration=60 * dt * (1 + 1e-12),
                                interval=20 * dt * (1 + 1e-12))
    _, res = run_phase(state, phase)
    assert res.interval_steps == 20 and res.n_intervals == 3 and res.dt == pytest.approx(dt)
    law = Law(law="elastic", ex=3.0, ey=1.5, ks=phase.ks, mu=mu, kn=2e3, cn=0.02, dt=res.dt,
              servo_pressure=servo, drag=drag)
    want = reference_balance(state, law, 20, 3)
    iv = res.intervals
    assert np.max(iv["dissipated_normal"]) > 0 and np.max(np.abs(iv["work_strain"])) > 0
    if mu > 0:
        assert np.max(iv["dissipated_slip"]) > 0 and np.max(iv["dissipated_drag"]) > 0
    scale = np.max(iv["elastic_energy_end"])
    for k in ENERGY_KEYS[:5]:
        np.testing.assert_allclose(iv[k], want[k], rtol=1e-8, atol=1e-12 * scale, err_msg=k)
    np.testing.assert_allclose(iv["energy_residual_end"], want["energy_residual_end"],
                               rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(iv["energy_residual_max"], want["energy_residual_max"],
                               rtol=1e-6, atol=1e-9)


def test_viscous_plastic_phases_have_no_energy_balance():
    state = samples.dense(4, 4, seed=42)
    _, res = run_phase(state, Phase(duration=2e-3, interval=1e-3))
    assert not set(ENERGY_KEYS) & set(res.intervals)


# --------------------------------------------------------------------------------------
# the check
# --------------------------------------------------------------------------------------


def test_a_stable_compaction_stays_far_under_the_tolerance():
    """The quick programme's compaction (N = 200; the workflow's compactions reach 0.041 at
    most: README), with the check on."""
    prep = prep_samples.Preparation(n_disks=200, stop_pressure=0.0399, compaction_mu=0)
    fill = prep_samples.fill(prep, 1)
    _, res = run_phase(fill, prep_samples.compaction_phase(fill, prep))
    assert res.status == "stopped"
    worst = float(np.max(res.intervals["energy_residual_max"]))
    assert 0.0 < worst < ENERGY_TOLERANCE / 2
    # the flows are those of a compaction: the strain does the work, the springs store it
    iv = res.intervals
    assert np.sum(iv["work_strain"]) > iv["elastic_energy_end"][-1] > 0


def test_a_compressed_lattice_at_rest_does_not_trip():
    """Nothing flows and nothing moves: the round-off of the stored energy is no gain."""
    state = samples.hexagonal(6, 6, 0.95 * 0.05, 0.05)
    phase = Phase(duration=1.0, interval=1.0, law="elastic", kn=KN, cn=0.0, mu=0.0,
                  safety_factor=0.3, energy_tolerance=1e-6)
    dt = time_step(state, phase)[0]
    _, res = run_phase(state, dataclasses.replace(phase, duration=2000 * dt * (1 + 1e-12),
                                                  interval=500 * dt * (1 + 1e-12)))
    assert res.status == "completed" and res.intervals["elastic_energy_end"][-1] > 0


@pytest.fixture(scope="module")
def relaxed():
    """A relaxed sample of 100 disks (mu = 0.5), prepared as the workflow does."""
    prep = prep_samples.Preparation(n_disks=100, stop_pressure=0.0399, compaction_mu=0)
    return prep_samples.prepare(prep, 0.5, 1).state


GRID = tuple(round(0.15 + 0.025 * k, 3) for k in range(15))  # 0.15 ... 0.5


@pytest.mark.parametrize("kv", [25.0, 2000.0])
def test_past_the_limit_the_energy_balance_fires_before_the_energy_grows(relaxed, kv):
    """The stability study's elastic trial (kn = ks, cn = kv, pure shear) on the grid: the
    first safety factor where the kernel raises is at or below the first one where, without
    the energy check, the kinetic energy ends 100 times that of the reference run; the error
    names the energy balance, and there the half-radius check alone stays silent."""
    def trial(sf, tolerance=ENERGY_TOLERANCE):
        return cv.elastic_trial(relaxed, kv, sf, 400, KN, KN, 0.5, energy_tolerance=tolerance)

    reference = trial(0.1, math.inf)["kinetic_energy"]
    unchecked = {sf: trial(sf, math.inf) for sf in GRID}
    grown = next(sf for sf in GRID if unchecked[sf]["status"] == "exception"
                 or unchecked[sf]["kinetic_energy"] > 100 * reference)
    checked = {sf: trial(sf) for sf in GRID}
    fired = next(sf for sf in GRID if checked[sf]["status"] == "exception")
    assert fired <= grown
    assert checked[fired]["what"].startswith("energy balance: the disks gained")
    assert unchecked[fired]["status"] == "completed"  # the old check was silent here
    for sf in GRID:
        if sf < fired:
            assert checked[sf]["energy_residual"] < 0.1 * ENERGY_TOLERANCE
        else:  # and it keeps firing further out, by the energy balance, before any jump
            assert checked[sf]["status"] == "exception" and "energy balance" in checked[sf]["what"]


@pytest.mark.parametrize("bad", [0.0, -0.1, math.nan, "0.2", None, True])
def test_a_bad_energy_tolerance_is_refused(bad):
    state = samples.dense(4, 4, seed=43)
    phase = Phase(duration=1e-3, interval=1e-3, law="elastic", kn=KN, energy_tolerance=bad)
    with pytest.raises(ValueError, match="energy_tolerance must be positive"):
        run_phase(state, phase)


SIMD = [p for p in _kernel.simd_paths() if p != "scalar"]


@pytest.mark.skipif(not SIMD, reason="this CPU has no AVX2 or AVX-512")
@pytest.mark.parametrize("path", SIMD)
def test_every_path_gives_the_same_balance_and_the_same_failure(path, monkeypatch, relaxed):
    state = samples.dense(12, 11, seed=44, speed=0.2, spin=10.0)  # 132 disks: remainders
    stable = Phase(duration=4e-3, interval=1e-3, law="elastic", kn=2e3, cn=0.01, mu=0.5,
                   drag=20.0, strain_rate=(30.0, 30.0), servo_pressure=5.0, safety_factor=0.2)
    got = {}
    for p in ("scalar", path):
        monkeypatch.setenv("FLOEDEM_SIMD", p)
        _, res = run_phase(state, stable)
        with pytest.raises(InstabilityError, match="energy balance") as err:
            run_phase(relaxed, Phase(duration=0.01, interval=0.01, law="elastic", kn=KN, ks=KN,
                                     cn=25.0, mu=0.5, strain_rate=(0.02, -0.02),
                                     safety_factor=0.6))
        got[p] = ({k: res.intervals[k].tobytes() for k in ENERGY_KEYS},
                  (err.value.step, err.value.time, err.value.what))
    assert got["scalar"] == got[path]


def test_the_stability_study_bisects_the_three_limits(relaxed):
    """studies.stability.blowup_limit: each limit brackets its criterion (a run just under it passes,
    one at its upper bound fails), the energy check fires first, and the dataset keeps every
    trial with and without the check."""
    d = cv.blowup_limit(relaxed, 25.0, [0.1, 0.2, 0.4, 0.8, 1.6], 3, 200, 100.0, 0.1,
                        kn=KN, ks=KN)

    def status(sf, tolerance):
        return cv.elastic_trial(relaxed, 25.0, sf, 200, KN, KN, 0.5,
                                energy_tolerance=tolerance)["status"]

    for name, tolerance in (("exception", ENERGY_TOLERANCE), ("exception_displacement", math.inf)):
        assert status(d[f"sf_{name}"], tolerance) == "completed"
        assert status(d[f"sf_{name}_upper"], tolerance) == "exception"
    assert d["sf_exception_upper"] <= d["sf_energy_upper"]
    assert d["sf_exception_upper"] < d["sf_exception_displacement"]
    assert 0 <= d["energy_residual_stable_max"] < ENERGY_TOLERANCE
    checks = {t["energy_check"] for t in d["trials"]}
    assert checks == {0, 1}
    ds = cv.stability_dataset([d], {25.0: []}, [], {})
    assert ds["sf_exception_displacement"].values[0] == d["sf_exception_displacement"]
    assert len(ds["trial_energy_check"]) == len(d["trials"])
    fired = ds["trial_what"].values[ds["trial_status"].values == "exception"]
    assert any(w.startswith("energy balance") for w in fired)
