"""The time step of a phase (eq. 10 for the explicit scheme, the tangential spring for the
implicit one) and the lengths the neighbour list works with."""

from __future__ import annotations

import math

import numpy as np

from .. import _kernel
from .phase import IMPLICIT, MAX_STEPS, Phase
from .state import State


def interaction_range(state: State, phase: Phase) -> float:
    """Largest separation the neighbour list keeps: 2 r_max + margin (m)."""
    return 2.0 * float(np.max(state.radius)) + margin_length(state, phase)


def margin_length(state: State, phase: Phase) -> float:
    return phase.margin * 2.0 * float(np.mean(state.radius))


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
    if phase.scheme == IMPLICIT:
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


def step_limit(state: State, **fields) -> float:
    """The stable step (s) of a phase with these :class:`Phase` fields before its safety
    factor (the ``dt_limit`` of :func:`time_step`: eq. 10, or the implicit scheme's rule),
    without writing out a whole phase."""
    return time_step(state, Phase(duration=1.0, interval=1.0, **fields))[1]
