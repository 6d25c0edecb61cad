"""The Python face of the C++ kernel: typed parameters, validation, one call per phase.

A phase (a compaction, a relaxation, an experiment) runs start to end inside C++ with the GIL
released; Python only checks the inputs, picks the time step (eq. 10) and wraps the
arrays that come back. A :class:`Phase` reaches C++ in one place, :func:`kernel_params`, as
the kernel's own parameter struct (``floedem._kernel.Params``, kernel/cpp/Params.h). Every bad input is a ``ValueError`` naming the parameter and its value,
raised before any work.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from . import _kernel
from .numbers import is_finite, is_integer, is_real

KERNEL_HASH: str = _kernel.KERNEL_HASH
BUILD_FLAGS: str = _kernel.BUILD_FLAGS

LAWS = ("viscous_plastic", "elastic")
SCHEMES = ("explicit", "implicit")

# The elastic law's energy balance (kernel/cpp/Energy.h): the largest energy the disks may gain
# beyond the work done on them in an averaging interval, as a fraction of the energy turned
# over (work done, energy dissipated, the largest kinetic energy). Stable runs stay under 0.05
# (the workflow's compactions: at most 0.041 at the preparation's safety factor 0.2, 0.050 at
# 0.35, the largest stable one; the stability study's elastic trials: under 6e-4); past the
# stable step the scheme creates energy and the residual rises to 0.8 ... 1 within a few
# hundred steps (README, "Run time against error, and stability").
ENERGY_TOLERANCE = 0.2


@dataclass(frozen=True)
class Constants:
    """The physical constants of the paper's programme (docs/model.md section 7), the one place
    their defaults are written; config ``constants:``."""

    mean_diameter: float = 0.05  # m, <d> of eq. (9)
    pstar: float = 0.00625       # N, plastic limit P*
    ks: float = 2.5e5            # N/m, tangential spring
    rho: float = 1.0             # kg m-2 (unit thickness)

    @classmethod
    def from_config(cls, config: dict) -> "Constants":
        """From a workflow config (its ``constants`` section)."""
        section = config["constants"]
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(section) - set(known))
        if unknown:
            raise ValueError(f"constants: unknown key {unknown[0]!r} (known: {known})")
        return cls(**section)


CONSTANTS = Constants()


class InstabilityError(RuntimeError):
    """The explicit scheme blew up, or (elastic law) began to create energy: raised instead of
    letting a wrong or non-finite state out."""

    def __init__(self, what: str, step: int, time: float, disk: int):
        self.what, self.step, self.time, self.disk = what, step, time, disk
        where = f", disk {disk}" if disk >= 0 else ""
        super().__init__(f"unstable at step {step} (t = {time:.6g} s{where}): {what}")


class SolverError(RuntimeError):
    """The implicit scheme's contact solve ended far above its tolerance (more than
    ``solver_fail_factor`` times ``solver_tolerance``) at its sweep limit."""

    def __init__(self, what: str, step: int, time: float, residual: float, tolerance: float):
        self.what, self.step, self.time = what, step, time
        self.residual, self.tolerance = residual, tolerance
        super().__init__(f"implicit solve failed at step {step} (t = {time:.6g} s): {what}")


@dataclass
class State:
    """Disks, cell and contact history; arrays are float64 unless noted.

    ``x`` (N, 2) positions in m, ``v`` (N, 2) peculiar velocities at the half step in m/s,
    ``omega`` (N,) rad/s, ``radius``, ``mass``, ``inertia`` (N,), ``cell`` (2,) side lengths
    in m. The neighbour block (``pairs`` ... ``growth``) is None for a fresh sample and is
    filled by the kernel; it carries the tangential-force history and what the neighbour
    list needs to continue a run bitwise. ``fn`` (optional: zeros where absent) holds each
    pair's normal force at the last implicit step, the warm start of the implicit solver
    (explicit phases carry it unchanged).
    """

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    cell: np.ndarray
    time: float = 0.0
    pressure_prev: float = 0.0
    pairs: Optional[np.ndarray] = None   # (P, 2) int32, i < j, sorted
    shifts: Optional[np.ndarray] = None  # (P, 2) int32 periodic image of j
    ft: Optional[np.ndarray] = None      # (P,) tangential force history, N
    fstate: Optional[np.ndarray] = None  # (P,) int8: 0 no force, 1 creeping, 2 failing
    disp: Optional[np.ndarray] = None    # (N, 2) peculiar displacement since refresh, m
    growth: Optional[np.ndarray] = None  # (2,) growth of space since refresh
    fn: Optional[np.ndarray] = None      # (P,) normal force of the last implicit step, N

    NEIGHBOUR_FIELDS = ("pairs", "shifts", "ft", "fstate", "disp", "growth", "fn")
    OPTIONAL_FIELDS = ("fn",)  # of the neighbour block

    @classmethod
    def from_disks(cls, x, radius, cell, rho: float = CONSTANTS.rho, v=None, omega=None) -> "State":
        """Disks of unit thickness: m = rho pi r^2, I = m r^2 / 2 (docs/model.md section 1)."""
        x = np.array(x, dtype=float)
        radius = np.array(radius, dtype=float)
        n = radius.shape[0] if radius.ndim == 1 else -1
        _check_finite_positive("rho", rho)
        mass = rho * np.pi * radius**2
        return cls(
            x=x,
            v=np.zeros((n, 2)) if v is None else np.array(v, dtype=float),
            omega=np.zeros(n) if omega is None else np.array(omega, dtype=float),
            radius=radius,
            mass=mass,
            inertia=0.5 * mass * radius**2,
            cell=np.array(cell, dtype=float),
        )

    @property
    def n(self) -> int:
        return int(self.radius.shape[0])

    @property
    def area_fraction(self) -> float:
        return float(np.pi * np.sum(self.radius**2) / (self.cell[0] * self.cell[1]))

    def copy(self) -> "State":
        return dataclasses.replace(
            self, **{f.name: _copy(getattr(self, f.name)) for f in dataclasses.fields(self)}
        )

    def without_history(self) -> "State":
        """The same disks with the neighbour list and contact history dropped."""
        return dataclasses.replace(self.copy(), **{k: None for k in self.NEIGHBOUR_FIELDS})

    def to_kernel(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        for k in self.NEIGHBOUR_FIELDS:
            if self.pairs is None or d[k] is None:
                d.pop(k)
        return d

    @classmethod
    def from_kernel(cls, d: dict) -> "State":
        return cls(**{f.name: d[f.name] for f in dataclasses.fields(cls)})


def _copy(a):
    return a.copy() if isinstance(a, np.ndarray) else a


@dataclass(frozen=True)
class Stop:
    """Stop a phase at the end of the first interval where every bound holds."""

    pressure_min: float = -math.inf      # interval mean pressure, N/m
    pressure_max: float = math.inf
    coordination_min: float = 0.0        # interval mean
    kinetic_energy_max: float = math.inf  # at the interval end, J
    speed_max: float = math.inf          # largest disk speed at the interval end, m/s


@dataclass(frozen=True)
class Phase:
    """Parameters of one phase. Rates are principal strain rates along x and y, convergence
    positive (1/s); forces in N, stiffnesses in N/m, viscosities in N s/m, times in s.
    ``margin`` is the neighbour-list skin as a fraction of the mean disk diameter."""

    duration: float
    interval: float
    strain_rate: tuple = (0.0, 0.0)
    law: str = "viscous_plastic"
    mu: float = 0.5
    kv: float = 100.0
    ks: float = CONSTANTS.ks
    pstar: float = CONSTANTS.pstar
    kn: float = 0.0
    cn: float = 0.0
    safety_factor: float = 0.5
    margin: float = 0.1
    max_move_fraction: float = 0.5
    energy_tolerance: float = ENERGY_TOLERANCE  # elastic law only; math.inf: no check
    servo_pressure: float = 0.0
    drag: float = 0.0  # background drag on peculiar motion (1/s), for preparation only
    stop: Optional[Stop] = None
    snapshot_times: tuple = ()
    # the time scheme (explicit: eq. 2 with the force at the old velocity; implicit: the normal
    # force at the velocity it produces, floedem._kernel's Implicit.h) and the implicit
    # solver's settings: residual tolerance in units of P*, most sweeps per step,
    # over-relaxation factor, and the residual over the tolerance at the sweep limit above
    # which the phase fails (math.inf: never; a fixed number of sweeps). The defaults: measured
    # on a 1000-disk sample at kv = 2000 (docs/implicit.md): relaxation 1.4 is within 10% of
    # the fewest sweeps for mu = 0.1, 0.5 and 1 (1.0 takes 1.5 to 2 times as many)
    scheme: str = "explicit"
    solver_tolerance: float = 1e-3
    solver_max_sweeps: int = 200
    solver_relaxation: float = 1.4
    solver_fail_factor: float = 100.0


@dataclass
class PhaseResult:
    """Per-interval series (``intervals``, arrays of length n_done) and the run's numbers.

    ``intervals`` holds the means over each interval's steps and its end-of-interval values,
    among them the census of the overlapping pairs at the interval end (``overlaps``,
    ``unloaded_overlaps``: those to which the law gives no normal force at the end state,
    ``overlap_mean`` over the mean diameter, ``open_area`` in m2, ``open_area_fraction``;
    see results/README.md).

    The elastic law adds its energy balance (J; kernel/cpp/Energy.h): per interval the work
    done on the disks by the strain of space (``work_strain``), the energy dissipated by the
    dashpot and the no-tension cut (``dissipated_normal``), by Coulomb slip
    (``dissipated_slip``) and by the background drag (``dissipated_drag``); at its end the
    energy of the normal and tangential springs (``elastic_energy_end``) and the energy gained
    beyond the work done since the interval's first step (``energy_residual_end``); and the
    largest such residual over the energy turned over (``energy_residual_max``, the quantity
    ``Phase.energy_tolerance`` bounds). Each interval is balanced from its first step to its
    last, so the flows from one interval's last step to the next one's first are in
    neither."""

    intervals: dict
    status: str
    dt: float
    dt_limit: float
    steps: int
    interval_steps: int
    n_intervals: int
    refreshes: int
    safety_factor: float
    snapshots: list = field(default_factory=list)
    scheme: str = "explicit"
    # the implicit scheme's solves (zero for the explicit scheme): mean and most sweeps per
    # step, the largest final residual of a step (units of P*)
    solver_sweeps_mean: float = 0.0
    solver_sweeps_max: int = 0
    solver_residual_max: float = 0.0

    @property
    def above_stable_limit(self) -> bool:
        """The step is past the stability limit of its scheme's rule (eq. 10 for the explicit
        scheme, :func:`implicit_time_step` for the implicit one)."""
        return self.safety_factor > 1.0


# Most steps one phase may take, and most neighbour-grid bins: far beyond any real run, they
# keep the step counter inside int64 and the grid inside memory.
MAX_STEPS = 2**62
MAX_BINS = 10**7


# Relative tolerance of "a whole number of intervals": 0.1 / 0.02 is 5.000000000000001.
WHOLE_TOLERANCE = 1e-9


def whole_multiple(total: float, part: float) -> bool:
    """Whether ``total`` is a whole number (at least one) of ``part``, to within rounding."""
    n = total / part
    return (math.isfinite(n) and round(n) >= 1
            and abs(n - round(n)) <= WHOLE_TOLERANCE * max(1.0, n))


def _check_finite_positive(name, value, allow_zero=False):
    ok = is_finite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        need = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be {need} and finite, got {value!r}")


def _check_array(name, a, shape, dtype=float):
    if not isinstance(a, np.ndarray):
        raise ValueError(f"{name} must be a NumPy array, got {type(a).__name__}")
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if np.issubdtype(dtype, np.floating):
        if not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
            raise ValueError(f"{name} must hold real numbers, got dtype {a.dtype}")
        if not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            raise ValueError(f"{name} must be finite, got {a[tuple(bad)]!r} at index {tuple(bad)}")
    else:
        if not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"{name} must hold integers, got dtype {a.dtype}")
        info = np.iinfo(dtype)
        if a.size and (a.min() < info.min or a.max() > info.max):
            bad = np.argwhere((a < info.min) | (a > info.max))[0]
            raise ValueError(f"{name} must fit {np.dtype(dtype).name}, got {a[tuple(bad)]!r} "
                             f"at index {tuple(bad)}")


def interaction_range(state: State, phase: Phase) -> float:
    """Largest separation the neighbour list keeps: 2 r_max + margin (m)."""
    return 2.0 * float(np.max(state.radius)) + margin_length(state, phase)


def margin_length(state: State, phase: Phase) -> float:
    return phase.margin * 2.0 * float(np.mean(state.radius))


def validate_state(state: State) -> None:
    if not isinstance(state, State):
        raise ValueError(f"state must be a floedem.State, got {type(state).__name__}")
    if not isinstance(state.radius, np.ndarray):
        raise ValueError(f"radius must be a NumPy array, got {type(state.radius).__name__}")
    n = state.n
    if state.radius.ndim != 1 or n == 0:
        raise ValueError(f"N (number of disks) must be positive, got radius shape {state.radius.shape}")
    if n >= 2**31:
        raise ValueError(f"N must be below 2**31, got {n}")
    _check_array("radius", state.radius, (n,))
    for name in ("radius", "mass", "inertia"):
        a = getattr(state, name)
        _check_array(name, a, (n,))
        if np.any(a <= 0):
            i = int(np.argmin(a))
            raise ValueError(f"{name} must be positive, got {a[i]!r} for disk {i}")
        if np.any(a < np.finfo(float).tiny):  # subnormal: eq. (10) would give no time step
            i = int(np.argmin(a))
            raise ValueError(f"{name} must not be subnormal (below {np.finfo(float).tiny:.3g}), "
                             f"got {a[i]!r} for disk {i}")
    _check_array("x", state.x, (n, 2))
    _check_array("v", state.v, (n, 2))
    _check_array("omega", state.omega, (n,))
    _check_array("cell", state.cell, (2,))
    if np.any(state.cell <= 0):
        raise ValueError(f"cell side lengths must be positive, got {state.cell.tolist()}")
    for name in ("time", "pressure_prev"):
        v = getattr(state, name)
        if not is_finite(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    # A fresh sample lies in the cell; a continued one may have drifted out since its last
    # neighbour refresh (positions are wrapped at refreshes only), never by a whole cell.
    lo, hi = (0.0, 1.0) if state.pairs is None else (-1.0, 2.0)
    rel = state.x / state.cell
    if np.any(rel < lo) or np.any(rel > hi):
        i = int(np.argwhere((rel < lo) | (rel > hi))[0][0])
        raise ValueError(
            f"disk {i} at x = {state.x[i].tolist()} lies outside the cell {state.cell.tolist()}"
        )
    if state.pairs is not None:
        p = state.pairs.shape[0] if state.pairs.ndim == 2 else -1
        missing = [k for k in State.NEIGHBOUR_FIELDS
                   if k not in State.OPTIONAL_FIELDS and getattr(state, k) is None]
        if missing:
            raise ValueError(f"neighbour block incomplete: {missing} missing")
        _check_array("pairs", state.pairs, (p, 2), np.int32)
        _check_array("shifts", state.shifts, (p, 2), np.int32)
        _check_array("ft", state.ft, (p,))
        _check_array("fstate", state.fstate, (p,), np.int8)
        _check_array("disp", state.disp, (n, 2))
        _check_array("growth", state.growth, (2,))
        if state.fn is not None:
            _check_array("fn", state.fn, (p,))
            if np.any(state.fn < 0):
                k = int(np.argmin(state.fn))
                raise ValueError(f"fn must be non-negative, got {state.fn[k]!r} for pair {k}")
        if np.any((state.fstate < 0) | (state.fstate > 2)):
            k = int(np.argwhere((state.fstate < 0) | (state.fstate > 2))[0][0])
            raise ValueError(f"fstate must be 0, 1 or 2, got {state.fstate[k]!r} for pair {k}")
        if np.any(state.growth <= 0):
            raise ValueError(f"growth must be positive, got {state.growth.tolist()}")
        _check_pairs(state)


def _check_pairs(state: State) -> None:
    """The neighbour list as the kernel keeps it (Neighbours.cc): pairs i < j, sorted, unique,
    indices in [0, N); and the image shifts of its last refresh, when every disk was wrapped
    into the cell and each pair took its minimum image: each component -1, 0 or 1, and at the
    refresh positions (x - disp) / growth the pair within half a cell on each axis (a wrong
    image puts it at least half a cell away). Disks drift between refreshes, the shifts do not."""
    i, j = state.pairs[:, 0], state.pairs[:, 1]
    bad = (i < 0) | (j <= i) | (j >= state.n)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(f"pairs must satisfy 0 <= i < j < N = {state.n}, got "
                         f"{state.pairs[k].tolist()} for pair {k}")
    key = i.astype(np.int64) * state.n + j
    if np.any(np.diff(key) <= 0):
        k = int(np.argmax(np.diff(key) <= 0)) + 1
        raise ValueError(f"pairs must be sorted and unique, got {state.pairs[k].tolist()} after "
                         f"{state.pairs[k - 1].tolist()} for pair {k}")
    bad = np.abs(state.shifts) > 1
    if np.any(bad):
        k = int(np.argwhere(bad)[0][0])
        raise ValueError(f"shifts must be -1, 0 or 1 (one periodic image), got "
                         f"{state.shifts[k].tolist()} for pair {k}")
    cell = state.cell / state.growth
    ref = (state.x - state.disp) / state.growth
    sep = ref[j] - ref[i] + state.shifts * cell
    bad = np.abs(sep) > 0.5 * cell * (1 + WHOLE_TOLERANCE)
    if np.any(bad):
        k = int(np.argwhere(bad)[0][0])
        raise ValueError(f"shifts {state.shifts[k].tolist()} of pair {k} {state.pairs[k].tolist()} "
                         f"are not the minimum image at the last neighbour refresh")


def validate_phase(phase: Phase) -> None:
    if not isinstance(phase, Phase):
        raise ValueError(f"phase must be a floedem.Phase, got {type(phase).__name__}")
    if not isinstance(phase.law, str) or phase.law not in LAWS:
        raise ValueError(f"law must be one of {LAWS}, got {phase.law!r}")
    rate = phase.strain_rate
    if (not isinstance(rate, (tuple, list, np.ndarray)) or len(rate) != 2
            or not all(is_real(r) for r in rate)):
        raise ValueError(f"strain_rate must be two numbers (ex, ey), got {rate!r}")
    if not all(is_finite(r) for r in rate):
        raise ValueError(f"strain_rate must be finite, got {phase.strain_rate!r}")
    _check_finite_positive("duration", phase.duration)
    _check_finite_positive("interval", phase.interval)
    n_int = phase.duration / phase.interval
    if not math.isfinite(n_int) or n_int > MAX_STEPS:
        raise ValueError(f"duration {phase.duration!r} over interval {phase.interval!r} gives "
                         f"more than {MAX_STEPS} intervals")
    if not whole_multiple(phase.duration, phase.interval):
        raise ValueError(
            f"interval {phase.interval!r} must divide duration {phase.duration!r} a whole number of times"
        )
    validate_solver(phase)
    for name in ("mu", "kv", "ks", "pstar", "kn", "cn", "servo_pressure", "drag"):
        _check_finite_positive(name, getattr(phase, name), allow_zero=True)
    if phase.law == "viscous_plastic":
        _check_finite_positive("pstar", phase.pstar)
        _check_finite_positive("ks", phase.ks)
    else:
        _check_finite_positive("kn", phase.kn)
        if phase.mu > 0:
            _check_finite_positive("ks", phase.ks)
    _check_finite_positive("safety_factor", phase.safety_factor)
    _check_finite_positive("margin", phase.margin)
    _check_finite_positive("max_move_fraction", phase.max_move_fraction)
    tol = phase.energy_tolerance
    if not (is_real(tol) and not math.isnan(tol) and tol > 0):
        raise ValueError(f"energy_tolerance must be positive (math.inf: no check), got {tol!r}")
    if not isinstance(phase.snapshot_times, (tuple, list)):
        raise ValueError(f"snapshot_times must be a tuple of times, got {phase.snapshot_times!r}")
    for t in phase.snapshot_times:
        if not (is_finite(t) and 0 <= t <= phase.duration):
            raise ValueError(f"snapshot time {t!r} must lie in [0, duration = {phase.duration}]")
    if phase.stop is not None:
        if not isinstance(phase.stop, Stop):
            raise ValueError(f"stop must be a floedem.Stop or None, got {phase.stop!r}")
        for f in dataclasses.fields(phase.stop):
            v = getattr(phase.stop, f.name)
            infinite = isinstance(v, (float, np.floating)) and math.isinf(v)  # no bound
            if not (is_real(v) and (is_finite(v) or infinite)):
                raise ValueError(f"stop.{f.name} must be a number, got {v!r}")


def validate_solver(phase: Phase) -> None:
    """The scheme and the implicit solver's settings (checked whatever the scheme)."""
    if not isinstance(phase.scheme, str) or phase.scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {phase.scheme!r}")
    _check_finite_positive("solver_tolerance", phase.solver_tolerance)
    n = phase.solver_max_sweeps
    if not (is_integer(n) and 1 <= n <= MAX_STEPS):
        raise ValueError(f"solver_max_sweeps must be a whole number from 1 to {MAX_STEPS}, "
                         f"got {n!r}")
    w = phase.solver_relaxation
    if not (is_finite(w) and 0 < w < 2):
        raise ValueError(f"solver_relaxation must lie in (0, 2) (projected Gauss-Seidel "
                         f"converges there), got {w!r}")
    f = phase.solver_fail_factor
    if not (is_real(f) and not math.isnan(f) and f >= 1):
        raise ValueError(f"solver_fail_factor must be at least 1 (math.inf: never fail), "
                         f"got {f!r}")
    if phase.scheme == "implicit":
        if phase.law != "viscous_plastic":
            raise ValueError(f"the implicit scheme is for the viscous-plastic law only, got "
                             f"law {phase.law!r}")
        if is_real(phase.kv) and math.isinf(phase.kv):
            raise ValueError(
                "kv = inf is the zero-compliance limit, not a run: the implicit problem's matrix "
                "W + I / (kv dt) becomes W, which is singular for a network with more contacts "
                "than degrees of freedom (forces and stresses not unique); run large finite kv "
                "(1e4, 1e5, 1e6) and take the limit")


