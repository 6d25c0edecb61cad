"""The parameters of one phase (a compaction, a relaxation, an experiment), its stop
criterion and its result, and their validation before they reach the kernel."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Literal, Mapping, Optional, Union, get_args

import numpy as np

from .. import _kernel
from .constants import CONSTANTS
from .numbers import check_finite_positive, is_finite, is_integer, is_real, whole_multiple

LAWS = ("viscous_plastic", "elastic")

# The time scheme of the normal force: explicit (eq. 2 with the force at the old velocity) or
# implicit (the force at the velocity it produces, kernel/cpp/Implicit.h; docs/implicit.md).
Scheme = Literal["explicit", "implicit"]
EXPLICIT: Scheme = "explicit"
IMPLICIT: Scheme = "implicit"
SCHEMES: tuple = get_args(Scheme)

# The elastic law's energy balance (kernel/cpp/Energy.h): the largest energy the disks may gain
# beyond the work done on them in an interval, over the energy turned over; stable runs stay
# far below it, past the stable step it rises to about 1 (docs/choices.md, energy-balance
# detector; the stable runs' largest: docs/results.md).
ENERGY_TOLERANCE = 0.2

# Most steps one phase may take: far beyond any real run, it keeps the step counter inside
# int64.
MAX_STEPS = 2**62

# Most threads one phase may use (Phase.threads): far beyond any machine's cores, it catches
# a typo before the kernel starts that many.
MAX_THREADS = 1024


_SOLVER = _kernel.SolverSettings()  # the defaults of kernel/cpp/Params.h

# How the implicit scheme takes the tangential force (kernel/cpp/Implicit.h): lagged, the
# explicit spring (the step bound by it, floedem.implicit_time_step), or implicit, the spring
# at the new velocity too (no stability bound: the step is set by accuracy; docs/implicit.md)
Tangential = Literal["lagged", "implicit"]
TANGENTIAL: tuple = get_args(Tangential)


@dataclass(frozen=True)
class SolverSettings:
    """The implicit scheme's contact solve (projected Gauss-Seidel, kernel/cpp/Implicit.h),
    field for field the C++ ``SolverSettings`` of kernel/cpp/Params.h, whose defaults are the
    only ones (measured in docs/implicit.md): the residual that ends a step's sweeps, in units
    of P*; the most sweeps per step; the over-relaxation factor; and the residual over the
    tolerance at the sweep limit above which the phase fails (math.inf: never, for a fixed
    number of sweeps); how the tangential force is taken (``"lagged"``: explicit, or
    ``"implicit"``: solved with the normal force); and the over-relaxation of the implicit
    tangential row alone (0: ``relaxation``); the weight of the new velocity in the implicit
    spring (1: backward Euler; 0.5: the trapezoidal rule). The config spells it the same, as a ``solver:``
    block."""

    tolerance: float = _SOLVER.tolerance
    max_sweeps: int = _SOLVER.max_sweeps
    relaxation: float = _SOLVER.relaxation
    fail_factor: float = _SOLVER.fail_factor
    tangential: Tangential = _SOLVER.tangential
    tangential_relaxation: float = _SOLVER.tangential_relaxation
    tangential_theta: float = _SOLVER.tangential_theta

    @classmethod
    def of(cls, value: Union["SolverSettings", Mapping, None], **changes) -> "SolverSettings":
        """A SolverSettings from itself, a mapping of its fields (a config's ``solver:``
        block; others refused, naming the key) or None (the defaults), with ``changes``."""
        if value is None:
            value = {}
        if isinstance(value, cls):
            return dataclasses.replace(value, **changes) if changes else value
        if not isinstance(value, Mapping):
            raise ValueError(f"solver must be a mapping of {cls.names()}, got {value!r}")
        unknown = sorted(set(value) - set(cls.names()))
        if unknown:
            raise ValueError(f"solver.{unknown[0]} is not a solver setting (known: {cls.names()})")
        return cls(**{k: _typed(k, v) for k, v in {**value, **changes}.items()})

    @classmethod
    def names(cls) -> tuple:
        return tuple(f.name for f in dataclasses.fields(cls))

    def flat(self) -> dict:
        """The settings as ``solver_<field>`` values, the names of the files' attributes and
        the tables' columns."""
        return {f"solver_{k}": getattr(self, k) for k in self.names()}

    def validate(self) -> None:
        check_finite_positive("solver.tolerance", self.tolerance)
        n = self.max_sweeps
        if not (is_integer(n) and 1 <= n <= MAX_STEPS):
            raise ValueError(f"solver.max_sweeps must be a whole number from 1 to {MAX_STEPS}, "
                             f"got {n!r}")
        w = self.relaxation
        if not (is_finite(w) and 0 < w < 2):
            raise ValueError(f"solver.relaxation must lie in (0, 2) (projected Gauss-Seidel "
                             f"converges there), got {w!r}")
        wt = self.tangential_relaxation
        if not (is_finite(wt) and (wt == 0 or 0 < wt < 2)):
            raise ValueError(f"solver.tangential_relaxation must lie in (0, 2), or be 0 (the "
                             f"relaxation's), got {wt!r}")
        th = self.tangential_theta
        if not (is_finite(th) and 0.5 <= th <= 1):
            raise ValueError(f"solver.tangential_theta must lie in [0.5, 1], got {th!r}")
        f = self.fail_factor
        if not (is_real(f) and not math.isnan(f) and f >= 1):
            raise ValueError(f"solver.fail_factor must be at least 1 (math.inf: never fail), "
                             f"got {f!r}")
        if not (isinstance(self.tangential, str) and self.tangential in TANGENTIAL):
            raise ValueError(f"solver.tangential must be one of {TANGENTIAL}, got "
                             f"{self.tangential!r}")


