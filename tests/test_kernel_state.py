"""Issue 2, tests 8 and 10 (split): the same inputs give bitwise the same outputs, and a run
split in two through the returned State gives bitwise the same result as one run."""

import dataclasses

import numpy as np
import pytest

import kernel_samples as samples
from floedem import Phase, State, run_phase

PHASES = {
    "viscous-plastic": dict(kv=100.0, pstar=0.5, mu=0.5, strain_rate=(20.0, -10.0)),
    "viscous-plastic, mu = 0": dict(kv=2000.0, pstar=0.5, mu=0.0, strain_rate=(0.02, 0.01)),
    "elastic": dict(law="elastic", kn=2e3, cn=0.01, mu=0.3, strain_rate=(10.0, 10.0),
                    safety_factor=0.2),
    "elastic, servo and drag": dict(law="elastic", kn=2e3, cn=0.01, mu=0.0, drag=50.0,
                                    strain_rate=(30.0, 30.0), servo_pressure=5.0,
                                    safety_factor=0.2),
}


def assert_same_state(a: State, b: State):
    for f in dataclasses.fields(State):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            assert np.array_equal(x, y), f"{f.name} differs"
            assert x.tobytes() == y.tobytes(), f"{f.name} differs in its bits"
        else:
            assert x == y, f"{f.name}: {x!r} != {y!r}"


def assert_same_intervals(a: dict, b: dict, rows=slice(None)):
    assert set(a) == set(b)
    for k in a:
        assert a[k][rows].tobytes() == b[k].tobytes(), f"interval {k} differs"


@pytest.mark.parametrize("law", PHASES)
def test_same_inputs_give_the_same_bits(law):
    state = samples.dense(8, 8, seed=31, speed=0.2, spin=10.0)
    before = state.copy()
    phase = Phase(duration=4e-3, interval=1e-3, margin=0.02, snapshot_times=(1e-3,),
                  **PHASES[law])
    out1, res1 = run_phase(state, phase)
    out2, res2 = run_phase(state.copy(), phase)
    assert_same_state(state, before)  # the input is not modified
    assert_same_state(out1, out2)
    assert_same_intervals(res1.intervals, res2.intervals)
    assert (res1.steps, res1.refreshes, res1.dt) == (res2.steps, res2.refreshes, res2.dt)
    for s1, s2 in zip(res1.snapshots, res2.snapshots):
        for k in s1:
            assert np.array_equal(s1[k], s2[k]), k
    assert res1.refreshes > 1 and np.count_nonzero(out1.pairs) > 0


@pytest.mark.parametrize("law", PHASES)
@pytest.mark.parametrize("split", [1, 3])
def test_split_run_gives_the_same_bits(law, split):
    """Four intervals in one call, or `split` intervals then the rest from the returned
    State: the final state (contact history and list bookkeeping included) and the later
    intervals are bitwise the same."""
    state = samples.dense(8, 8, seed=32, speed=0.2, spin=10.0)
    interval = 1e-3
    kw = dict(interval=interval, margin=0.02, **PHASES[law])
    whole, res = run_phase(state, Phase(duration=4 * interval, **kw))
    mid, first = run_phase(state, Phase(duration=split * interval, **kw))
    end, second = run_phase(mid, Phase(duration=(4 - split) * interval, **kw))
    assert first.dt == second.dt == res.dt
    assert_same_state(end, whole)
    assert_same_intervals(res.intervals, first.intervals, slice(0, split))
    assert_same_intervals(res.intervals, second.intervals, slice(split, None))


def test_split_through_a_copy_and_the_kernel_dict():
    """What a stored sample holds (the State's arrays, copied) is enough to continue."""
    state = samples.dense(8, 8, seed=33, speed=0.2, spin=10.0)
    kw = dict(interval=1e-3, margin=0.02, **PHASES["viscous-plastic"])
    whole, _ = run_phase(state, Phase(duration=3e-3, **kw))
    mid, _ = run_phase(state, Phase(duration=1e-3, **kw))
    stored = State.from_kernel({k: (np.array(v) if isinstance(v, np.ndarray) else v)
                                for k, v in mid.to_kernel().items()})
    end, _ = run_phase(stored, Phase(duration=2e-3, **kw))
    assert_same_state(end, whole)


