"""Issue 6: property-based tests (hypothesis) of the kernel's Python API (State, Phase,
run_phase). Random valid inputs run to the end with finite output or raise InstabilityError;
random invalid inputs raise ValueError before any work; nothing else ever escapes."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kernel_samples as samples
from floedem import InstabilityError, Phase, State, Stop, run_phase, time_step

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: float(10.0**e))


RATE = st.one_of(st.just(0.0), st.tuples(st.sampled_from((-1.0, 1.0)), log_uniform(1e-6, 1.0))
                 .map(lambda t: t[0] * t[1]))


@st.composite
def valid_runs(draw):
    """A dense or loose small sample and a phase of at most a few hundred steps."""
    state = samples.dense(draw(st.integers(5, 8)), draw(st.integers(5, 8)),
                          seed=draw(st.integers(0, 2**16)), spacing=draw(st.floats(0.9, 1.2)),
                          speed=draw(st.floats(0.0, 0.1)), spin=draw(st.floats(0.0, 5.0)))
    law = draw(st.sampled_from(("viscous_plastic", "elastic")))
    phase = Phase(
        duration=1.0, interval=1.0, law=law, strain_rate=(draw(RATE), draw(RATE)),
        mu=draw(st.one_of(st.just(0.0), log_uniform(1e-3, 10.0))),
        kv=draw(log_uniform(1.0, 1e5)), ks=draw(log_uniform(1e3, 1e6)),
        pstar=draw(log_uniform(1e-6, 1.0)),
        kn=draw(log_uniform(1e3, 1e6)) if law == "elastic" else 0.0,
        cn=draw(st.floats(0.0, 100.0)), safety_factor=draw(st.floats(0.05, 2.0)),
        margin=draw(st.floats(0.02, 0.3)), drag=draw(st.sampled_from((0.0, 20.0))),
        stop=draw(st.sampled_from((None, Stop(speed_max=1e-3), Stop(coordination_min=3.0)))),
    )
    steps, n_int = draw(st.integers(1, 150)), draw(st.integers(1, 3))
    unit = phase.safety_factor * time_step(state, phase)[1]
    duration = steps * n_int * unit
    return state, dataclasses.replace(phase, duration=duration, interval=duration / n_int)


@SETTINGS
@given(valid_runs())
def test_valid_inputs_run_with_finite_output_or_raise_instability(run):
    state, phase = run
    seen = []
    try:
        out, res = run_phase(state, phase, lambda info: seen.append(info))
    except InstabilityError as e:
        assert math.isfinite(e.time) and e.step >= 0
        return
    finally:
        assert all(math.isfinite(float(v)) for info in seen for v in info.values())
    for name, a in res.intervals.items():
        assert np.all(np.isfinite(np.asarray(a))), name
    for name in ("x", "v", "omega", "cell", "ft", "disp", "growth"):
        assert np.all(np.isfinite(getattr(out, name))), name
    assert res.status in ("completed", "stopped")


# --------------------------------------------------------------------------------------
# invalid inputs
# --------------------------------------------------------------------------------------

BASE_STATE = samples.dense(5, 6, seed=41)
BASE_PHASE = Phase(duration=2e-4, interval=1e-4)
CONTINUED, _ = run_phase(BASE_STATE.copy(), BASE_PHASE)

NOT_A_NUMBER = (None, "1", b"1", [1.0], (1.0,), {}, 1j, True, False, np.bool_(True), object())
NOT_FINITE = (math.nan, math.inf, -math.inf, np.float64("nan"), 10**400, -(10**400))
POSITIVE = ("duration", "interval", "safety_factor", "margin", "max_move_fraction")
NON_NEGATIVE = ("mu", "kv", "ks", "pstar", "kn", "cn", "servo_pressure", "drag")
# zero is invalid where the law needs the parameter
NEEDED = {"viscous_plastic": ("pstar", "ks"), "elastic": ("kn", "ks")}  # ks: mu > 0


@st.composite
def bad_phases(draw):
    law = draw(st.sampled_from(("viscous_plastic", "elastic")))
    phase = dataclasses.replace(BASE_PHASE, law=law, kn=1e5 if law == "elastic" else 0.0)
    name = draw(st.sampled_from(POSITIVE + NON_NEGATIVE + ("law", "strain_rate",
                                                           "snapshot_times", "stop")))
    if name in POSITIVE + NON_NEGATIVE:
        bad = list(NOT_A_NUMBER + NOT_FINITE) + [-1.0, -1e-300, -5]
        if name in POSITIVE or name in NEEDED[law]:
            bad += [0.0, 0]
        value = draw(st.sampled_from(bad))
    elif name == "law":
        value = draw(st.sampled_from((None, "", "Elastic", "plastic", 1, ["elastic"])))
    elif name == "strain_rate":
        value = draw(st.sampled_from((None, "12", (1.0,), (1.0, 2.0, 3.0), (math.nan, 0.0),
                                      (0.0, math.inf), (True, 0.0), (1j, 0.0), ("a", "b"),
                                      (10**400, 0.0), 0.02)))
    elif name == "snapshot_times":
        value = draw(st.sampled_from((1.0, "0", (-1e-5,), (1.0,), (math.nan,), (True,),
                                      (None,), ("0",))))
    else:
        value = draw(st.sampled_from(("stop", 1.0, {"speed_max": 1.0}, Stop(speed_max=math.nan),
                                      Stop(pressure_min="0"), Stop(coordination_min=None),
                                      Stop(kinetic_energy_max=True), Stop(speed_max=10**400))))
    return dataclasses.replace(phase, **{name: value})


@SETTINGS
@given(bad_phases())
def test_invalid_phase_is_a_value_error(phase):
    with pytest.raises(ValueError):
        run_phase(BASE_STATE.copy(), phase)


STEP_OVERFLOW = (
    dict(duration=1e300, interval=1e-300),      # intervals overflow
    dict(duration=1e10, interval=1e10, safety_factor=1e-300),  # steps overflow int64
    dict(duration=1e19, interval=1.0),          # n_intervals beyond int64
    dict(kv=1e308),                              # eq. (10) gives no time step
)


@pytest.mark.parametrize("change", STEP_OVERFLOW)
def test_step_counts_beyond_int64_are_a_value_error(change):
    with pytest.raises(ValueError, match=r"steps|intervals|time step"):
        run_phase(BASE_STATE.copy(), dataclasses.replace(BASE_PHASE, **change))


def _with(name, fn, continued=False):
    s = (CONTINUED if continued else BASE_STATE).copy()
    setattr(s, name, fn(getattr(s, name)))
    return s


def _set(value, index):
    def fn(a):
        a = a.copy()
        a[index] = value
        return a
    return fn


ARRAYS = ("x", "v", "omega", "radius", "mass", "inertia", "cell")
PER_DISK_POSITIVE = ("radius", "mass", "inertia")


@st.composite
def bad_states(draw):
    kind = draw(st.sampled_from(("array_value", "array_form", "scalar", "not_a_state",
                                 "outside", "neighbour")))
    if kind == "array_value":
        name = draw(st.sampled_from(ARRAYS))
        bad = [math.nan, math.inf, -math.inf]
        if name in PER_DISK_POSITIVE + ("cell",):
            bad += [0.0, -1e-3] + ([5e-324, 1e-310] if name != "cell" else [])
        value = draw(st.sampled_from(bad))
        a = getattr(BASE_STATE, name)
        index = draw(st.integers(0, a.shape[0] - 1))
        index = (index, draw(st.integers(0, 1))) if a.ndim == 2 else index
        return _with(name, _set(value, index))
    if kind == "array_form":
        name = draw(st.sampled_from(ARRAYS))
        form = draw(st.sampled_from(("list", "none", "object", "str", "complex", "bool",
                                     "short", "long", "column")))
        fn = {
            "list": lambda a: a.tolist(),
            "none": lambda a: None,
            "object": lambda a: a.astype(object),
            "str": lambda a: a.astype(str),
            "complex": lambda a: a.astype(complex),
            "bool": lambda a: a > 0,
            "short": lambda a: a[:-1],
            "long": lambda a: np.concatenate([a, a[:1]]),
            "column": lambda a: a[..., None],
        }[form]
        return _with(name, fn)
    if kind == "scalar":
        name = draw(st.sampled_from(("time", "pressure_prev")))
        return _with(name, lambda _: draw(st.sampled_from(NOT_FINITE + (None, "0", True, 1j))))
    if kind == "not_a_state":
        return draw(st.sampled_from((None, {}, "state", BASE_STATE.to_kernel())))
    if kind == "outside":
        i, axis = draw(st.integers(0, BASE_STATE.n - 1)), draw(st.integers(0, 1))
        shift = draw(st.sampled_from((-1e-3, 1.01, 5.0)))
        return _with("x", _set(BASE_STATE.cell[axis] * shift if shift > 0 else shift, (i, axis)))
    name = draw(st.sampled_from(("pairs", "shifts", "ft", "fstate", "disp", "growth")))
    form = draw(st.sampled_from(("float", "huge", "nan", "short", "none", "value")))
    if name == "pairs" and form in ("none", "nan"):
        form = "float"  # without pairs the state is a fresh sample, which is valid
    if form == "none" or (form == "nan" and name in ("shifts", "fstate")):
        return _with(name, lambda a: None, continued=True)
    fn = {
        "float": lambda a: a.astype(float) if name in ("pairs", "shifts", "fstate") else a.astype(str),
        "huge": lambda a: (a.astype(np.int64) + 2**40) if name in ("pairs", "shifts", "fstate")
        else a.astype(object),
        "nan": lambda a: np.full_like(a, np.nan),
        "short": lambda a: a[:-1],
        "value": lambda a: (np.full_like(a, 7) if name == "fstate" else
                            np.full_like(a, -1) if name == "pairs" else a[..., None]),
    }[form]
    return _with(name, fn, continued=True)


@SETTINGS
@given(bad_states())
def test_invalid_state_is_a_value_error(state):
    with pytest.raises(ValueError):
        run_phase(state, BASE_PHASE)


@pytest.mark.parametrize("value", [True, np.bool_(False), "1.0", None, 10**400, math.nan, 0.0])
def test_from_disks_refuses_a_bad_density(value):
    with pytest.raises(ValueError, match="rho"):
        State.from_disks(BASE_STATE.x, BASE_STATE.radius, BASE_STATE.cell, rho=value)


def test_a_too_dilute_cell_is_a_value_error():
    s = samples.dense(5, 6, seed=41)
    s.x = s.x * 1e5
    s.cell = s.cell * 1e5
    with pytest.raises(ValueError, match="too dilute"):
        run_phase(s, BASE_PHASE)