_MODEL = _kernel.ModelReading()  # the defaults of kernel/cpp/Params.h

# Eq. (7)'s Coulomb cap against the normal force of the same step (the model) or of the
# contact's previous step (a reading the paper leaves open)
CoulombCap = Literal["current", "previous"]
COULOMB_CAPS: tuple = get_args(CoulombCap)


@dataclass(frozen=True)
class Model:
    """Readings of the contact model that the paper leaves open (floedem.studies.readings),
    field for field the C++ ``ModelReading`` of kernel/cpp/Params.h, whose defaults (the model
    of docs/model.md) are the only ones: ``rotation`` False holds every spin at zero (zeroed at
    the start, the torques discarded: an exact constraint, not a large moment of inertia);
    ``coulomb_cap`` "previous" caps eq. (7) against the contact's normal force of the previous
    step (the phase's first step against its own); ``tangential_space`` False takes U_t of
    eq. (3) without the strain rate of space, which contradicts eq. (3) as printed. For the
    viscous-plastic law only. At the defaults every path gives the bits it gave before these
    readings existed; a pair loop with either of the last two runs on the scalar path."""

    rotation: bool = _MODEL.rotation
    coulomb_cap: CoulombCap = _MODEL.coulomb_cap
    tangential_space: bool = _MODEL.tangential_space

    @classmethod
    def of(cls, value: Union["Model", Mapping, None]) -> "Model":
        """A Model from itself, a mapping of its fields (others refused, naming the key) or
        None (the defaults)."""
        if value is None or isinstance(value, cls):
            return value or cls()
        if not isinstance(value, Mapping):
            raise ValueError(f"model must be a mapping of {cls.names()}, got {value!r}")
        unknown = sorted(set(value) - set(cls.names()))
        if unknown:
            raise ValueError(f"model.{unknown[0]} is not a model reading (known: {cls.names()})")
        return cls(**value)

    @classmethod
    def names(cls) -> tuple:
        return tuple(f.name for f in dataclasses.fields(cls))

    def flat(self) -> dict:
        """The readings as ``model_<field>`` netCDF attributes (booleans as 0 or 1)."""
        return {f"model_{k}": (int(v) if isinstance(v, bool) else v)
                for k, v in dataclasses.asdict(self).items()}

    @property
    def is_default(self) -> bool:
        return self == Model()

    def validate(self) -> None:
        for name in ("rotation", "tangential_space"):
            v = getattr(self, name)
            if not isinstance(v, (bool, np.bool_)):
                raise ValueError(f"model.{name} must be true or false, got {v!r}")
        if not (isinstance(self.coulomb_cap, str) and self.coulomb_cap in COULOMB_CAPS):
            raise ValueError(f"model.coulomb_cap must be one of {COULOMB_CAPS}, got "
                             f"{self.coulomb_cap!r}")