def implicit_time_step(state: State, phase: Phase) -> float:
    """The stable step (s) of the implicit scheme, whose normal force is unconditionally
    stable: the explicit tangential spring (eq. 6) of two touching disks. Its relative
    tangential velocity at the contact, u_t = (v_2 - v_1) . t - w_1 r_1 - w_2 r_2, obeys
    u_t'' = -ks (1/m_1 + 1/m_2 + r_1^2/I_1 + r_2^2/I_2) u_t (translation and rotation of both
    disks), and the leapfrog of eq. (1)-(2) with the incremental spring is stable for
    dt < 2 / omega, omega^2 = ks (1/m_1 + 1/m_2 + r_1^2/I_1 + r_2^2/I_2); taken for the two
    disks with the largest 1/m + r^2/I (for uniform disks, I = m r^2 / 2: dt < 2 sqrt(m / (6 ks))
    for two of the lightest). Like eq. (10) it is an upper bound: a disk with several
    sticking contacts lowers the real limit (the safety factor covers it). The spring is
    there whatever mu, so mu = 0 uses the same rule."""
    q = np.sort(1.0 / state.mass + state.radius**2 / state.inertia)[::-1]
    inv_mass = float(q[0] + (q[1] if q.size > 1 else q[0]))
    return 2.0 / math.sqrt(phase.ks * inv_mass)


