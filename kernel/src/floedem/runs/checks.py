"""The flags of a time step past its limit: chatter (explicit scheme) and slip reversals
(implicit scheme).

Past the accuracy limit the normal force of many contacts flips between 0 and P* from one
step to the next; the kernel counts those flips per contact and step (``chatter_fraction``),
and an experiment whose chatter exceeds :data:`CHATTER_THRESHOLD` gets ``chatter_flagged``
(:func:`check_chatter`, a :class:`ChatterWarning`). Past the implicit scheme's limit its
explicit tangential spring flips the friction force between the two Coulomb caps
(``slip_reversal_fraction``); above :data:`SLIP_THRESHOLD` an experiment gets
``slip_flagged`` (:func:`check_slip`, a :class:`SlipWarning`). The half-step check
(:mod:`floedem.runs.step_check`) is the experiments' flag; how each separates the runs of the
run-time-against-error study is :mod:`floedem.studies.flag_quality`. Which flag marks an
experiment is :func:`floedem.runs.flags.is_flagged`.

This module imports neither the experiment nor the studies: both import it.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import xarray as xr

# Chatter statistic of one experiment above which its results are not trusted: the largest
# chatter_fraction (normal-force flips 0 <-> P* per contact and step) of the averaging
# intervals after the first. Set from the run-time-against-error study: docs/choices.md
# ("How the flags' thresholds were set"); what it catches: docs/results.md (flag_quality.csv).
CHATTER_THRESHOLD: float = 3.0e-4


# Slip reversals of one implicit experiment above which its step is past the implicit
# scheme's limit: the largest slip_reversal_fraction (tangential forces that jumped from one
# Coulomb cap to the opposite one, per contact and step) of the intervals after the first.
# How it was set: docs/choices.md ("How the flags' thresholds were set").
SLIP_THRESHOLD: float = 1.0e-3


class ChatterWarning(UserWarning):
    """An experiment chattered above :data:`CHATTER_THRESHOLD`: its stresses are suspect."""


class ChatterError(RuntimeError):
    """Raised by :func:`check_chatter` with ``strict=True`` for a flagged experiment."""


def chatter_statistic(ds: xr.Dataset) -> float:
    """The largest ``chatter_fraction`` of the intervals after the first (all of them if there
    is only one): the intervals whose average is the yield-curve point."""
    c = np.asarray(ds["chatter_fraction"].values, dtype=float)
    return float(np.max(c[1:] if c.size > 1 else c))


def chatter_message(ds: xr.Dataset, value: Optional[float] = None,
                    threshold: Optional[float] = None) -> str:
    """The warning of a flagged experiment, naming its settings and its chatter."""
    value = chatter_statistic(ds) if value is None else value
    threshold = CHATTER_THRESHOLD if threshold is None else threshold
    a = ds.attrs
    return (f"CHATTER: experiment kv = {a.get('kv')}, e_c = {a.get('e_c')}, e_v = {a.get('e_v')}, "
            f"mu = {a.get('mu')}, N = {a.get('n_disks')}, safety factor {a.get('safety_factor')}: "
            f"chatter fraction {value:.3g} exceeds the threshold {threshold:.3g} "
            f"(floedem.runs.checks.CHATTER_THRESHOLD). The time step is past the onset of the "
            f"instability: the results are finite but the failing fraction, and often the "
            f"stresses (by more than 1%), are wrong. Lower the safety factor "
            f"(results/tables/stability.csv).")


def check_chatter(ds: xr.Dataset, threshold: Optional[float] = None,
                  strict: bool = False) -> bool:
    """True if the experiment ``ds`` chattered above ``threshold`` (default
    :data:`CHATTER_THRESHOLD`), False otherwise; with ``strict`` a flagged experiment raises
    :class:`ChatterError` instead of returning True."""
    threshold = CHATTER_THRESHOLD if threshold is None else float(threshold)
    value = chatter_statistic(ds)
    flagged = value > threshold
    if flagged and strict:
        raise ChatterError(chatter_message(ds, value, threshold))
    return bool(flagged)


class SlipWarning(UserWarning):
    """An implicit experiment's slip reversals exceeded :data:`SLIP_THRESHOLD`: its step is
    past the tangential spring's limit."""


def slip_statistic(ds: xr.Dataset) -> float:
    """The largest ``slip_reversal_fraction`` of the intervals after the first (all of them if
    there is only one); 0 for an explicit experiment, which does not count slip reversals."""
    if "slip_reversal_fraction" not in ds:
        return 0.0
    c = np.asarray(ds["slip_reversal_fraction"].values, dtype=float)
    return float(np.max(c[1:] if c.size > 1 else c))


def check_slip(ds: xr.Dataset, threshold: Optional[float] = None) -> bool:
    """True if the implicit experiment ``ds`` reversed slip above ``threshold`` (default
    :data:`SLIP_THRESHOLD`)."""
    threshold = SLIP_THRESHOLD if threshold is None else float(threshold)
    return bool(slip_statistic(ds) > threshold)


def slip_message(ds: xr.Dataset) -> str:
    a = ds.attrs
    return (f"SLIP REVERSAL: implicit experiment kv = {a.get('kv')}, e_c = {a.get('e_c')}, "
            f"e_v = {a.get('e_v')}, mu = {a.get('mu')}, N = {a.get('n_disks')}, safety factor "
            f"{a.get('safety_factor')}: slip reversal fraction {slip_statistic(ds):.3g} exceeds "
            f"the threshold {SLIP_THRESHOLD:.3g} (floedem.runs.checks.SLIP_THRESHOLD). The step "
            f"is past the stability limit of the tangential spring: the Coulomb cap keeps the "
            f"results finite but they are wrong. Lower the safety factor.")
