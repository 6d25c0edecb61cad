"""How well each flag separates the study's runs past the tolerance from those under
:data:`~floedem.studies.convergence.QUIET`, against its threshold
(results/tables/flag_quality.csv).

Past the accuracy limit the normal force of many contacts flips between 0 and P* from one
step to the next (``chatter_fraction``, :func:`floedem.runs.checks.check_chatter`); the half-step
check (:mod:`floedem.runs.step_check`) measures the stress change at half the step directly and
sets ``step_check_flagged``. :func:`flag_quality` measures both, together with the other
candidates measured on every run: the half-step check at several windows, its
failing-fraction and kinetic-energy changes, the safety factor. The stresses are not the only
casualty: past the onset the failing fraction drifts first and furthest, which is why the
recommended safety factors (:func:`floedem.studies.stability.recommend`) stay below the
onset, not just under 1% stress error.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..core import EXPLICIT
from ..runs.checks import CHATTER_THRESHOLD, SLIP_THRESHOLD
from ..runs.step_check import STEP_CHECK_CHATTER, STEP_CHECK_THRESHOLD, step_flag_value
from ..data.variables import STUDY_WINDOW
from .convergence import QUIET, SCHEMES, TOLERANCE, VARIANTS, runs_frame, variant

# The runs a flag is judged on: every setting of the study, not its repeats (a margin run
# agrees with its sweep run to round-off; a perturbed run measures a floor).
JUDGED_KINDS = ("sweep", "bisection")


def judged_runs(ds: xr.Dataset, scheme: Optional[str] = None) -> pd.DataFrame:
    """The runs of the study that a flag is judged on (:data:`JUDGED_KINDS`; only those of
    ``scheme``, one of :data:`floedem.studies.convergence.VARIANTS`, where given), with the half-step check at every candidate window as columns
    ``<name>_w<window>`` and the experiments' flag as one value, ``flag_value``
    (:func:`flag_values`)."""
    df = runs_frame(ds)
    if "window" in ds.coords:
        for name in STUDY_WINDOW:
            if name in ds:
                for k, w in enumerate(ds["window"].values):
                    df[f"{name}_w{float(w):g}"] = ds[name].values[:, k]
    df["flag_value"] = flag_values(df)
    # the explicit rule applied to every run: what the implicit scheme's rule replaces
    df["chattering_change"] = step_flag_value(df["step_check_change"].values, df["chatter"].values)
    df["variant"] = [variant(s, t) for s, t in zip(df["scheme"], df["solver_tangential"])]
    judged = df["kind"].isin(JUDGED_KINDS) & (True if scheme is None else df["variant"] == scheme)
    return df[judged].reset_index(drop=True)


def flag_values(df: pd.DataFrame) -> np.ndarray:
    """The experiments' flag (floedem.runs.flags.is_flagged) of each run as one value, flagged
    above :data:`STEP_CHECK_THRESHOLD`: the half-step change as its scheme's rule judges it
    (:func:`floedem.runs.step_check.step_flag_value`), infinite above the stable limit (safety
    factor above 1). Every run of the study has the half-step check, so neither the chatter
    nor the slip flag counts (:func:`floedem.runs.flags.is_flagged`). The stable limit is the
    run's own ``above_stable_limit``: the tangentially implicit variant has none."""
    out = np.zeros(len(df))
    for scheme in SCHEMES:
        at = df["scheme"].values == scheme
        out[at] = step_flag_value(df["step_check_change"].values[at], df["chatter"].values[at],
                                  scheme)
    return np.where(df["above_stable_limit"].values.astype(bool), math.inf, out)