def time_step(state: State, phase: Phase) -> tuple[float, float, int, int]:
    """The stable step of the phase's scheme, times the safety factor, rounded down so that a
    whole number of steps fills each interval. Returns (dt, dt_limit, interval_steps,
    n_intervals).

    Explicit scheme: eq. (10) for the lightest disk, the oscillator k = ks, c = kv in the
    viscous-plastic phase and k = kn, c = cn while preparing (with friction, the stiffer of kn
    and ks, since the tangential spring also acts). Implicit scheme:
    :func:`implicit_time_step`.
    """
    m = float(np.min(state.mass))
    if phase.scheme == "implicit":
        k, c = phase.ks, 0.0
        dt_limit = implicit_time_step(state, phase)
        rule = "the implicit scheme's rule (tangential spring)"
    else:
        if phase.law == "viscous_plastic":
            k, c = phase.ks, phase.kv
        else:
            k, c = (max(phase.kn, phase.ks) if phase.mu > 0 else phase.kn), phase.cn
        dt_limit = _kernel.oscillator_dt(k, c, m)
        rule = "eq. (10)"
    target = phase.safety_factor * dt_limit
    if not (math.isfinite(target) and target > 0):
        raise ValueError(f"the time step of {rule} is {dt_limit!r} s for the lightest disk "
                         f"(mass {m!r} kg, k = {k!r} N/m, c = {c!r} N s/m), times safety_factor "
                         f"{phase.safety_factor!r}: no usable time step")
    per_interval = phase.interval / target * (1 - 1e-12)
    n_intervals = int(round(phase.duration / phase.interval))
    if not per_interval * n_intervals < MAX_STEPS:
        raise ValueError(f"duration {phase.duration!r} s at time step {target:.3g} s (safety_factor "
                         f"{phase.safety_factor!r}) needs about {per_interval * n_intervals:.3g} "
                         f"steps, more than {MAX_STEPS}")
    interval_steps = max(1, math.ceil(per_interval))
    dt = phase.interval / interval_steps
    return dt, dt_limit, interval_steps, n_intervals


