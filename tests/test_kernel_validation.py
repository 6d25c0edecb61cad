"""Issue 2, test 9: every bad input is a ValueError naming the parameter (and its value)
before any work; a far too long step is loud in the elastic phase (InstabilityError, never
NaN) and shows in the chatter count in the viscous-plastic phase."""

import dataclasses
import math
import re

import numpy as np
import pytest

import kernel_samples as samples
from floedem import InstabilityError, Phase, State, run_phase

GOOD = Phase(duration=2e-4, interval=1e-4)


def good_state() -> State:
    return samples.dense(5, 6, seed=41)


def with_array(name, fn):
    def make():
        s = good_state()
        setattr(s, name, fn(getattr(s, name).copy()))
        return s
    return make


def set_at(value, index):
    def fn(a):
        a[index] = value
        return a
    return fn


BAD_STATES = {
    "N = 0": (lambda: State.from_disks(np.zeros((0, 2)), np.zeros(0), [1.0, 1.0]), r"\bN\b"),
    "zero radius": (with_array("radius", set_at(0.0, 3)), r"radius.*0\.0"),
    "negative radius": (with_array("radius", set_at(-0.02, 0)), r"radius.*-0\.02"),
    "NaN radius": (with_array("radius", set_at(np.nan, 1)), r"radius.*nan"),
    "zero mass": (with_array("mass", set_at(0.0, 2)), r"mass.*0\.0"),
    "negative mass": (with_array("mass", set_at(-1.0, 2)), r"mass.*-1\.0"),
    "infinite mass": (with_array("mass", set_at(np.inf, 2)), r"mass.*inf"),
    "negative inertia": (with_array("inertia", set_at(-1.0, 5)), r"inertia.*-1\.0"),
    "NaN position": (with_array("x", set_at(np.nan, (4, 1))), r"\bx\b.*nan"),
    "infinite position": (with_array("x", set_at(-np.inf, (0, 0))), r"\bx\b.*inf"),
    "NaN velocity": (with_array("v", set_at(np.nan, (7, 0))), r"\bv\b.*nan"),
    "infinite velocity": (with_array("v", set_at(np.inf, (7, 1))), r"\bv\b.*inf"),
    "NaN spin": (with_array("omega", set_at(np.nan, 3)), r"omega.*nan"),
    "disk left of the cell": (with_array("x", set_at(-0.01, (6, 0))), r"disk 6.*outside the cell"),
    "disk above the cell": (with_array("x", set_at(9.0, (2, 1))), r"disk 2.*outside the cell"),
    "x has 3 columns": (with_array("x", lambda a: np.zeros((len(a), 3))), r"\bx\b.*shape"),
    "x too short": (with_array("x", lambda a: a[:-1]), r"\bx\b.*shape"),
    "v too long": (with_array("v", lambda a: np.vstack([a, a[:1]])), r"\bv\b.*shape"),
    "omega 2-D": (with_array("omega", lambda a: a[:, None]), r"omega.*shape"),
    "mass too short": (with_array("mass", lambda a: a[1:]), r"mass.*shape"),
    "inertia too long": (with_array("inertia", lambda a: np.append(a, 1.0)), r"inertia.*shape"),
    "radius 2-D": (with_array("radius", lambda a: a[:, None]), r"\bN\b|radius"),
    "cell of 3 sides": (with_array("cell", lambda a: np.append(a, 1.0)), r"cell.*shape"),
    "zero cell side": (with_array("cell", set_at(0.0, 1)), r"cell.*0\.0"),
    "NaN cell side": (with_array("cell", set_at(np.nan, 0)), r"cell.*nan"),
    "cell too small": (lambda: samples.dense(2, 2, seed=41), r"cell.*interaction range"),
}


@pytest.mark.parametrize("make,match", BAD_STATES.values(), ids=BAD_STATES.keys())
def test_bad_state_is_a_value_error(make, match):
    state = make()
    with pytest.raises(ValueError, match=match):
        run_phase(state, GOOD)