def _typed(name: str, value):
    """A config's number as the field's type (YAML reads 100 as an int); anything else is
    left for :meth:`SolverSettings.validate` to refuse."""
    if name in ("max_sweeps", "tangential"):
        return value
    return float(value) if is_real(value) else value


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
    # below 1/sqrt(2): two touching lightest disks (reduced mass m/2) lower eq. (10)'s bound
    # by that factor (docs/model.md, section 6); every workflow phase sets its own
    safety_factor: float = 0.5
    margin: float = 0.1
    max_move_fraction: float = 0.5
    energy_tolerance: float = ENERGY_TOLERANCE  # elastic law only; math.inf: no check
    servo_pressure: float = 0.0
    drag: float = 0.0  # background drag on peculiar motion (1/s), for preparation only
    stop: Optional[Stop] = None
    snapshot_times: tuple = ()
    # intervals (0 the first, -1 the last) at whose last step the contacts are recorded, as a
    # snapshot's records (i, j, normal, forces): the same bits as a run without them
    record_intervals: tuple = ()
    scheme: Scheme = EXPLICIT
    solver: SolverSettings = SolverSettings()  # the implicit scheme's solve
    model: Model = Model()  # readings of the contact model the paper leaves open
    # threads of the kernel's pair loop and disk update (kernel/cpp/Threaded.h): not a
    # result-changing setting, every count gives bitwise the same results
    threads: int = 1

    def __post_init__(self):  # a mapping of the solver's fields (a config's block) becomes one
        object.__setattr__(self, "solver", SolverSettings.of(self.solver))
        if isinstance(self.model, Mapping):
            object.__setattr__(self, "model", Model.of(self.model))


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
    # the contacts at the last step of each of Phase.record_intervals (a snapshot's dict with
    # ``interval``, the interval's index from 0), in the order of the intervals
    records: list = field(default_factory=list)
    scheme: Scheme = EXPLICIT
    # the implicit scheme's solves (zero for the explicit scheme): mean and most sweeps per
    # step, the largest final residual of a step (units of P*)
    solver_sweeps_mean: float = 0.0
    solver_sweeps_max: int = 0
    solver_residual_max: float = 0.0
    # the step's rule is a stability limit (False for the tangentially implicit variant, whose
    # dt_limit, :func:`implicit_time_step`, is a unit of the step only)
    limit_is_stability: bool = True

    @property
    def above_stable_limit(self) -> bool:
        """The step is past the stability limit of its scheme's rule (eq. 10 for the explicit
        scheme, :func:`implicit_time_step` for the implicit one with the lagged tangential
        force; the tangentially implicit variant has none)."""
        return self.limit_is_stability and self.safety_factor > 1.0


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
    check_finite_positive("duration", phase.duration)
    check_finite_positive("interval", phase.interval)
    n_int = phase.duration / phase.interval
    if not math.isfinite(n_int) or n_int > MAX_STEPS:
        raise ValueError(f"duration {phase.duration!r} over interval {phase.interval!r} gives "
                         f"more than {MAX_STEPS} intervals")
    if not whole_multiple(phase.duration, phase.interval):
        raise ValueError(
            f"interval {phase.interval!r} must divide duration {phase.duration!r} a whole number of times"
        )
    validate_solver(phase)
    validate_threads(phase.threads)
    validate_model(phase)
    for name in ("mu", "kv", "ks", "pstar", "kn", "cn", "servo_pressure", "drag"):
        check_finite_positive(name, getattr(phase, name), allow_zero=True)
    if phase.law == "viscous_plastic":
        check_finite_positive("pstar", phase.pstar)
        check_finite_positive("ks", phase.ks)
    else:
        check_finite_positive("kn", phase.kn)
        if phase.mu > 0:
            check_finite_positive("ks", phase.ks)
    check_finite_positive("safety_factor", phase.safety_factor)
    check_finite_positive("margin", phase.margin)
    check_finite_positive("max_move_fraction", phase.max_move_fraction)
    tol = phase.energy_tolerance
    if not (is_real(tol) and not math.isnan(tol) and tol > 0):
        raise ValueError(f"energy_tolerance must be positive (math.inf: no check), got {tol!r}")
    if not isinstance(phase.snapshot_times, (tuple, list)):
        raise ValueError(f"snapshot_times must be a tuple of times, got {phase.snapshot_times!r}")
    for t in phase.snapshot_times:
        if not (is_finite(t) and 0 <= t <= phase.duration):
            raise ValueError(f"snapshot time {t!r} must lie in [0, duration = {phase.duration}]")
    if not isinstance(phase.record_intervals, (tuple, list)):
        raise ValueError(f"record_intervals must be a tuple of interval indices, got "
                         f"{phase.record_intervals!r}")
    n_intervals = round(phase.duration / phase.interval)
    for k in phase.record_intervals:
        if not (isinstance(k, (int, np.integer)) and not isinstance(k, bool)
                and -n_intervals <= k < n_intervals):
            raise ValueError(f"record interval {k!r} must be an interval index in "
                             f"[-{n_intervals}, {n_intervals})")
    if phase.stop is not None:
        if not isinstance(phase.stop, Stop):
            raise ValueError(f"stop must be a floedem.Stop or None, got {phase.stop!r}")
        for f in dataclasses.fields(phase.stop):
            v = getattr(phase.stop, f.name)
            infinite = isinstance(v, (float, np.floating)) and math.isinf(v)  # no bound
            if not (is_real(v) and (is_finite(v) or infinite)):
                raise ValueError(f"stop.{f.name} must be a number, got {v!r}")


