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

# Length of the check's window, as a fraction of the experiment's averaging interval.
#
# How it was chosen: the run-time-against-error study (config/config.yaml convergence:, 212
# settings judged: N = 1000, 2000, 4000, mu = 0.5, kv = 25, 100, 2000, isotropic, uniaxial,
# pure shear and divergence at e_v / e_c = -2.5, safety factors 0.02 ... 2 with bisections)
# ran the check at windows of 1, 0.5, 0.2 and 0.1 of an interval on every run
# (results/tables/flag_quality.csv). At safety factors up to 0.2 a window of 0.2 changes the
# stresses by 1.2e-6 (median; at most 1.8e-5), a whole interval by 2.4e-6 (at most 2.6e-4:
# the chaos grows); past the accuracy limit they change by 1e-2 ... 0.1 (10% to 90% of the
# runs), within a factor of about 2 of the run's error against the converged reference. With
# no run past 1% error missed (``above_stable_limit`` included), the windows 0.2 and 0.5
# flag 10 of the 111 runs under 0.5% error, 1 flags 11 and 0.1 flags 13; 0.2 costs 3 x 0.2 /
# 5 = 12% of the steps of a five-interval experiment (kv = 25 and 100) and 4% of a
# fifteen-interval one (kv = 2000).
STEP_CHECK_WINDOW: float = 0.2

# step_check_change above which an experiment is flagged (``step_check_flagged``), where it
# also chatters (:data:`STEP_CHECK_CHATTER`).
#
# How it was set: from the same study. Of the runs past 1% error, those at a safety factor
# up to 1 (above it ``above_stable_limit`` flags them) changed by at least 7.0e-3 (kv = 100,
# pure shear, safety factor 0.381, 1.3% error); the threshold sits under that with a margin.
# An error from the time step builds up over the run, and far past the limit the end state
# can be insensitive to the step: at kv = 2000 in isotropic convergence and safety factors of
# 1.5 and 2 the change is 3e-3 and 2e-4 at errors of 1.7% and 1.5%; there
# ``above_stable_limit`` is the flag. No threshold separates every run under 0.5% error: the
# errors carry the chaos of a dense packing (at kv = 100 in pure shear, runs at safety
# factors 0.05 ... 0.2 differ from the reference by 0.3% with changes of 1e-5), and past the
# onset they cancel by coincidence at some settings (kv = 25, pure shear, safety factor 1: a
# change of 1.4% at an error of 0.14%). With this threshold the study's flag
# (``step_check_flagged`` or ``above_stable_limit``) misses none of the 69 runs past 1% and
# flags 13 of the 111 under 0.5%, each with a failing fraction off by 4% or more (the chatter
# flag misses 2 and flags 29). Measured by ``snakemake -j2 benchmarks``:
# results/tables/flag_quality.csv and results/tables/stability.csv (columns flag_*).
STEP_CHECK_THRESHOLD: float = 5.0e-3

# The chatter statistic (floedem.runs.checks.chatter_statistic) above which a change counts:
# a step past its limit makes contacts flip between 0 and P*. How it was set: every run of
# the study past 1% error at a safety factor up to 1 chatters at 1.4e-4 or more, so the
# condition changes none of the counts above; it keeps the flag off the programme's own runs
# at the defaults whose end state changes without chatter. In divergence at e_v = -0.05 ...
# -0.1 (kv = 2000, safety factor 0.3, N = 1000, seeds 2 and 3) three of the 66 kv = 2000 runs
# change by 0.6 ... 2% of their mean stress at chatter 7.2e-5 or less, with errors of their
# yield-curve points of 0.2 ... 0.6% against a run at 0.05; two of the quick programme's
# (N = 200) change by just over 5e-3 without chatter. The price, measured at e_v / e_c = -5
# (left out of the study: the sample loses nearly all its stress, to 0.1% and 0.06% of pure
# shear's at kv = 25 and 100, 5% at kv = 2000): at kv = 2000 and a safety factor of 0.4 a
# change of 1.1 at chatter 1.2e-5 and an error of 4.6% is not flagged; at 0.3 (error 1.3%)
# the end state carries no stress and no check sees anything.
#
# The implicit scheme has no chatter condition (step_flag_value): its normal force is stable
# at any step, and at its steps (25 us) a contact can open and close in one step, so chatter
# is no sign of its limit. How its rule was chosen: the study's implicit cases (config
# convergence.implicit: kv = 25, 100, 2000, the four ratios, safety factors 0.2 ... 1.5 of
# floedem.implicit_time_step, 3 and 5 sweeps at omega 1 and up to 200 at omega 1.4; 216 runs,
# 32 past 1% error, 153 under 0.5%, against the explicit references). The change alone
# (with above_stable_limit) misses 2 and flags 5 (3.3%); the explicit rule, with the
# chatter condition, misses 20 (20 of the 26 runs past 1% at kv = 25 and 100 chatter under
# 1e-4); slip reversals (floedem.runs.checks.SLIP_THRESHOLD) miss the same 2 and flag
# 32 (21%), since runs at 0.7 and 1 reverse slip at 1e-3 ... 3e-2 with errors under 0.5%; the
# change or the slip reversals flag the same 32. Up to a safety factor of 0.7 the quiet runs
# change by at most 4.4e-3 (kv = 2000, divergence, 3 sweeps, 0.2). The 5 false flags are
# at 1 and 1.5, where the slip reversals (0.15 to 0.23) and the failing fraction (off by 2 to
# 18%) say the run is past the limit and the stress error is small by coincidence; the 2
# misses are kv = 100 in divergence at 0.2 (errors 1.7% and 2.0%, changes 2e-6 and 3e-5),
# the chaos of that case: the explicit run from positions scaled by 1 + 1e-6 differs from
# its twin by 1.1%, no step indicator can see it. Measured by `snakemake -j2 benchmarks`:
# results/tables/flag_quality.csv (scheme implicit).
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
                               safety_factor=factor, snapshot_times=(), stop=None)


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