def indicators(ds: xr.Dataset, scheme: Optional[str] = None) -> dict:
    """Candidate indicators of a step past its accuracy limit, each a column of
    :func:`judged_runs` flagged where it exceeds a threshold: ``chatter`` (the statistic of
    :func:`check_chatter`), ``step_check`` (the experiment's own half-step check,
    ``step_check_change``), the half-step check's stress change (``step_change``), failing
    fraction change (``failing_change``) and kinetic-energy change (``kinetic_change``) at
    each candidate window (``_w<window>``, of an interval), and the ``safety_factor`` itself
    (the step against the oscillator limit of eq. 10), and for the implicit scheme ``slip``
    (its slip statistic, :func:`floedem.runs.checks.slip_statistic`) and the explicit scheme's
    rule applied to it (``chattering_step_check``). Returns name -> (column, description)."""
    out = {"chatter": ("chatter", "largest chatter fraction after the first interval"),
           "step_check": ("step_check_change", "half-step check (the experiment's own window)"),
           "chattering_step_check": ("chattering_change", "half-step check where the run "
                                     "chatters (the explicit scheme's rule)"),
           "slip": ("slip", "largest slip-reversal fraction after the first interval "
                            "(implicit scheme)")}
    if "window" in ds.coords:
        for w in ds["window"].values:
            w = float(w)
            out[f"step_change_w{w:g}"] = (f"window_change_w{w:g}",
                                          f"stress change at half the step, window {w:g}")
            out[f"failing_change_w{w:g}"] = (f"window_failing_change_w{w:g}",
                                             f"failing-fraction change at half the step, window {w:g}")
            out[f"kinetic_change_w{w:g}"] = (f"window_kinetic_change_w{w:g}",
                                             f"kinetic-energy change at half the step, window {w:g}")
    if scheme == EXPLICIT:  # no slip count, and the rule is its own ("flagged")
        del out["slip"], out["chattering_step_check"]
    out["safety_factor"] = ("safety_factor", "safety factor (step over the limit of eq. 10)")
    out["flagged"] = ("flag_value", "the experiments' flag (floedem.runs.flags.is_flagged): the "
                                    "half-step check by its scheme's rule, a safety factor above "
                                    "1 (above_stable_limit) or, implicit, slip_flagged")
    return out


# A failing fraction off by more than this (relative, failing_error) is wrong in the
# programme's failing-fraction figure and yield curves, whatever the stresses
FAILING_OFF = 0.1


def separation(error, value, threshold: float, tolerance: float = TOLERANCE,
               quiet: float = QUIET, twin=None, failing=None) -> dict:
    """How a flag ``value > threshold`` separates runs by their ``error``: ``missed`` among
    the ``n_high`` runs with an error above ``tolerance`` (must be none), ``false_flags``
    among the ``n_quiet`` runs with an error under ``quiet``. A NaN value (no measurement)
    counts as not flagged. ``missed_within_chaos``: the misses whose own twin (``twin``, the
    run's ``twin_difference``; NaN: none) differs from them by more than ``quiet``: at that
    chaos floor the run's error past the tolerance is round-off's, no flag's to catch (the
    goal: ``missed`` equal to it). ``false_flags_failing_off``: the false flags on runs whose
    failing fraction (``failing``, their ``failing_error``) is off by more than
    :data:`FAILING_OFF`: quiet in their stresses, wrong in another product."""
    err = np.asarray(error, dtype=float)
    v = np.asarray(value, dtype=float)
    flagged = np.where(np.isnan(v), False, v > threshold)
    high, calm = err > tolerance, err < quiet
    chaos = np.zeros(err.shape, bool) if twin is None else \
        np.nan_to_num(np.asarray(twin, dtype=float), nan=0.0) > quiet
    return dict(threshold=float(threshold), missed=int(np.sum(high & ~flagged)),
                missed_within_chaos=int(np.sum(high & ~flagged & chaos)),
                false_flags=int(np.sum(calm & flagged)),
                false_flags_failing_off=int(np.sum(calm & flagged & (
                    np.zeros(err.shape, bool) if failing is None
                    else np.nan_to_num(np.asarray(failing, dtype=float)) > FAILING_OFF))),
                n_high=int(np.sum(high)), n_quiet=int(np.sum(calm)))


def in_domain(df: pd.DataFrame, domains: Sequence) -> np.ndarray:
    """The runs of ``df`` (:func:`judged_runs`) at a setting the programme runs: a scheme
    variant, a kv, the solver's sweeps where the entry names them, and a strain-rate ratio
    within the range of an entry of ``domains`` (floedem.workflow.convergence.flag_domains:
    {scheme, kv, max_sweeps, ratios: [lo, hi]}). Every safety factor: a flag must hold at the
    steps a user may choose."""
    out = np.zeros(len(df), bool)
    for d in domains:
        lo, hi = (float(r) for r in d["ratios"])
        sweeps = (df["solver_max_sweeps"].values == int(d["max_sweeps"])) \
            if "max_sweeps" in d else True
        out |= ((df["variant"].values == d["scheme"]) & np.isclose(df["kv"].values, d["kv"])
                & sweeps & (df["ratio"].values >= lo - 1e-9) & (df["ratio"].values <= hi + 1e-9))
    return out


# thresholds of the flag-quality curves: 8 per decade, and each flag's own
FLAG_QUALITY_THRESHOLDS = np.logspace(-8, 1, 73)


def own_thresholds() -> dict:
    """The thresholds the experiments apply: indicator -> threshold."""
    return {"chatter": CHATTER_THRESHOLD, "step_check": STEP_CHECK_THRESHOLD,
            "chattering_step_check": STEP_CHECK_THRESHOLD, "slip": SLIP_THRESHOLD,
            "safety_factor": 1.0, "flagged": STEP_CHECK_THRESHOLD}