def tangent_implicit(phase: Phase) -> bool:
    """The phase runs the tangentially implicit variant (implicit scheme, ``solver.tangential
    = "implicit"``): its step has no stability bound, only an accuracy one."""
    return phase.scheme == IMPLICIT and phase.solver.tangential == "implicit"


def validate_model(phase: Phase) -> None:
    """The readings of the contact model: a :class:`Model`, and away from its defaults only
    for the viscous-plastic law (the elastic law's energy balance assumes the model)."""
    if not isinstance(phase.model, Model):
        raise ValueError(f"model must be a floedem.core.Model, got {phase.model!r}")
    phase.model.validate()
    if not phase.model.is_default and phase.law != "viscous_plastic":
        raise ValueError(f"model readings other than the defaults are for the viscous-plastic "
                         f"law only, got law {phase.law!r} with {phase.model!r}")


def validate_threads(threads) -> None:
    """A thread count: a whole number from 1 to MAX_THREADS."""
    if not (is_integer(threads) and 1 <= threads <= MAX_THREADS):
        raise ValueError(f"threads must be a whole number from 1 to {MAX_THREADS}, got {threads!r}")


def validate_solver(phase: Phase) -> None:
    """The scheme and the implicit solver's settings (checked whatever the scheme)."""
    if not isinstance(phase.scheme, str) or phase.scheme not in SCHEMES:
        raise ValueError(f"scheme must be one of {SCHEMES}, got {phase.scheme!r}")
    if not isinstance(phase.solver, SolverSettings):
        raise ValueError(f"solver must be a SolverSettings, got {phase.solver!r}")
    phase.solver.validate()
    if phase.scheme == IMPLICIT:
        if phase.law != "viscous_plastic":
            raise ValueError(f"the implicit scheme is for the viscous-plastic law only, got "
                             f"law {phase.law!r}")
        if is_real(phase.kv) and math.isinf(phase.kv):
            raise ValueError(
                "kv = inf is the zero-compliance limit, not a run: the implicit problem's matrix "
                "W + I / (kv dt) becomes W, which is singular for a network with more contacts "
                "than degrees of freedom (forces and stresses not unique); run large finite kv "
                "(1e4, 1e5, 1e6) and take the limit")
