"""The one call per phase: a phase runs start to end inside C++ with the GIL released; Python
only checks the inputs, picks the time step (eq. 10) and wraps the arrays that come back. A
:class:`~floedem.core.phase.Phase` reaches C++ in one place, :func:`kernel_params`, as the
kernel's own parameter struct (``floedem._kernel.Params``, kernel/cpp/Params.h). Every bad
input is a ``ValueError`` naming the parameter and its value, raised before any work.
"""

from __future__ import annotations

import dataclasses
from importlib.metadata import version as _version
from typing import Callable, Optional

from .. import _kernel
from .phase import Phase, PhaseResult, tangent_implicit, validate_phase
from .state import State, validate_state
from .steps import interaction_range, margin_length, time_step

KERNEL_HASH: str = _kernel.KERNEL_HASH
BUILD_FLAGS: str = _kernel.BUILD_FLAGS
VERSION: str = _version("floedem")  # one source: kernel/pyproject.toml

# Most neighbour-grid bins: far beyond any real run, it keeps the grid inside memory.
MAX_BINS = 10**7


class InstabilityError(RuntimeError):
    """The explicit scheme blew up, or (elastic law) began to create energy: raised instead of
    letting a wrong or non-finite state out."""

    def __init__(self, what: str, step: int, time: float, disk: int):
        self.what, self.step, self.time, self.disk = what, step, time, disk
        where = f", disk {disk}" if disk >= 0 else ""
        super().__init__(f"unstable at step {step} (t = {time:.6g} s{where}): {what}")


class SolverError(RuntimeError):
    """The implicit scheme's contact solve ended far above its tolerance (more than
    ``solver.fail_factor`` times ``solver.tolerance``) at its sweep limit."""

    def __init__(self, what: str, step: int, time: float, residual: float, tolerance: float):
        self.what, self.step, self.time = what, step, time
        self.residual, self.tolerance = residual, tolerance
        super().__init__(f"implicit solve failed at step {step} (t = {time:.6g} s): {what}")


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
    "record_intervals": ("snapshot_steps",),
    "stop": ("stop.enabled", "stop.pressure_min", "stop.pressure_max", "stop.coordination_min",
             "stop.kinetic_energy_max", "stop.speed_max"),
    "scheme": ("scheme",),
    "threads": ("threads",),
    "solver": ("solver.tolerance", "solver.max_sweeps", "solver.relaxation", "solver.fail_factor",
               "solver.tangential", "solver.tangential_relaxation",
               "solver.tangential_theta"),
    "model": ("model.rotation", "model.coulomb_cap", "model.tangential_space"),
    **{name: (name,) for name in ("mu", "kv", "ks", "pstar", "kn", "cn", "max_move_fraction",
                                  "energy_tolerance", "servo_pressure", "drag")},
}


def snapshot_steps(phase: Phase, dt: float, interval_steps: int, n_intervals: int) -> list:
    """The step indices of ``phase.snapshot_times`` (the nearest step, at most the last)."""
    return [min(int(round(t / dt)), n_intervals * interval_steps - 1) for t in phase.snapshot_times]


def record_steps(phase: Phase, interval_steps: int, n_intervals: int) -> dict:
    """Interval index (0 the first) -> its last step, for each of ``phase.record_intervals``
    (negative: from the last), in increasing order."""
    ks = sorted({int(k) % n_intervals for k in phase.record_intervals})
    return {k: (k + 1) * interval_steps - 1 for k in ks}


def _split_snapshots(snaps: list, phase: Phase, step: tuple) -> tuple:
    """The kernel's snapshots as (those of ``phase.snapshot_times``, the records of
    ``phase.record_intervals`` with their ``interval``): a step of both is in both."""
    dt, _, interval_steps, n_intervals = step
    by_step = {int(s["step"]): s for s in snaps}
    timed = [by_step[k] for k in sorted(set(snapshot_steps(phase, dt, interval_steps, n_intervals)))
             if k in by_step]
    records = [{**by_step[k], "interval": i}
               for i, k in record_steps(phase, interval_steps, n_intervals).items() if k in by_step]
    return timed, records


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
    p.snapshot_steps = sorted(set(snapshot_steps(phase, dt, interval_steps, n_intervals))
                              | set(record_steps(phase, interval_steps, n_intervals).values()))
    if phase.stop is not None:
        p.stop.enabled = True
        for f in dataclasses.fields(phase.stop):
            setattr(p.stop, f.name, float(getattr(phase.stop, f.name)))
    p.scheme = getattr(_kernel.Scheme, phase.scheme)
    p.threads = int(phase.threads)
    p.solver.tolerance = float(phase.solver.tolerance)
    p.solver.max_sweeps = int(phase.solver.max_sweeps)
    p.solver.relaxation = float(phase.solver.relaxation)
    p.solver.fail_factor = float(phase.solver.fail_factor)
    p.solver.tangential = str(phase.solver.tangential)
    p.solver.tangential_relaxation = float(phase.solver.tangential_relaxation)
    p.solver.tangential_theta = float(phase.solver.tangential_theta)
    p.model.rotation = bool(phase.model.rotation)
    p.model.coulomb_cap = str(phase.model.coulomb_cap)
    p.model.tangential_space = bool(phase.model.tangential_space)
    return p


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
                          res["solver_residual_last"], float(phase.solver.tolerance))
    if res["status"] == "interrupted":  # a callback asked to stop without raising
        raise KeyboardInterrupt("phase interrupted")
    timed, records = _split_snapshots(res["snapshots"], phase, step)
    result = PhaseResult(
        intervals=res["intervals"], status=res["status"], dt=dt, dt_limit=dt_limit,
        steps=res["steps"], interval_steps=interval_steps, n_intervals=n_intervals,
        refreshes=res["refreshes"], safety_factor=float(phase.safety_factor),
        snapshots=timed, records=records, scheme=phase.scheme,
        solver_sweeps_mean=(res["solver_sweeps"] / res["solver_steps"]
                            if res["solver_steps"] else 0.0),
        solver_sweeps_max=int(res["solver_sweeps_max"]),
        solver_residual_max=float(res["solver_residual_max"]),
        limit_is_stability=not tangent_implicit(phase),
    )
    return State.from_kernel(out_state), result
