"""The half-step check: is an experiment's time step short enough for its stresses?

Past its accuracy limit the explicit scheme fails silently (docs/model.md, section 6): the
cap at P* and the no-tension rule keep every value finite and plausible. The check asks the
question directly. From the experiment's final state it runs a short window twice, at the
experiment's step dt and at dt / 2, and compares the stresses averaged over the window:

    change_mean = |p(dt) - p(dt/2)| / |p(dt/2)|,   change_dev = |s(dt) - s(dt/2)| / |p(dt/2)|,
    step_check_change = max(change_mean, change_dev),

with p = (sigma_c + sigma_v) / 2 the mean stress and s = sigma1' = (sigma_c - sigma_v) / 2
the deviatoric stress, both relative to the experiment's mean stress p_exp over its
yield-curve window (the intervals after the first), as the run-time-against-error study
measures its errors (:func:`floedem.runs.stress_error.rel_errors`). Not relative to the window's
own mean stress: in strong divergence that falls toward zero by the end of the run, and a
change of a vanishing stress is no error of the experiment. Both runs start from the same
state, so the chaos of a dense packing (two runs whose positions differ by 1e-6 relative end
up 0.1 ... 1% apart after an interval) has no time to grow: within the accuracy limit the
change stays near round-off, past it the step's own error shows at once.

The window is :data:`STEP_CHECK_WINDOW` of an averaging interval (a whole number of steps),
so the check costs three windows' worth of steps at dt (one at dt, two at dt / 2): with five
intervals per experiment, 3 x 0.2 / 5 = 12% of the experiment's steps. How the window and
:data:`STEP_CHECK_THRESHOLD` were chosen is written above them.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from typing import Optional

import numpy as np

from .stress_error import relative_to, stress_differences
from ..core.stress import role_stresses
from ..core import EXPLICIT, IMPLICIT, SCHEMES, InstabilityError, Phase, State, run_phase
from ..core.numbers import is_integer

# Length of the check's window, as a fraction of the experiment's averaging interval; chosen
# from the run-time-against-error study: docs/choices.md ("How the flags' thresholds were set").
STEP_CHECK_WINDOW: float = 0.2

# step_check_change above which an experiment is flagged (``step_check_flagged``), where it
# also chatters (:data:`STEP_CHECK_CHATTER`); set from the same study (docs/choices.md; its
# misses and false flags: docs/results.md, from results/tables/flag_quality.csv).
STEP_CHECK_THRESHOLD: float = 5.0e-3

# The chatter statistic (floedem.runs.checks.chatter_statistic) above which a change counts, for
# the explicit scheme only (a step past its limit makes contacts flip between 0 and P*; the
# implicit scheme flags on the change alone, step_flag_value): reasons in docs/choices.md.
STEP_CHECK_CHATTER: float = 1.0e-4


class StepCheckWarning(UserWarning):
    """An experiment's stresses changed by more than :data:`STEP_CHECK_THRESHOLD` at half
    its step (and, explicit, it chattered): its time step is past the accuracy limit."""


def window_phase(phase: Phase, dt: float, dt_limit: float, steps: int,
                 half: bool = False) -> Phase:
    """``phase`` as one window of ``steps`` steps of exactly ``dt`` (``2 steps`` of dt / 2
    with ``half``), without snapshots or stop."""
    duration = steps * dt
    factor = dt / dt_limit * (0.5 if half else 1.0)
    return dataclasses.replace(phase, duration=duration, interval=duration,
                               safety_factor=factor, snapshot_times=(), record_intervals=(),
                               stop=None)


def _window_values(res, orientation: str) -> dict:
    iv = res.intervals
    r = role_stresses(np.asarray(iv["stress"][-1], dtype=float), orientation)
    return dict(sigma_c=float(r["sigma_c"]), sigma_v=float(r["sigma_v"]),
                failing=float(iv["failing_fraction"][-1]),
                chatter=float(iv["chatter_fraction"][-1]),
                kinetic=float(iv["kinetic_energy"][-1]))


def _relative(a: float, b: float) -> float:
    """|a - b| / |b|, 0 where both are zero."""
    if a == b:
        return 0.0
    return abs(a - b) / abs(b) if b != 0 else math.inf


def half_step_check(state: State, phase: Phase, dt: float, dt_limit: float,
                    interval_steps: int, orientation: str = "x",
                    window: Optional[float] = None, mean_stress: Optional[float] = None) -> dict:
    """Run ``window`` (default :data:`STEP_CHECK_WINDOW`) of an interval of ``phase`` from
    ``state`` at ``dt`` and at ``dt / 2`` and compare them. ``state`` is not modified. The
    changes are relative to ``mean_stress`` (the experiment's mean stress over its yield-curve
    window; None or 0: the window's own at dt / 2).

    Returns ``step_check_change`` (the larger of ``step_check_change_mean`` and
    ``step_check_change_dev``, see the module), ``step_check_failing_change`` (relative
    change of the failing fraction), ``step_check_chatter`` and ``step_check_chatter_half``
    (the window's chatter fraction at dt and dt / 2), ``step_check_kinetic_change``
    (|KE(dt) / KE(dt/2) - 1| of the window's mean kinetic energy), ``step_check_window``,
    ``step_check_steps`` (steps at dt), ``step_check_unstable`` (1 where a window raised
    :class:`~floedem.InstabilityError`: every change is then infinite) and
    ``step_check_wall_s``."""
    window = STEP_CHECK_WINDOW if window is None else float(window)
    if not (math.isfinite(window) and 0 < window <= 1):
        raise ValueError(f"the step check's window must lie in (0, 1] of an interval, got {window!r}")
    if not (is_integer(interval_steps) and interval_steps >= 1):
        raise ValueError(f"interval_steps must be a positive integer, got {interval_steps!r}")
    if mean_stress is not None and not math.isfinite(mean_stress):
        raise ValueError(f"mean_stress must be finite, got {mean_stress!r}")
    steps = max(1, math.ceil(window * int(interval_steps) - 1e-9))
    out = dict(step_check_window=window, step_check_steps=int(steps), step_check_unstable=0)
    t0 = _time.perf_counter()
    try:
        values = []
        for half in (False, True):
            ph = window_phase(phase, dt, dt_limit, steps, half)
            _, res = run_phase(state.copy(), ph)
            if res.interval_steps != steps * (2 if half else 1):  # eq. (10) rounding
                raise RuntimeError(f"the step check's window took {res.interval_steps} steps, "
                                   f"expected {steps * (2 if half else 1)}")
            values.append(_window_values(res, orientation))
        a, b = values  # the half step is the reference
        scale = mean_stress or 0.5 * (b["sigma_c"] + b["sigma_v"])
        mean, dev = (float(relative_to(d, scale)) for d in
                     stress_differences(a["sigma_c"], a["sigma_v"], b["sigma_c"], b["sigma_v"]))
        out.update(step_check_change=max(mean, dev), step_check_change_mean=mean,
                   step_check_change_dev=dev,
                   step_check_failing_change=_relative(a["failing"], b["failing"]),
                   step_check_chatter=a["chatter"], step_check_chatter_half=b["chatter"],
                   step_check_kinetic_change=_relative(a["kinetic"], b["kinetic"]))
    except InstabilityError:
        out.update({k: math.inf for k in (
            "step_check_change", "step_check_change_mean", "step_check_change_dev",
            "step_check_failing_change", "step_check_chatter", "step_check_chatter_half",
            "step_check_kinetic_change")}, step_check_unstable=1)
    out["step_check_wall_s"] = _time.perf_counter() - t0
    return out


def step_flag_value(change, chatter, scheme: str = EXPLICIT, chatter_min: Optional[float] = None):
    """The half-step change as the scheme's rule judges it (elementwise on arrays): the flag
    is this value above :data:`STEP_CHECK_THRESHOLD`.

    Explicit scheme: the change where the chatter statistic exceeds ``chatter_min`` (default
    :data:`STEP_CHECK_CHATTER`), 0 elsewhere. Implicit scheme: the change alone (its normal
    force is stable at any step, so chatter says nothing there; see
    :data:`STEP_CHECK_CHATTER`)."""
    if scheme not in SCHEMES:
        raise ValueError(f"scheme must be 'explicit' or 'implicit', got {scheme!r}")
    change = np.asarray(change, dtype=float)
    if scheme == IMPLICIT:
        return change
    chatter_min = STEP_CHECK_CHATTER if chatter_min is None else float(chatter_min)
    return np.where(np.asarray(chatter, dtype=float) > chatter_min, change, 0.0)


def check_step(change: float, chatter: float, threshold: Optional[float] = None,
               chatter_min: Optional[float] = None, scheme: str = EXPLICIT) -> bool:
    """True if the half-step check flags an experiment (:func:`step_flag_value` above
    ``threshold``, default :data:`STEP_CHECK_THRESHOLD`): for the explicit scheme, a
    ``step_check_change`` above it in an experiment whose chatter statistic exceeds
    ``chatter_min`` (default :data:`STEP_CHECK_CHATTER`); for the implicit scheme a
    ``step_check_change`` above it, whatever the chatter."""
    threshold = STEP_CHECK_THRESHOLD if threshold is None else float(threshold)
    return bool(step_flag_value(change, chatter, scheme, chatter_min) > threshold)


def step_check_message(attrs: dict, threshold: Optional[float] = None) -> str:
    """The warning of a flagged experiment, naming its settings and its change."""
    threshold = STEP_CHECK_THRESHOLD if threshold is None else threshold
    a = attrs
    return (f"STEP CHECK: experiment kv = {a.get('kv')}, e_c = {a.get('e_c')}, e_v = {a.get('e_v')}, "
            f"mu = {a.get('mu')}, N = {a.get('n_disks')}, safety factor {a.get('safety_factor')}: "
            f"at half the time step the stresses change by {a.get('step_check_change'):.3g} of "
            f"the mean stress, more than the threshold {threshold:.3g} "
            f"(floedem.runs.step_check.STEP_CHECK_THRESHOLD)"
            + ("" if a.get("scheme") == IMPLICIT else ", and its contacts chatter "
               "(floedem.runs.step_check.STEP_CHECK_CHATTER)")
            + f". The time step is past the accuracy "
            f"limit: the results are finite but wrong. Lower the safety factor "
            f"(results/tables/stability.csv).")