# How each field of a Phase reaches the kernel's Params (kernel/cpp/Params.h): the Params
# fields it sets, by name (``solver.tolerance``: a field of a nested struct). Fields copied as
# they are have the same name on both sides; tests/test_kernel_validation.py checks that every
# Phase field and every bound Params field is in this table.
KERNEL_FIELDS = {
    "duration": ("n_intervals",),
    "interval": ("dt", "interval_steps"),
    "safety_factor": ("dt",),
    "strain_rate": ("ex", "ey"),
    "law": ("law",),
    "margin": ("margin",),
    "snapshot_times": ("snapshot_steps",),
    "stop": ("stop.enabled", "stop.pressure_min", "stop.pressure_max", "stop.coordination_min",
             "stop.kinetic_energy_max", "stop.speed_max"),
    "scheme": ("scheme",),
    "solver_tolerance": ("solver.tolerance",),
    "solver_max_sweeps": ("solver.max_sweeps",),
    "solver_relaxation": ("solver.relaxation",),
    "solver_fail_factor": ("solver.fail_factor",),
    **{name: (name,) for name in ("mu", "kv", "ks", "pstar", "kn", "cn", "max_move_fraction",
                                  "energy_tolerance", "servo_pressure", "drag")},
}


def kernel_params(state: State, phase: Phase, step: Optional[tuple] = None) -> "_kernel.Params":
    """The kernel's parameters of ``phase`` from ``state`` (validated by the caller): the time
    step of :func:`time_step` (``step``, its result, where the caller has it), the margin in
    m, the snapshot times as step indices."""
    dt, _, interval_steps, n_intervals = time_step(state, phase) if step is None else step
    p = _kernel.Params()
    p.law = getattr(_kernel.ForceLaw, phase.law)
    p.ex, p.ey = (float(r) for r in phase.strain_rate)
    for name in ("mu", "kv", "ks", "pstar", "kn", "cn", "max_move_fraction", "energy_tolerance",
                 "servo_pressure", "drag"):
        setattr(p, name, float(getattr(phase, name)))
    p.dt, p.n_intervals, p.interval_steps = dt, n_intervals, interval_steps
    p.margin = margin_length(state, phase)
    p.snapshot_steps = sorted({min(int(round(t / dt)), n_intervals * interval_steps - 1)
                               for t in phase.snapshot_times})
    if phase.stop is not None:
        p.stop.enabled = True
        for f in dataclasses.fields(phase.stop):
            setattr(p.stop, f.name, float(getattr(phase.stop, f.name)))
    p.scheme = getattr(_kernel.Scheme, phase.scheme)
    p.solver.tolerance = float(phase.solver_tolerance)
    p.solver.max_sweeps = int(phase.solver_max_sweeps)
    p.solver.relaxation = float(phase.solver_relaxation)
    p.solver.fail_factor = float(phase.solver_fail_factor)
    return p