def test_dropping_the_history_changes_the_run():
    """The neighbour block matters: without it the tangential springs restart from zero."""
    state = samples.dense(8, 8, seed=34, speed=0.2, spin=10.0)
    kw = dict(interval=1e-3, margin=0.02, **PHASES["viscous-plastic"])
    whole, _ = run_phase(state, Phase(duration=2e-3, **kw))
    mid, _ = run_phase(state, Phase(duration=1e-3, **kw))
    fresh, _ = run_phase(mid.without_history(), Phase(duration=1e-3, **kw))
    assert not np.array_equal(fresh.v, whole.v)


def test_progress_is_reported_once_per_interval():
    state = samples.dense(6, 6, seed=35)
    seen = []
    _, res = run_phase(state, Phase(duration=5e-3, interval=1e-3, **PHASES["viscous-plastic"]),
                       progress=seen.append)
    assert [p["interval"] for p in seen] == [0, 1, 2, 3, 4]
    np.testing.assert_allclose([p["time"] for p in seen], res.intervals["time"], rtol=0)
    assert [p["step"] for p in seen] == [(k + 1) * res.interval_steps for k in range(5)]
    np.testing.assert_allclose([p["coordination"] for p in seen], res.intervals["coordination"])


def test_mu_zero_leaves_spins_alone():
    """With mu = 0 there are no tangential forces and no torques (eq. 6-7 skipped)."""
    state = samples.dense(6, 6, seed=36, spin=10.0)
    out, res = run_phase(state, Phase(duration=2e-3, interval=1e-3,
                                      **PHASES["viscous-plastic, mu = 0"]))
    assert np.array_equal(out.omega, state.omega)
    np.testing.assert_array_equal(res.intervals["stress_tangential"], 0.0)
    np.testing.assert_array_equal(out.ft, 0.0)


@pytest.mark.parametrize("safety_factor", np.linspace(0.05, 1.0, 20).round(4).tolist())
def test_split_run_reports_the_same_times(safety_factor):
    """The clock is part of the result: interval end times, snapshot times and the state's
    time agree bitwise whether a run is split or not, for any step length."""
    state = samples.two_disks(0.06, 0.3)  # apart: only the clock is tested
    kw = dict(interval=1e-3, safety_factor=safety_factor, kv=100.0, pstar=0.5, mu=0.5)
    whole, res = run_phase(state, Phase(duration=4e-3, snapshot_times=(3.5e-3,), **kw))
    for split in (1, 2, 3):
        mid, first = run_phase(state, Phase(duration=split * 1e-3, **kw))
        end, second = run_phase(mid, Phase(duration=(4 - split) * 1e-3,
                                           snapshot_times=((3.5 - split) * 1e-3,), **kw))
        assert end.time == whole.time
        assert np.array_equal(first.intervals["time"], res.intervals["time"][:split])
        assert np.array_equal(second.intervals["time"], res.intervals["time"][split:])
        if second.snapshots[0]["step"] + first.steps == res.snapshots[0]["step"]:
            assert second.snapshots[0]["time"] == res.snapshots[0]["time"]
    assert abs(whole.time - 4e-3) <= 1e-13 * 4e-3


def test_disks_have_unit_thickness():
    """docs/model.md section 2: m = rho pi r^2, I = m r^2 / 2."""
    r = np.array([0.02, 0.025, 0.03])
    s = State.from_disks(np.full((3, 2), 0.1), r, [0.5, 0.5], rho=917.0)
    np.testing.assert_allclose(s.mass, 917.0 * np.pi * r**2, rtol=1e-15)
    np.testing.assert_allclose(s.inertia, 0.5 * s.mass * r**2, rtol=1e-15)
    assert s.area_fraction == pytest.approx(np.pi * np.sum(r**2) / 0.25, rel=1e-15)