def test_bad_continued_state_is_a_value_error():
    state, _ = run_phase(good_state(), GOOD)
    for name, bad in (("ft", state.ft[:-1]), ("fstate", state.fstate[:, None]),
                      ("disp", state.disp[:, :1]), ("growth", np.ones(3)),
                      ("shifts", state.shifts[1:]), ("ft", np.full_like(state.ft, np.nan))):
        s = state.copy()
        setattr(s, name, bad)
        with pytest.raises(ValueError, match=name):
            run_phase(s, GOOD)
    s = state.copy()
    s.disp = None
    with pytest.raises(ValueError, match="disp"):
        run_phase(s, GOOD)
    s = state.copy()  # a pair index out of range is caught before it can touch memory
    s.pairs = s.pairs.copy()
    s.pairs[-1, 1] = state.n
    with pytest.raises(ValueError, match="pair"):
        run_phase(s, GOOD)


BAD_PHASES = {
    "negative kv": (dict(kv=-1.0), r"kv.*-1\.0"),
    "NaN kv": (dict(kv=math.nan), r"kv.*nan"),
    "negative ks": (dict(ks=-2.5e5), r"ks.*-250000"),
    "zero ks": (dict(ks=0.0), r"ks.*0\.0"),
    "negative P*": (dict(pstar=-0.00625), r"pstar.*-0\.00625"),
    "zero P*": (dict(pstar=0.0), r"pstar.*0\.0"),
    "negative mu": (dict(mu=-0.1), r"mu.*-0\.1"),
    "infinite mu": (dict(mu=math.inf), r"mu.*inf"),
    "negative kn": (dict(law="elastic", kn=-1.0), r"kn.*-1\.0"),
    "zero kn, elastic": (dict(law="elastic", kn=0.0), r"kn.*0\.0"),
    "negative cn": (dict(law="elastic", kn=1e3, cn=-1.0), r"cn.*-1\.0"),
    "negative drag": (dict(drag=-1.0), r"drag.*-1\.0"),
    "zero safety factor": (dict(safety_factor=0.0), r"safety_factor.*0\.0"),
    "negative safety factor": (dict(safety_factor=-0.5), r"safety_factor.*-0\.5"),
    "NaN safety factor": (dict(safety_factor=math.nan), r"safety_factor.*nan"),
    "infinite safety factor": (dict(safety_factor=math.inf), r"safety_factor.*inf"),
    "zero duration": (dict(duration=0.0), r"duration.*0\.0"),
    "negative duration": (dict(duration=-0.1), r"duration.*-0\.1"),
    "NaN duration": (dict(duration=math.nan), r"duration.*nan"),
    "zero interval": (dict(interval=0.0), r"interval.*0\.0"),
    "negative interval": (dict(interval=-1e-4), r"interval.*-0\.0001"),
    "interval not dividing": (dict(duration=1e-3, interval=3e-4), r"interval.*0\.0003.*divide"),
    "interval longer": (dict(duration=1e-4, interval=2e-4), r"interval.*divide"),
    "zero margin": (dict(margin=0.0), r"margin.*0\.0"),
    "negative margin": (dict(margin=-0.1), r"margin.*-0\.1"),
    "unknown law": (dict(law="plastic"), r"law.*plastic"),
    "NaN strain rate": (dict(strain_rate=(math.nan, 0.0)), r"strain_rate.*nan"),
    "one strain rate": (dict(strain_rate=(0.02,)), r"strain_rate"),
    "snapshot after the end": (dict(snapshot_times=(1.0,)), r"snapshot.*1\.0"),
    "record past the last interval": (dict(record_intervals=(5,)), r"record interval 5"),
    "record interval not an index": (dict(record_intervals=(0.5,)), r"record interval 0\.5"),
    "negative max move": (dict(max_move_fraction=-0.5), r"max_move_fraction.*-0\.5"),
}


@pytest.mark.parametrize("change,match", BAD_PHASES.values(), ids=BAD_PHASES.keys())
def test_bad_phase_is_a_value_error(change, match):
    state = good_state()
    before = state.copy()
    with pytest.raises(ValueError, match=match):
        run_phase(state, dataclasses.replace(GOOD, **change))
    np.testing.assert_array_equal(state.x, before.x)  # no work was done
    assert state.pairs is None


def test_safety_factor_above_one_is_allowed_and_flagged():
    _, res = run_phase(good_state(), dataclasses.replace(GOOD, safety_factor=1.5))
    assert res.above_stable_limit and res.safety_factor == 1.5
    _, res = run_phase(good_state(), GOOD)
    assert not res.above_stable_limit