FLAG_QUALITY_COLUMNS = ["indicator", "threshold", "missed", "missed_within_chaos",
                        "false_flags", "false_flags_failing_off", "n_high", "n_quiet", "own",
                        "scheme", "domain"]
DOMAINS = ("study", "programme")


def flag_quality(ds: xr.Dataset, thresholds: Optional[Sequence[float]] = None,
                 domains: Sequence = ()) -> pd.DataFrame:
    """results/tables/flag_quality.csv: per scheme of the study (``scheme``, one of
    :data:`floedem.studies.convergence.VARIANTS`: the tangentially implicit variant apart), for every
    candidate indicator (:func:`indicators`) and threshold, the misses among the judged runs
    past the tolerance (and those of them within their chaos floor) and the false flags among
    those under :data:`QUIET` (:func:`separation`, on ``rel_error``: the mean and deviatoric
    errors, both relative to the reference's mean stress). ``domain``: ``study`` (every
    judged run of the scheme) and, for a scheme the programme runs, ``programme`` (the runs at
    the kv and the range of ratios it runs the scheme at, :func:`in_domain` of ``domains``).
    ``own`` marks the thresholds the experiments apply (:func:`own_thresholds`)."""
    runs = judged_runs(ds)
    grid = np.asarray(FLAG_QUALITY_THRESHOLDS if thresholds is None else thresholds, dtype=float)
    rows = []
    for scheme in (s for s in VARIANTS if (runs["variant"] == s).any()):
        own = own_thresholds()
        every = runs[runs["variant"] == scheme]
        parts = {"study": every, "programme": every[in_domain(every, domains)]}
        for domain in (d for d in DOMAINS if d == "study" or any(e["scheme"] == scheme
                                                                 for e in domains)):
            df = parts[domain]
            for name, (column, _) in indicators(ds, scheme).items():
                ts = sorted(set(grid.tolist()) | ({own[name]} if name in own else set()))
                for t in ts:
                    rows.append(dict(indicator=name, **separation(
                        df["rel_error"].values, df[column].values, t,
                        twin=df["twin_difference"].values, failing=df["failing_error"].values),
                        own=int(name in own and t == own[name]),
                        scheme=scheme, domain=domain))
    return pd.DataFrame(rows, columns=FLAG_QUALITY_COLUMNS)


def flag_summary(ds: xr.Dataset, name: str, column: str, threshold: float,
                 scheme: str = EXPLICIT) -> dict:
    """One flag on the judged runs, as columns ``<name>_*`` of the stability table: the
    threshold, the misses and false flags (:func:`separation`), the false flags under
    :data:`QUIET` among the runs below their case's accuracy limit (the bisected crossing of
    the tolerance) alone (``false_flags_below_limit``), the largest value among the quiet
    runs and the smallest among the runs past the tolerance (a gap where the first is the
    smaller), the largest error of an unflagged run, and the smallest relative error of the
    failing fraction among the false flags (``false_flags_failing_min``: above a few percent,
    every false flag is past the onset, where the failing fraction is wrong). On the runs of
    ``scheme``."""
    df = judged_runs(ds, scheme)
    err, v = df["rel_error"].values, df[column].values
    upper = df["case_accuracy_limit_upper"].values
    below = ~(np.isfinite(upper) & (df["safety_factor"].values >= upper * (1 - 1e-12)))
    sep = separation(err, v, threshold)
    calm, high = err < QUIET, err > TOLERANCE
    flagged = np.where(np.isnan(v), False, v > threshold)
    out = dict(threshold=threshold, missed=sep["missed"], false_flags=sep["false_flags"],
               n_high=sep["n_high"], n_quiet=sep["n_quiet"],
               false_flags_below_limit=int(np.sum(calm & below & flagged)),
               quiet_max=float(np.nanmax(v[calm])) if calm.any() else math.nan,
               high_min=float(np.nanmin(v[high])) if high.any() else math.nan,
               unflagged_max_error=float(np.max(err[~flagged])) if (~flagged).any() else math.nan,
               # the false flags are past the onset when their failing fraction is off
               false_flags_failing_min=(float(np.min(df["failing_error"].values[calm & flagged]))
                                        if (calm & flagged).any() else math.nan))
    out["gap"] = int(out["quiet_max"] < out["high_min"])
    return {f"{name}_{k}": val for k, val in out.items()}


def chatter_separation(ds: xr.Dataset, threshold: Optional[float] = None) -> dict:
    """:func:`flag_summary` of the chatter flag (default :data:`CHATTER_THRESHOLD`)."""
    return flag_summary(ds, "chatter", "chatter", CHATTER_THRESHOLD if threshold is None else threshold)