def step_limit(state: State, **fields) -> float:
    """The stable step (s) of a phase with these :class:`Phase` fields before its safety
    factor (the ``dt_limit`` of :func:`time_step`: eq. 10, or the implicit scheme's rule),
    without writing out a whole phase."""
    return time_step(state, Phase(duration=1.0, interval=1.0, **fields))[1]


def run_phase(
    state: State, phase: Phase, progress: Optional[Callable[[dict], None]] = None
) -> tuple[State, PhaseResult]:
    """Run one phase from ``state``; returns the new state and the per-interval results.

    ``progress`` is called at the end of every interval with a small dict (interval, step,
    time, pressure, coordination, area_fraction, kinetic_energy). Raises ``ValueError`` on
    bad input, ``InstabilityError`` if the state blows up, ``KeyboardInterrupt`` on Ctrl-C.
    """
    validate_state(state)
    validate_phase(phase)
    rng = interaction_range(state, phase)
    if min(state.cell) < 2.0 * rng:
        raise ValueError(
            f"cell {state.cell.tolist()} m is smaller than twice the interaction range "
            f"{rng:.6g} m (2 r_max + margin): the minimum image would break"
        )
    bins = float(state.cell[0] / rng) * float(state.cell[1] / rng)
    if bins > MAX_BINS:
        raise ValueError(
            f"cell {state.cell.tolist()} m holds {bins:.3g} neighbour-grid bins of the interaction "
            f"range {rng:.6g} m, more than {MAX_BINS:.0e}: the system is too dilute for the grid")
    step = time_step(state, phase)
    dt, dt_limit, interval_steps, n_intervals = step
    params = kernel_params(state, phase, step)
    try:
        out_state, res = _kernel.run_phase(state.to_kernel(), params, progress)
    except MemoryError as e:  # std::bad_alloc from C++, which knows neither N nor the phase
        pairs = "" if state.pairs is None else f", {state.pairs.shape[0]} listed pairs"
        raise MemoryError(f"out of memory ({str(e) or 'std::bad_alloc'}) in a {phase.law} phase of "
                          f"N = {state.n} disks{pairs}, {bins:.3g} neighbour-grid bins, "
                          f"{n_intervals * interval_steps} steps") from None
    if res["status"] == "unstable":
        raise InstabilityError(res["what"], res["bad_step"], res["bad_time"], res["bad_disk"])
    if res["status"] == "solver_failed":
        raise SolverError(res["what"], res["bad_step"], res["bad_time"],
                          res["solver_residual_last"], float(phase.solver_tolerance))
    if res["status"] == "interrupted":  # a callback asked to stop without raising
        raise KeyboardInterrupt("phase interrupted")
    result = PhaseResult(
        intervals=res["intervals"], status=res["status"], dt=dt, dt_limit=dt_limit,
        steps=res["steps"], interval_steps=interval_steps, n_intervals=n_intervals,
        refreshes=res["refreshes"], safety_factor=float(phase.safety_factor),
        snapshots=res["snapshots"], scheme=phase.scheme,
        solver_sweeps_mean=(res["solver_sweeps"] / res["solver_steps"]
                            if res["solver_steps"] else 0.0),
        solver_sweeps_max=int(res["solver_sweeps_max"]),
        solver_residual_max=float(res["solver_residual_max"]),
    )
    return State.from_kernel(out_state), result