def elastic_sample(seed):
    # a jammed sample: each disk touches several, as after compaction
    return samples.dense(8, 8, seed=seed, spacing=0.97, jitter=0.05, speed=0.01)


@pytest.mark.parametrize("mu", [0.0, 0.5])
@pytest.mark.parametrize("safety_factor", [5.0, 20.0, 200.0])
@pytest.mark.parametrize("seed", [42, 43])
def test_elastic_phase_far_past_the_stable_step_raises(mu, safety_factor, seed):
    """With the step far above eq. (10), the elastic contacts ring up until a disk jumps: an
    InstabilityError that says when and where, and no NaN anywhere."""
    state = elastic_sample(seed)
    phase = Phase(duration=0.5, interval=0.05, law="elastic", kn=1e3, cn=0.0, mu=mu, ks=1e3,
                  safety_factor=safety_factor)
    with pytest.raises(InstabilityError) as err:
        run_phase(state, phase)
    e = err.value
    assert e.step >= 0 and math.isfinite(e.time) and 0 <= e.disk < state.n
    assert re.search(r"unstable at step \d+ \(t = .* s, disk \d+\)", str(e))
    assert "moved more than" in e.what or "non-finite" in e.what
    # the same sample at a stable step runs through, finite everywhere
    out, res = run_phase(state, dataclasses.replace(phase, duration=0.01, interval=0.005,
                                                    safety_factor=0.3))
    assert np.all(np.isfinite(out.x)) and np.all(np.isfinite(out.v))
    assert all(np.all(np.isfinite(v)) for v in res.intervals.values())


def test_shrinking_below_the_minimum_image_raises():
    """A cell converging until it is shorter than twice the interaction range stops with an
    InstabilityError that says so, before the minimum image can break."""
    state = samples.dense(4, 4, seed=44)  # about 2.6 ranges per side
    with pytest.raises(InstabilityError, match="twice the interaction range"):
        run_phase(state, Phase(duration=0.1, interval=0.01, strain_rate=(5.0, 5.0)))


def chatter(safety_factor, seed):
    state = samples.dense(8, 8, seed=seed, spacing=0.97, jitter=0.05, speed=0.0, spin=0.0)
    phase = Phase(duration=4e-3, interval=1e-3, strain_rate=(0.02, -0.02), kv=100.0, mu=0.5,
                  safety_factor=safety_factor)
    out, res = run_phase(state, phase)
    for v in res.intervals.values():
        assert np.all(np.isfinite(v))
    assert np.all(np.isfinite(out.v))
    return res.intervals["chatter_fraction"]


@pytest.mark.parametrize("seed", [45, 46])
def test_viscous_plastic_past_the_stable_step_chatters(seed):
    """Past the stable step the capped viscous force flips between 0 and P* from step to step
    (docs/model.md, section 6): bounded and finite, but loud in the chatter count of every interval."""
    stable = chatter(0.2, seed)
    unstable = chatter(3.0, seed)
    assert np.all(stable[1:] < 1e-3)  # after the start-up transient
    assert np.all(unstable > 0.02)
    assert np.mean(unstable) > 20 * np.mean(stable)


# --- a Phase reaches C++ in one place, every field of it -----------------------------------

def _bound_fields(obj, prefix=""):
    """The attributes the binding exposes (pybind11 def_readwrite), nested structs by path."""
    from floedem import _kernel

    out = set()
    for name in dir(obj):
        if name.startswith("_"):
            continue
        value = getattr(obj, name)
        if isinstance(value, (_kernel.StopCriteria, _kernel.SolverSettings, _kernel.ModelReading)):
            out |= _bound_fields(value, f"{prefix}{name}.")
        elif not callable(value) or isinstance(value, (_kernel.ForceLaw, _kernel.Scheme)):
            out.add(prefix + name)
    return out


def test_every_phase_field_crosses_to_the_kernel_and_every_kernel_field_is_set():
    import dataclasses

    from floedem import _kernel
    from floedem.core import KERNEL_FIELDS

    assert set(KERNEL_FIELDS) == {f.name for f in dataclasses.fields(Phase)}
    targets = {t for ts in KERNEL_FIELDS.values() for t in ts}
    assert targets == _bound_fields(_kernel.Params())


