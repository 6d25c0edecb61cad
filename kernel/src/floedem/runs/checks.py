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
# intervals after the first (the intervals of the yield-curve point).
#
# How it was set: from the run-time-against-error study (config/config.yaml convergence:
# N = 1000, 2000, 4000, mu = 0.5, kv = 25, 100, 2000, isotropic, uniaxial and pure shear,
# safety factors 0.02 ... 2 with bisections; results/tables/runtime_vs_error.csv). Up to a
# safety factor of 0.3 the chatter stays at start-up noise (mostly 1e-8 ... 3e-5, at most
# 3e-4); past the onset of the instability (0.35 ... 0.5 by kv and ratio) it rises through
# 1e-4 ... 1e-3 to 0.4. Runs whose stress error above 1% came from the time step had a
# chatter of at least about 4e-4 (kv = 2000, pure shear, safety factor 0.4); the threshold
# sits just under that, and flags all of them.
#
# Not flagged, and no chatter statistic could: differences of a single experiment at the level
# of its sensitivity floor (floedem.studies.convergence; at kv = 100 in pure shear
# neighbouring safety factors of 0.2 ... 0.3 differ by 0.1 ... 1% without any chatter). Nor
# can a threshold leave every run under 0.5% stress error unflagged: how much a chattering
# contact moves the stresses depends on kv and the strain-rate ratio (at kv = 100 in isotropic
# convergence the stresses stay within 0.4% at a safety factor of 2 and a chatter of 0.2,
# while at kv = 2000 in pure shear a chatter of 5e-4 costs 1.5%). The runs flagged under 0.5%
# stress error are all past the onset, with the failing fraction (docs/model.md, section 4;
# reported per interval) off by 2% to 80% (nearly all by more than 3%): flagging them is
# right. ``rule stability`` re-checks the threshold against every new study
# (results/tables/stability.csv, columns chatter_*).
#
# With the errors of the mean stress and of sigma1' relative to the mean stress, and the
# divergent ratio e_v / e_c = -2.5 in the study, this threshold misses 2 of the 69 runs past 1%
# error and flags 29 of the 111 under 0.5% (results/tables/flag_quality.csv). The experiments'
# flag (``flagged``) is now the half-step check (floedem.runs.step_check), which misses none and
# flags 13; ``chatter_flagged`` stays as the sign that the failing fraction is wrong.
CHATTER_THRESHOLD: float = 3.0e-4


# Slip reversals of one implicit experiment above which its step is past the implicit
# scheme's limit: the largest slip_reversal_fraction (tangential forces that jumped from one
# Coulomb cap to the opposite one, per contact and step) of the intervals after the first.
#
# The implicit scheme is stable in the normal direction whatever the step; its explicit
# tangential spring is not, and past its limit the Coulomb cap hides the failure (the
# spring's period-2 mode grows until the cap holds it, then flips the force between +mu F_n
# and -mu F_n each step). How it was set (one N = 1000 sample, mu = 0.5, isotropic
# convergence and pure shear, solver tolerance 1e-3 P*; kv = 2000 for 0.03 s and kv = 100 for
# 0.1 s): the sample's all-sticking contact network has its tangential limit at 0.656 times
# implicit_time_step (largest eigenvalue of J_t M^-1 J_t^T); at safety factors 0.5 and 0.6
# the statistic stays at 2e-6 ... 3e-4 (real slip reversals, most in shear), from 0.7 it
# grows: 6e-5 ... 7e-4 at 0.7, 6e-4 ... 2.3e-2 at 0.8, 2e-2 ... 0.21 at 1.0 (where the stress
# error reaches 1% of the mean stress and the failing fraction is off by 5%). The threshold
# flags every run from 0.8 on (there the failing fraction is off by 3% at kv = 100 in
# isotropic convergence) but kv = 100 in pure shear at 0.8 (6e-4, failing fraction off by
# 0.9%).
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