def test_the_kernel_params_read_back_as_the_phase_gave_them():
    import dataclasses

    from floedem.core import (KERNEL_FIELDS, Model, SolverSettings, Stop, kernel_params,
                              margin_length, time_step)

    state = samples.dense(8, 8, seed=41)
    # every field away from its default, each to a value of its own
    phase = Phase(duration=0.2, interval=0.1, strain_rate=(0.011, -0.013), law="elastic",
                  mu=0.31, kv=17.0, ks=3.1e5, pstar=0.007, kn=2.9e5, cn=0.37,
                  safety_factor=0.41, margin=0.23, max_move_fraction=0.43,
                  energy_tolerance=0.47, servo_pressure=0.53, drag=5.9,
                  stop=Stop(pressure_min=0.61, pressure_max=0.67, coordination_min=0.71,
                            kinetic_energy_max=0.73, speed_max=0.79),
                  snapshot_times=(0.05,), record_intervals=(-1,), scheme="implicit",
                  solver=SolverSettings(tolerance=2e-3, max_sweeps=37, relaxation=1.3,
                                        fail_factor=41.0), threads=3,
                  model=Model(rotation=False, coulomb_cap="previous", tangential_space=False))
    defaults = Phase(duration=1.0, interval=1.0)
    unchanged = [f.name for f in dataclasses.fields(Phase)
                 if getattr(phase, f.name) == getattr(defaults, f.name)]
    assert unchanged == [], unchanged
    p = kernel_params(state, phase)
    dt, _, interval_steps, n_intervals = time_step(state, phase)
    for name, targets in KERNEL_FIELDS.items():
        if targets == (name,) and name not in ("law", "margin", "scheme"):
            assert getattr(p, name) == getattr(phase, name), name
    assert (p.ex, p.ey) == phase.strain_rate
    assert (p.law.name, p.scheme.name) == (phase.law, phase.scheme)
    assert (p.dt, p.interval_steps, p.n_intervals) == (dt, interval_steps, n_intervals)
    assert p.margin == margin_length(state, phase)
    # the snapshot's step and the last interval's last step (record_intervals)
    assert p.snapshot_steps == [int(round(0.05 / dt)), n_intervals * interval_steps - 1]
    assert p.stop.enabled
    for f in dataclasses.fields(Stop):
        assert getattr(p.stop, f.name) == getattr(phase.stop, f.name), f.name
    for name in ("tolerance", "max_sweeps", "relaxation", "fail_factor"):
        assert getattr(p.solver, name) == getattr(phase.solver, name), name
    for name in Model.names():
        assert getattr(p.model, name) == getattr(phase.model, name), name


def test_a_default_is_written_once():
    from floedem import CONSTANTS
    from floedem.runs.experiment import Experiment
    from floedem.runs.samples import Preparation

    for record in (Phase(duration=1.0, interval=1.0), Experiment(), Preparation()):
        for name in ("ks", "pstar"):
            assert getattr(record, name) == getattr(CONSTANTS, name)
    assert Preparation().mean_diameter == CONSTANTS.mean_diameter
    assert Preparation().rho == CONSTANTS.rho


def test_the_solver_settings_mirror_the_kernels_struct():
    """floedem.core.SolverSettings has the C++ SolverSettings' fields (kernel/cpp/Params.h)
    and takes its defaults from there: one set of defaults, read off the built kernel."""
    import dataclasses

    from floedem import _kernel
    from floedem.core import SolverSettings

    cpp = _kernel.SolverSettings()
    bound = {n for n in dir(cpp) if not n.startswith("_")}
    assert set(SolverSettings.names()) == bound
    for f in dataclasses.fields(SolverSettings):
        assert f.default == getattr(cpp, f.name), f.name
    assert Phase(duration=1.0, interval=1.0).solver == SolverSettings()
    # a config's block, typed as the fields are; an unknown key named
    assert SolverSettings.of({"fail_factor": 100, "max_sweeps": 5}) == \
        SolverSettings(fail_factor=100.0, max_sweeps=5)
    with pytest.raises(ValueError, match="solver.sweeps is not a solver setting"):
        SolverSettings.of({"sweeps": 5})
