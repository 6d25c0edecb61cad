"""Run time against error, and where the explicit scheme breaks (SPEC 6 and 10).

The study (``snakemake -j2 benchmarks``) runs one *case* per job: one kv, one strain-rate
ratio e_v / e_c and one N, from one relaxed sample. A case sweeps the time-step safety factor
one setting at a time, everything else fixed; the reference is the case's smallest safety
factor. The errors of a run are those of the mean stress p = (sigma_c + sigma_v) / 2 and of
the deviatoric stress s = sigma1' = (sigma_c - sigma_v) / 2, both relative to the reference's
mean stress (:func:`rel_errors`):

    rel_error_mean = |p - p_ref| / |p_ref|,   rel_error_dev = |s - s_ref| / |p_ref|,
    rel_error = max(rel_error_mean, rel_error_dev)   (the error the tolerance applies to),

on the yield-curve point (the mean of the interval averages after the first, docs/model.md).
Relative to p_ref because sigma1' is near zero in isotropic convergence, and because the
larger principal stress (the scale of an earlier version) is about three times sigma1' in
pure shear. In divergence the mean stress falls over the run; p_ref is the reference's mean
stress over the same window as the compared stresses (the yield-curve point's window for
``rel_error``, the last interval for ``rel_error_last``), never a value from another time.
How far
the reference itself is from converged is estimated twice: by Richardson extrapolation from
the two smallest safety factors (first order assumed, and with the order observed from the
three smallest where the differences resolve it), and by two floors: the same run repeated
from positions scaled by 1 + p, with p = 1e-12 (round-off: the *chaos floor*) and p = 1e-6
(a displacement of about 2e-5 diameters: the *sensitivity floor*). A dense packing amplifies
such a perturbation by 10 ... 1e4 (the contact network rearranges a little differently), so
any change of the time step moves the stresses of one experiment by about the sensitivity
floor, whatever its accuracy; differences at that level are noise, which averages out over
samples and orientations.

In the case of the sweep's N the case also bisects the accuracy limit (the largest safety
factor whose error stays under the tolerance, with every smaller one on the grid under it
too), varies the neighbour margin (cost only: the stresses must agree to round-off) and
measures the chaos floor. The other N sweep a shorter grid against their own finest run.

Stability (:func:`blowup_limit`): the viscous-plastic force is capped at P* and never pulls,
so past its limit the scheme fails silently (bounded, plausible, wrong). The elastic law with
the oscillator of eq. (10) itself (kn = ks, cn = kv) has no cap: there the limit is found by
bisection three times: on the kernel's :class:`~floedem.InstabilityError` (its energy balance,
kernel/cpp/Energy.h, or a disk jumping half its radius), on the half-radius check alone (the
kernel's only check before the energy balance), and on the growth of the kinetic energy,
which the unilateral contacts also keep bounded for a while.

Flags. Past the accuracy limit the normal force of many contacts flips between 0 and P* from
one step to the next; the kernel counts those flips per contact and step
(``chatter_fraction``), and an experiment whose chatter exceeds :data:`CHATTER_THRESHOLD` gets
``chatter_flagged`` (:func:`check_chatter`, a :class:`ChatterWarning`). The half-step check
(:mod:`floedem.step_check`) measures the stress change at half the step directly and sets
``step_check_flagged``. How well each separates the study's runs past the tolerance from
those under :data:`QUIET`, against its threshold, is :func:`flag_quality`
(results/tables/flag_quality.csv, together with the other candidates measured on every run:
the half-step check at several windows, its failing-fraction and kinetic-energy changes, the
safety factor). The stresses are not the only casualty: past the onset the failing fraction
drifts first and furthest, which is why the recommended safety factors (:func:`recommend`)
stay below the onset, not just under 1% stress error.

Wall times are the kernel's own (``wall_time_s`` of each experiment) on whatever machine ran
the study; ``steps`` is the machine-independent cost.

The study runs past the limits on purpose: its flagged runs (:mod:`floedem.flags`) are kept
and marked (``flagged`` in both tables, a marker in the figure), never refused.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
import warnings
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from . import _kernel, io
from .kernel import ENERGY_TOLERANCE, InstabilityError, Phase, State, run_phase, time_step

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
# Not flagged, and no chatter statistic could: differences of a single experiment at the
# level of its sensitivity floor (see above; at kv = 100 in pure shear neighbouring safety
# factors of 0.2 ... 0.3 differ by 0.1 ... 1% without any chatter). Nor can a threshold leave
# every run under 0.5% stress error unflagged: how much a chattering contact moves the
# stresses depends on kv and the strain-rate ratio (at kv = 100 in isotropic convergence the
# stresses stay within 0.4% at a safety factor of 2 and a chatter of 0.2, while at kv = 2000
# in pure shear a chatter of 5e-4 costs 1.5%). The runs flagged under 0.5% stress error are
# all past the onset, with the failing fraction (SPEC 10, reported per interval) off by 2%
# to 80% (nearly all by more than 3%): flagging them is right. ``rule stability`` re-checks
# the threshold against every new study (results/tables/stability.csv, columns chatter_*).
#
# With the errors of the mean stress and of sigma1' relative to the mean stress, and the
# divergent ratio e_v / e_c = -2.5 in the study, this threshold misses 2 of the 69 runs past 1%
# error and flags 29 of the 111 under 0.5% (results/tables/flag_quality.csv). The experiments'
# flag (``flagged``) is now the half-step check (floedem.step_check), which misses none and
# flags 13; ``chatter_flagged`` stays as the sign that the failing fraction is wrong.
CHATTER_THRESHOLD: float = 3.0e-4

# A recommended safety factor keeps its chatter this many times under the threshold, so that
# other samples and orientations at the same setting do not reach it.
RECOMMEND_MARGIN = 10.0

TOLERANCE = 0.01          # the accuracy the defaults must meet (1%)
QUIET = 0.005             # errors under this must never be flagged (0.5%)
ROUNDOFF = 1e-9           # relative stress difference that counts as "agrees to round-off"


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
            f"(floedem.convergence.CHATTER_THRESHOLD). The time step is past the onset of the "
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
            f"the threshold {SLIP_THRESHOLD:.3g} (floedem.convergence.SLIP_THRESHOLD). The step "
            f"is past the stability limit of the tangential spring: the Coulomb cap keeps the "
            f"results finite but they are wrong. Lower the safety factor.")


# --------------------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------------------


def stress_differences(sigma_c, sigma_v, ref_c, ref_v) -> tuple:
    """``(|p - p_ref|, |s - s_ref|)``: the differences of the mean stress
    p = (sigma_c + sigma_v) / 2 and of the deviatoric stress s = sigma1' = (sigma_c - sigma_v) / 2."""
    c, v = np.asarray(sigma_c, dtype=float), np.asarray(sigma_v, dtype=float)
    rc, rv = np.asarray(ref_c, dtype=float), np.asarray(ref_v, dtype=float)
    return 0.5 * np.abs((c + v) - (rc + rv)), 0.5 * np.abs((c - v) - (rc - rv))


def relative_to(difference, scale):
    """``difference / |scale|``, 0 where the difference is 0 (also where the scale is)."""
    d = np.asarray(difference, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d == 0, 0.0, d / np.abs(np.asarray(scale, dtype=float)))


def rel_errors(sigma_c, sigma_v, ref_c, ref_v) -> tuple:
    """The errors of the mean stress p = (sigma_c + sigma_v) / 2 and of the deviatoric stress
    s = sigma1' = (sigma_c - sigma_v) / 2, both relative to the reference's mean stress:
    ``(|p - p_ref| / |p_ref|, |s - s_ref| / |p_ref|)``. Relative to p_ref, not to s_ref,
    because sigma1' is near zero in isotropic convergence, where an error relative to it
    means nothing; not to the larger principal stress, which in pure shear is about three
    times sigma1' and so hides a third of its error. A difference of zero is an error of zero
    (also where p_ref is zero)."""
    scale = 0.5 * (np.asarray(ref_c, dtype=float) + np.asarray(ref_v, dtype=float))
    d_mean, d_dev = stress_differences(sigma_c, sigma_v, ref_c, ref_v)
    return relative_to(d_mean, scale), relative_to(d_dev, scale)


def rel_error(sigma_c, sigma_v, ref_c, ref_v):
    """The error the tolerance applies to: the larger of the two errors of
    :func:`rel_errors` (mean stress and sigma1', both relative to the reference's mean
    stress)."""
    mean, dev = rel_errors(sigma_c, sigma_v, ref_c, ref_v)
    return np.maximum(mean, dev)


def richardson(h: Sequence[float], err: Sequence[float]) -> dict:
    """Error of the finest run h[0] from the errors err[1], err[2] of the next two safety
    factors against it (err[0] = 0). First order assumed: e(h0) ~ err1 h0 / (h1 - h0). The
    observed order p solves err2 / err1 = (h2^p - h0^p) / (h1^p - h0^p) where the ratio
    allows (else NaN: the differences are at the chaos floor, not a power law)."""
    h0, h1 = float(h[0]), float(h[1])
    e1 = float(err[1])
    first = e1 * h0 / (h1 - h0)
    p = math.nan
    if len(h) > 2 and e1 > 0:
        h2, e2 = float(h[2]), float(err[2])

        def g(q):
            return (h2**q - h0**q) / (h1**q - h0**q) - e2 / e1

        lo, hi = 0.25, 4.0
        if g(lo) * g(hi) < 0:
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if g(lo) * g(mid) <= 0:
                    hi = mid
                else:
                    lo = mid
            p = 0.5 * (lo + hi)
    observed = e1 * h0**p / (h1**p - h0**p) if math.isfinite(p) else math.nan
    return dict(richardson_first_order=first, observed_order=p, richardson_observed=observed)


# --------------------------------------------------------------------------------------
# one case: a safety-factor sweep at fixed kv, ratio and N
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CaseSettings:
    """What one case runs; the experiment itself is ``base`` (floedem.experiment.Experiment
    fields) with the safety factor and margin varied."""

    safety_factors: tuple
    margins: tuple = ()                  # extra neighbour margins (over <d>), cost only
    margin_safety_factor: float = 0.3
    perturbations: tuple = ()            # relative perturbations of the positions
    perturbation_safety_factor: float = 0.2
    bisection_steps: int = 0
    tolerance: float = TOLERANCE
    step_check_windows: tuple = ()      # candidate windows of the half-step check (of an interval)

    def validate(self) -> None:
        sf = self.safety_factors
        if len(sf) < 2 or any(not (isinstance(s, (int, float)) and s > 0) for s in sf):
            raise ValueError(f"safety_factors must be two or more positive numbers, got {sf!r}")
        if len(set(sf)) != len(sf):
            raise ValueError(f"safety_factors must be distinct, got {sf!r}")
        for m in self.margins:
            if not (isinstance(m, (int, float)) and m > 0):
                raise ValueError(f"margins must be positive, got {self.margins!r}")
        for p in self.perturbations:
            if not (isinstance(p, (int, float)) and 0 < p <= 1e-3):
                raise ValueError(f"perturbations must lie in (0, 1e-3], got {self.perturbations!r}")
        if not (isinstance(self.bisection_steps, int) and self.bisection_steps >= 0):
            raise ValueError(f"bisection_steps must be a non-negative integer, got {self.bisection_steps!r}")
        if not 0 < self.tolerance < 1:
            raise ValueError(f"tolerance must lie in (0, 1), got {self.tolerance!r}")
        w = self.step_check_windows
        if len(set(w)) != len(w) or any(not (isinstance(x, (int, float)) and 0 < x <= 1) for x in w):
            raise ValueError(f"step_check_windows must be distinct numbers in (0, 1], got {w!r}")


_RUN_VARS = {
    "kind": ("1", "sweep, bisection, margin or perturbed"),
    "kv": ("N s m-1", "viscous coefficient"),
    "ratio": ("1", "strain-rate ratio e_v / e_c"),
    "N": ("1", "number of disks"),
    "safety_factor": ("1", "time-step safety factor"),
    "neighbour_margin": ("1", "neighbour-list skin over the mean diameter"),
    "perturbation": ("1", "relative perturbation of the initial positions"),
    "wall_s": ("s", "kernel wall time of the experiment"),
    "steps": ("1", "time steps"),
    "dt": ("s", "time step"),
    "dt_limit": ("s", "damped-oscillator limit of eq. (10) for the lightest disk"),
    "refreshes": ("1", "neighbour-list refreshes"),
    "sigma_c": ("N m-1", "principal stress on the constant-rate axis (yield-curve point)"),
    "sigma_v": ("N m-1", "principal stress on the variable-rate axis (yield-curve point)"),
    "sigma_c_last": ("N m-1", "sigma_c of the last interval alone"),
    "sigma_v_last": ("N m-1", "sigma_v of the last interval alone"),
    "failing_fraction": ("1", "fraction of contacts at P* (intervals after the first)"),
    "coordination": ("1", "coordination number (intervals after the first)"),
    "chatter": ("1", "chatter statistic: largest chatter_fraction after the first interval"),
    "chatter_mean": ("1", "mean chatter_fraction after the first interval"),
    "kinetic_energy": ("J", "mean kinetic energy (intervals after the first)"),
    "chatter_flagged": ("1", "1 where the chatter statistic exceeds CHATTER_THRESHOLD"),
    "step_check_change": ("1", "half-step check: change of the stresses at half the step "
                               "(floedem.step_check)"),
    "step_check_failing_change": ("1", "half-step check: relative change of the failing fraction"),
    "step_check_wall_s": ("s", "wall time of the half-step check"),
    "step_check_flagged": ("1", "1 where step_check_change exceeds STEP_CHECK_THRESHOLD and the "
                                "chatter STEP_CHECK_CHATTER (floedem.step_check.check_step)"),
    "above_stable_limit": ("1", "1 where the safety factor exceeds 1, the limit of eq. (10)"),
    "slip_flagged": ("1", "1 where the run's slip reversals exceed the implicit scheme's threshold"),
    "flagged": ("1", "the experiment's flag (floedem.flags.is_flagged): step_check_flagged, "
                     "above_stable_limit or slip_flagged"),
    "rel_error_mean": ("1", "|p - p_ref| / |p_ref|, p = (sigma_c + sigma_v) / 2 (yield-curve point)"),
    "rel_error_dev": ("1", "|s - s_ref| / |p_ref|, s = sigma1' = (sigma_c - sigma_v) / 2"),
    "rel_error": ("1", "max(rel_error_mean, rel_error_dev): the error the tolerance applies to"),
    "rel_error_last": ("1", "rel_error of the last interval alone against the reference's last "
                            "interval (relative to its mean stress)"),
    "failing_error": ("1", "relative deviation of the failing fraction from the reference's"),
    "stress_deviation": ("1", "largest relative difference of the interval stress tensors from "
                              "the run it is compared with (margin: the sweep margin at the "
                              "same safety factor; perturbed: the unperturbed run); 0 otherwise"),
}


def _perturbed(sample: io.Sample, rel: float) -> io.Sample:
    state = sample.state.copy()
    state.x = state.x * (1.0 + rel)
    return dataclasses.replace(sample, state=state)


# the half-step check at each candidate window (dims run, window)
_WINDOW_VARS = {
    "window_change": ("1", "half-step check at this window: step_check_change"),
    "window_change_mean": ("1", "half-step check at this window: change of the mean stress"),
    "window_change_dev": ("1", "half-step check at this window: change of sigma1'"),
    "window_failing_change": ("1", "half-step check at this window: change of the failing fraction"),
    "window_chatter": ("1", "chatter fraction of the window at the experiment's step"),
    "window_chatter_half": ("1", "chatter fraction of the window at half the step"),
    "window_kinetic_change": ("1", "|KE(dt) / KE(dt / 2) - 1| over the window"),
    "window_wall_s": ("s", "wall time of the half-step check at this window"),
}


def run_one(sample: io.Sample, base: dict, safety_factor: float, margin: float,
            kind: str, perturbation: float = 0.0, windows: Sequence[float] = ()) -> dict:
    """One experiment of a case, its numbers as a dict (and its interval stresses), with
    the half-step check at each of ``windows`` (fractions of an interval) besides its own."""
    from .analysis import yield_point
    from .experiment import Experiment, point_mean_stress, run_experiment_state
    from .step_check import StepCheckWarning, half_step_check

    exp = Experiment(**dict(base, safety_factor=float(safety_factor), margin=float(margin)))
    s = _perturbed(sample, perturbation) if perturbation else sample
    with warnings.catch_warnings():  # the study runs past the limit on purpose
        warnings.simplefilter("ignore", ChatterWarning)
        warnings.simplefilter("ignore", StepCheckWarning)
        ds, end = run_experiment_state(s, exp)
    p = yield_point(ds)
    c = np.asarray(ds["chatter_fraction"].values, dtype=float)
    ke = np.asarray(ds["kinetic_energy"].values, dtype=float)
    a = ds.attrs
    checks = []
    for w in windows:
        if exp.step_check and float(w) == float(a["step_check_window"]):
            checks.append({k: a[k] for k in a if k.startswith("step_check_")})
        else:
            checks.append(half_step_check(end, exp.phase(), float(a["dt"]), float(a["dt_limit"]),
                                          int(a["interval_steps"]), exp.orientation, window=w,
                                          mean_stress=point_mean_stress(ds)))
    own = {k: float(a.get(k, math.nan)) for k in
           ("step_check_change", "step_check_failing_change", "step_check_wall_s")}
    return dict(
        kind=kind, kv=float(exp.kv), ratio=exp.e_v / exp.e_c, N=int(a["n_disks"]),
        safety_factor=float(safety_factor), neighbour_margin=float(margin),
        perturbation=float(perturbation), wall_s=float(a["wall_time_s"]), steps=int(a["steps"]),
        dt=float(a["dt"]), dt_limit=float(a["dt_limit"]), refreshes=int(a["neighbour_refreshes"]),
        sigma_c=p["sigma_c"], sigma_v=p["sigma_v"], sigma_c_last=p["sigma_c_last"],
        sigma_v_last=p["sigma_v_last"], failing_fraction=p["failing_fraction"],
        coordination=p["coordination"], chatter=chatter_statistic(ds),
        chatter_mean=float(np.mean(c[1:] if c.size > 1 else c)),
        kinetic_energy=float(np.mean(ke[1:] if ke.size > 1 else ke)),
        chatter_flagged=int(a["chatter_flagged"]), step_check_flagged=int(a["step_check_flagged"]),
        above_stable_limit=int(a["above_stable_limit"]), slip_flagged=int(a.get("slip_flagged", 0)),
        flagged=int(a["flagged"]), **own,
        _stress=np.asarray(ds["stress"].values, dtype=float),
        _windows={name: [float(ch["step_check_" + name[len("window_"):]]) for ch in checks]
                  for name in _WINDOW_VARS},
    )


def _deviation(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def run_case(sample: io.Sample, base: dict, settings: CaseSettings,
             log: Callable[[str], None] = print) -> xr.Dataset:
    """Every run of one case; returns the case dataset (dim ``run``, case numbers as attrs)."""
    settings.validate()
    margin0 = float(base.get("margin", 0.1))
    runs: list[dict] = []
    done: dict = {}

    def run(sf, margin=margin0, kind="sweep", perturbation=0.0):
        key = (round(float(sf), 12), round(float(margin), 12), perturbation)
        if key in done:
            return done[key]
        r = run_one(sample, base, sf, margin, kind, perturbation,
                    windows=settings.step_check_windows)
        runs.append(r)
        done[key] = r
        log(f"{kind}: safety factor {sf:.4g}, margin {margin:g}"
            + (f", perturbation {perturbation:g}" if perturbation else "")
            + f": {r['steps']} steps, {r['wall_s']:.2f} s, sigma_c {r['sigma_c']:.6g}, "
              f"sigma_v {r['sigma_v']:.6g} N/m, chatter {r['chatter']:.3g}, step check "
              f"{r['step_check_change']:.3g} ({r['step_check_wall_s']:.2f} s)")
        return r

    grid = sorted(float(s) for s in settings.safety_factors)
    for sf in grid:
        run(sf)
    ref = done[(round(grid[0], 12), round(margin0, 12), 0.0)]

    def err(r):
        return float(rel_error(r["sigma_c"], r["sigma_v"], ref["sigma_c"], ref["sigma_v"]))

    # accuracy limit: the first grid step past the tolerance, then bisection inside it
    errs = [err(done[(round(sf, 12), round(margin0, 12), 0.0)]) for sf in grid]
    bad = [k for k in range(1, len(grid)) if errs[k] > settings.tolerance]
    lo, hi = (grid[bad[0] - 1], grid[bad[0]]) if bad else (grid[-1], math.nan)
    if bad:
        for _ in range(settings.bisection_steps):
            mid = 0.5 * (lo + hi)
            if err(run(mid, kind="bisection")) > settings.tolerance:
                hi = mid
            else:
                lo = mid
    # neighbour margins at one safety factor: cost only, stresses equal to round-off
    margin_dev = 0.0
    if settings.margins:
        base_run = run(settings.margin_safety_factor)
        for m in settings.margins:
            if float(m) == margin0:
                continue
            r = run(settings.margin_safety_factor, margin=float(m), kind="margin")
            r["stress_deviation"] = _deviation(r["_stress"], base_run["_stress"])
            margin_dev = max(margin_dev, r["stress_deviation"])
        if margin_dev > ROUNDOFF:
            log(f"WARNING: the neighbour margin changed the stresses by {margin_dev:.3g} "
                f"(relative), more than round-off ({ROUNDOFF:g})")
    # chaos floor and sensitivity floor: the same run from slightly perturbed positions
    floors = []
    for p in sorted(settings.perturbations):
        sf = settings.perturbation_safety_factor
        unperturbed = run(sf)
        r = run(sf, kind="perturbed", perturbation=float(p))
        r["stress_deviation"] = _deviation(r["_stress"], unperturbed["_stress"])
        floors.append(float(rel_error(r["sigma_c"], r["sigma_v"], unperturbed["sigma_c"],
                                      unperturbed["sigma_v"])))
    chaos = floors[0] if floors else math.nan
    sensitivity = floors[-1] if floors else math.nan

    rich = richardson(grid[:3], errs[:3])
    data = {}
    derived = ("rel_error", "rel_error_mean", "rel_error_dev", "rel_error_last", "failing_error")
    for name, (units, long_name) in _RUN_VARS.items():
        if name in derived:
            continue
        values = [r.get(name, 0.0) for r in runs]
        data[name] = xr.Variable(("run",), np.array(values, dtype=object if name == "kind" else None),
                                 {"units": units, "long_name": long_name})
    data["kind"] = data["kind"].astype(str)
    for name in ("step_check_change", "step_check_failing_change", "step_check_wall_s"):
        data[name].attrs["missing"] = "allowed"  # NaN where the experiment ran without it
    mean, dev = rel_errors([r["sigma_c"] for r in runs], [r["sigma_v"] for r in runs],
                           ref["sigma_c"], ref["sigma_v"])
    for name, values in (("rel_error_mean", mean), ("rel_error_dev", dev),
                         ("rel_error", np.maximum(mean, dev))):
        data[name] = xr.Variable(("run",), values, {"units": "1", "long_name": _RUN_VARS[name][1]})
    data["rel_error_last"] = xr.Variable(
        ("run",), rel_error([r["sigma_c_last"] for r in runs], [r["sigma_v_last"] for r in runs],
                            ref["sigma_c_last"], ref["sigma_v_last"]),
        {"units": "1", "long_name": _RUN_VARS["rel_error_last"][1]})
    for name, (units, long_name) in _WINDOW_VARS.items():
        data[name] = xr.Variable(("run", "window"),
                                 np.array([r["_windows"][name] for r in runs], dtype=float).reshape(
                                     len(runs), len(settings.step_check_windows)),
                                 {"units": units, "long_name": long_name, "missing": "allowed"})
    ff = np.array([r["failing_fraction"] for r in runs])
    data["failing_error"] = xr.Variable(
        ("run",), np.abs(ff - ref["failing_fraction"]) / max(ref["failing_fraction"], 1e-300),
        {"units": "1", "long_name": _RUN_VARS["failing_error"][1]})
    ds = xr.Dataset(data, coords={"window": ("window", np.array(settings.step_check_windows, dtype=float),
                                             {"units": "1", "long_name": "window of the half-step "
                                                                         "check, of an interval"})})
    order = np.lexsort((ds["neighbour_margin"].values, ds["safety_factor"].values,
                        ds["kind"].values == "perturbed"))
    ds = ds.isel(run=order)
    ds.attrs.update(
        kv=float(base["kv"]), ratio=float(base["e_v"]) / float(base["e_c"]), N=int(sample.attrs["n_disks"]),
        mu=float(base["mu"]), e_c=float(base["e_c"]), e_v=float(base["e_v"]),
        orientation=str(base.get("orientation", "x")), duration=float(base["duration"]),
        interval=float(base["interval"]), seed=int(sample.attrs["seed"]),
        reference_safety_factor=grid[0], neighbour_margin=margin0, tolerance=settings.tolerance,
        accuracy_limit=lo, accuracy_limit_upper=hi, bisection_steps=settings.bisection_steps,
        margin_max_deviation=margin_dev, margin_agrees_to_roundoff=int(margin_dev <= ROUNDOFF),
        chaos_floor=chaos, sensitivity_floor=sensitivity,
        perturbations=np.array(sorted(settings.perturbations), dtype=float),
        perturbation_safety_factor=settings.perturbation_safety_factor, **rich,
        dt_limit=float(ref["dt_limit"]),
        reference_mean_stress=0.5 * (ref["sigma_c"] + ref["sigma_v"]),
        reference_sigma_dev=0.5 * (ref["sigma_c"] - ref["sigma_v"]),
    )
    return ds


# --------------------------------------------------------------------------------------
# the whole study: cases combined, the table, the chatter threshold
# --------------------------------------------------------------------------------------

CASE_ATTRS = ("kv", "ratio", "N", "reference_safety_factor", "accuracy_limit",
              "accuracy_limit_upper", "chaos_floor", "sensitivity_floor",
              "richardson_first_order", "observed_order",
              "richardson_observed", "margin_max_deviation", "margin_agrees_to_roundoff",
              "dt_limit", "duration", "interval", "reference_mean_stress", "reference_sigma_dev")

TABLE_COLUMNS = ["kv", "ratio", "N", "safety_factor", "neighbour_margin", "wall_s", "steps",
                 "rel_error_mean", "rel_error_dev", "rel_error", "step_check_change", "flagged"]


def combine(cases: Sequence[xr.Dataset], main_n: int) -> xr.Dataset:
    """Every case in one dataset: runs along ``run`` (with ``case`` the index of their case),
    the case numbers along ``case``; ``main_n`` is the N of the full sweep."""
    if not cases:
        raise ValueError("no cases to combine")
    parts = [c.assign(case_index=("run", np.full(c.sizes["run"], k))) for k, c in enumerate(cases)]
    ds = xr.concat(parts, dim="run", data_vars="all", coords="minimal", compat="override",
                   combine_attrs="drop")
    ds["case_index"].attrs.update(units="1", long_name="index of the run's case (dim case)")
    for name in CASE_ATTRS:
        ds[f"case_{name}"] = xr.Variable(
            ("case",), np.array([float(c.attrs[name]) for c in cases]),
            {"units": "1", "long_name": f"case {name.replace('_', ' ')}", "missing": "allowed"})
    keep = ("mu", "e_c", "orientation", "seed", "neighbour_margin", "tolerance",
            "perturbation_safety_factor", "bisection_steps")
    ds.attrs.update({k: cases[0].attrs[k] for k in keep})
    ds.attrs["perturbations"] = max((c.attrs["perturbations"] for c in cases), key=np.size)
    ds.attrs.update(chatter_threshold=CHATTER_THRESHOLD, roundoff=ROUNDOFF, main_N=int(main_n),
                    quiet=QUIET)
    ds.attrs.update(io.provenance())
    for name in ("chaos_floor", "sensitivity_floor", "rel_error_last"):
        if name in ds:
            ds[name].attrs["missing"] = "allowed"
    return ds


def table(ds: xr.Dataset) -> pd.DataFrame:
    """results/tables/runtime_vs_error.csv: one row per setting (perturbed runs left out):
    the errors of :func:`rel_errors` (``rel_error`` their larger), the half-step check's
    change and the experiment's ``flagged``."""
    df = pd.DataFrame({c: ds[c].values for c in TABLE_COLUMNS if c != "flagged"})
    df["flagged"] = run_flagged(ds)
    df = df[ds["kind"].values != "perturbed"]
    df["N"] = df["N"].astype(int)
    df["steps"] = df["steps"].astype(int)
    return df.sort_values(["kv", "ratio", "N", "safety_factor", "neighbour_margin"],
                          ascending=[True, False, True, True, True]).reset_index(drop=True)


def run_flagged(ds: xr.Dataset) -> np.ndarray:
    """Per run of the combined study: the experiment's ``flagged`` (floedem.flags.is_flagged)."""
    if "flagged" not in ds:
        raise ValueError("the study records no flags (made by an older floedem): rebuild it "
                         "(snakemake -j2 benchmarks)")
    return ds["flagged"].values.astype(bool)


def runs_frame(ds: xr.Dataset) -> pd.DataFrame:
    """Every run of the combined study as a table, with its case's numbers beside it."""
    df = pd.DataFrame({name: ds[name].values for name in ds.data_vars if ds[name].dims == ("run",)})
    df["flagged"] = run_flagged(ds)
    cases = pd.DataFrame({name: ds[f"case_{name}"].values for name in CASE_ATTRS})
    for name in ("accuracy_limit", "accuracy_limit_upper", "reference_safety_factor"):
        df[f"case_{name}"] = cases[name].values[df["case_index"].values]
    return df


def cases_frame(ds: xr.Dataset) -> pd.DataFrame:
    return pd.DataFrame({name: ds[f"case_{name}"].values for name in CASE_ATTRS})


# The runs a flag is judged on: every setting of the study, not its repeats (a margin run
# agrees with its sweep run to round-off; a perturbed run measures a floor).
JUDGED_KINDS = ("sweep", "bisection")


def judged_runs(ds: xr.Dataset) -> pd.DataFrame:
    """The runs of the study that a flag is judged on (:data:`JUDGED_KINDS`), with the
    half-step check at every candidate window as columns ``<name>_w<window>``."""
    df = runs_frame(ds)
    if "window" in ds.coords:
        for name in _WINDOW_VARS:
            if name in ds:
                for k, w in enumerate(ds["window"].values):
                    df[f"{name}_w{float(w):g}"] = ds[name].values[:, k]
    # the experiments' flag as one value: the half-step change where the run chatters
    # (0 where not), infinite above the limit
    from .step_check import STEP_CHECK_CHATTER

    change = np.where(df["chatter"].values > STEP_CHECK_CHATTER, df["step_check_change"].values, 0.0)
    df["flag_value"] = np.where(df["safety_factor"].values > 1.0, math.inf, change)
    return df[df["kind"].isin(JUDGED_KINDS)].reset_index(drop=True)


def indicators(ds: xr.Dataset) -> dict:
    """Candidate indicators of a step past its accuracy limit, each a column of
    :func:`judged_runs` flagged where it exceeds a threshold: ``chatter`` (the statistic of
    :func:`check_chatter`), ``step_check`` (the experiment's own half-step check,
    ``step_check_change``), the half-step check's stress change (``step_change``), failing
    fraction change (``failing_change``) and kinetic-energy change (``kinetic_change``) at
    each candidate window (``_w<window>``, of an interval), and the ``safety_factor`` itself
    (the step against the oscillator limit of eq. 10). Returns name -> (column, description)."""
    out = {"chatter": ("chatter", "largest chatter fraction after the first interval"),
           "step_check": ("step_check_change", "half-step check (the experiment's own window)")}
    if "window" in ds.coords:
        for w in ds["window"].values:
            w = float(w)
            out[f"step_change_w{w:g}"] = (f"window_change_w{w:g}",
                                          f"stress change at half the step, window {w:g}")
            out[f"failing_change_w{w:g}"] = (f"window_failing_change_w{w:g}",
                                             f"failing-fraction change at half the step, window {w:g}")
            out[f"kinetic_change_w{w:g}"] = (f"window_kinetic_change_w{w:g}",
                                             f"kinetic-energy change at half the step, window {w:g}")
    out["safety_factor"] = ("safety_factor", "safety factor (step over the limit of eq. 10)")
    out["flagged"] = ("flag_value", "the experiments' flag: the half-step check where the run "
                                    "chatters, or a safety factor above 1 (above_stable_limit)")
    return out


def separation(error, value, threshold: float, tolerance: float = TOLERANCE,
               quiet: float = QUIET) -> dict:
    """How a flag ``value > threshold`` separates runs by their ``error``: ``missed`` among
    the ``n_high`` runs with an error above ``tolerance`` (must be none), ``false_flags``
    among the ``n_quiet`` runs with an error under ``quiet``. A NaN value (no measurement)
    counts as not flagged."""
    err = np.asarray(error, dtype=float)
    v = np.asarray(value, dtype=float)
    flagged = np.where(np.isnan(v), False, v > threshold)
    high, calm = err > tolerance, err < quiet
    return dict(threshold=float(threshold), missed=int(np.sum(high & ~flagged)),
                false_flags=int(np.sum(calm & flagged)), n_high=int(np.sum(high)),
                n_quiet=int(np.sum(calm)))


# thresholds of the flag-quality curves: 8 per decade, and each flag's own
FLAG_QUALITY_THRESHOLDS = np.logspace(-8, 1, 73)


def own_thresholds() -> dict:
    """The thresholds the experiments apply: indicator -> threshold."""
    from .step_check import STEP_CHECK_THRESHOLD

    return {"chatter": CHATTER_THRESHOLD, "step_check": STEP_CHECK_THRESHOLD, "safety_factor": 1.0,
            "flagged": STEP_CHECK_THRESHOLD}


def flag_quality(ds: xr.Dataset, thresholds: Optional[Sequence[float]] = None) -> pd.DataFrame:
    """results/tables/flag_quality.csv: for every candidate indicator (:func:`indicators`)
    and threshold, the misses among the judged runs past the tolerance and the false flags
    among those under :data:`QUIET` (:func:`separation`, on ``rel_error``: the mean and
    deviatoric errors, both relative to the reference's mean stress). ``own`` marks the
    thresholds the experiments apply (:func:`own_thresholds`)."""
    df = judged_runs(ds)
    grid = np.asarray(FLAG_QUALITY_THRESHOLDS if thresholds is None else thresholds, dtype=float)
    own = own_thresholds()
    rows = []
    for name, (column, _) in indicators(ds).items():
        values = df[column].values
        ts = sorted(set(grid.tolist()) | ({own[name]} if name in own else set()))
        for t in ts:
            rows.append(dict(indicator=name, **separation(df["rel_error"].values, values, t),
                             own=int(name in own and t == own[name])))
    return pd.DataFrame(rows, columns=["indicator", "threshold", "missed", "false_flags", "n_high",
                                       "n_quiet", "own"])


def flag_summary(ds: xr.Dataset, name: str, column: str, threshold: float) -> dict:
    """One flag on the judged runs, as columns ``<name>_*`` of the stability table: the
    threshold, the misses and false flags (:func:`separation`), the false flags under
    :data:`QUIET` among the runs below their case's accuracy limit (the bisected crossing of
    the tolerance) alone (``false_flags_below_limit``), the largest value among the quiet
    runs and the smallest among the runs past the tolerance (a gap where the first is the
    smaller), the largest error of an unflagged run, and the smallest relative error of the
    failing fraction among the false flags (``false_flags_failing_min``: above a few percent,
    every false flag is past the onset, where the failing fraction is wrong)."""
    df = judged_runs(ds)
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


# --------------------------------------------------------------------------------------
# stability: the blow-up limit of the elastic phase
# --------------------------------------------------------------------------------------


def oscillator_estimates(k: float, c: float, m: float) -> dict:
    """SPEC eq. (10) for the lightest disk (the safety factor's unit), and the limit of two
    touching light disks (reduced mass m/2) as a safety factor."""
    one = _kernel.oscillator_dt(k, c, m)
    return dict(dt_oscillator=one, sf_two_disks=_kernel.oscillator_dt(k, c, 0.5 * m) / one)


def elastic_trial(state: State, kv: float, sf: float, steps_at_unit: int, kn: float, ks: float,
                  mu: float, strain_rate=(0.02, -0.02), margin: float = 0.1,
                  n_intervals: int = 10, energy_tolerance: float = ENERGY_TOLERANCE) -> dict:
    """The elastic phase with the oscillator of eq. (10) (kn, cn = kv) for ``steps_at_unit``
    steps of the oscillator limit (the same physical time for every safety factor), with the
    kernel's energy-balance check at ``energy_tolerance`` (``math.inf``: the half-radius check
    alone). ``energy_residual``: the largest ``energy_residual_max`` of a completed run."""
    probe = Phase(duration=1.0, interval=1.0, law="elastic", kn=kn, ks=ks, cn=kv, mu=mu)
    _, dt_limit, _, _ = time_step(state, probe)
    duration = steps_at_unit * dt_limit
    phase = Phase(duration=duration, interval=duration / n_intervals, law="elastic", kn=kn,
                  ks=ks, cn=kv, mu=mu, strain_rate=tuple(strain_rate), safety_factor=sf,
                  margin=margin, energy_tolerance=energy_tolerance)
    seen = []

    def watch(info):
        seen.append(float(info["kinetic_energy"]))

    t0 = _time.perf_counter()
    try:
        _, res = run_phase(state.copy(), phase, watch)
        out = dict(status="completed", step=int(res.steps),
                   kinetic_energy=float(res.intervals["kinetic_energy_end"][-1]),
                   energy_residual=float(np.max(res.intervals["energy_residual_max"])), what="")
    except InstabilityError as e:
        out = dict(status="exception", step=int(e.step), kinetic_energy=math.inf,
                   energy_residual=math.nan, what=e.what)
    out.update(safety_factor=float(sf), wall_s=_time.perf_counter() - t0,
               finite_before=int(all(math.isfinite(v) for v in seen)),
               energy_check=int(math.isfinite(energy_tolerance)))
    return out


def _bisect(lo, hi, unstable, steps):
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if unstable(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def blowup_limit(state: State, kv: float, scan: Sequence[float], bisection_steps: int,
                 steps_at_unit: int, energy_factor: float, reference_safety_factor: float,
                 kn: float = 2.5e5, ks: float = 2.5e5, mu: float = 0.5,
                 strain_rate=(0.02, -0.02), log: Callable[[str], None] = print) -> dict:
    """The elastic-phase limits of the safety factor for one kv by a scan and bisection:
    ``sf_exception`` (the kernel raises InstabilityError, with its default checks: the energy
    balance and the half-radius step), ``sf_exception_displacement`` (the half-radius check
    alone, the kernel's only one before the energy balance) and ``sf_energy`` (without the
    energy balance: the exception, or the kinetic energy at the same physical time above
    ``energy_factor`` times that of the run at ``reference_safety_factor``). Returns the
    limits (lower and upper bounds) and every trial. A run that completes under the energy
    check is bitwise the run without it, so it serves both."""
    trials = []
    checked, unchecked = {}, {}

    def trial(sf, tolerance):
        r = elastic_trial(state, kv, sf, steps_at_unit, kn, ks, mu, strain_rate,
                          energy_tolerance=tolerance)
        trials.append(r)
        log(f"elastic kv {kv:g}, safety factor {sf:.4g}"
            f"{'' if math.isfinite(tolerance) else ', no energy check'}: {r['status']} at step "
            f"{r['step']}, kinetic energy {r['kinetic_energy']:.3g} J, largest energy residual "
            f"{r['energy_residual']:.3g}" + (f" ({r['what']})" if r["what"] else ""))
        return r

    def get(sf, check):
        key = round(sf, 12)
        mine, other = (checked, unchecked) if check else (unchecked, checked)
        if key not in mine:
            done = other.get(key)
            same = (done is not None and done["status"] == "completed"
                    and (not check or done["energy_residual"] <= ENERGY_TOLERANCE))
            mine[key] = done if same else trial(sf, ENERGY_TOLERANCE if check else math.inf)
        return mine[key]

    ref = get(reference_safety_factor, False)
    if ref["status"] != "completed":
        raise RuntimeError(f"the elastic reference run at safety factor {reference_safety_factor} is unstable")
    e_ref = max(ref["kinetic_energy"], 1e-300)

    criteria = {
        "exception": lambda sf: get(sf, True)["status"] == "exception",
        "exception_displacement": lambda sf: get(sf, False)["status"] == "exception",
        "energy": lambda sf: (get(sf, False)["status"] == "exception"
                              or get(sf, False)["kinetic_energy"] > energy_factor * e_ref),
    }
    out = dict(kv=float(kv), energy_reference=e_ref)
    grid = sorted(float(s) for s in scan)
    for name, bad in criteria.items():
        first = next((k for k, sf in enumerate(grid) if bad(sf)), None)
        if first is None:
            lo, hi = grid[-1], math.nan
        elif first == 0:
            lo, hi = 0.0, grid[0]
            lo, hi = _bisect(lo, hi, bad, bisection_steps)
        else:
            lo, hi = _bisect(grid[first - 1], grid[first], bad, bisection_steps)
        out[f"sf_{name}"], out[f"sf_{name}_upper"] = lo, hi
    out["trials"] = sorted(trials, key=lambda r: (r["safety_factor"], r["energy_check"]))
    out["exception_before_nonfinite"] = int(all(t["finite_before"] for t in trials))
    # the largest residual of a run the energy check lets through (at most sf_exception)
    passed = [t["energy_residual"] for t in trials if t["status"] == "completed"
              and t["safety_factor"] <= out["sf_exception"] * (1 + 1e-12)]
    out["energy_residual_stable_max"] = float(max(passed)) if passed else math.nan
    m = float(np.min(state.mass))
    out.update(oscillator_estimates(ks, kv, m))
    return out


def viscous_plastic_trials(state: State, kv: float, safety_factors: Sequence[float],
                           steps_at_unit: int, ks: float = 2.5e5, pstar: float = 0.00625,
                           mu: float = 0.5, strain_rate=(0.02, -0.02)) -> list:
    """The viscous-plastic phase far past its limit: it must complete with finite output."""
    out = []
    for sf in safety_factors:
        probe = Phase(duration=1.0, interval=1.0, kv=kv, ks=ks, pstar=pstar, mu=mu)
        _, dt_limit, _, _ = time_step(state, probe)
        duration = steps_at_unit * dt_limit
        phase = Phase(duration=duration, interval=duration / 10, kv=kv, ks=ks, pstar=pstar,
                      mu=mu, strain_rate=tuple(strain_rate), safety_factor=float(sf))
        try:
            _, res = run_phase(state.copy(), phase)
            iv = res.intervals
            finite = all(np.all(np.isfinite(np.asarray(v))) for v in iv.values())
            out.append(dict(safety_factor=float(sf), status="completed", finite=int(finite),
                            chatter=float(np.max(iv["chatter_fraction"]))))
        except InstabilityError:
            out.append(dict(safety_factor=float(sf), status="exception", finite=1, chatter=math.nan))
    return out


def jittered_lattice(n_target: int, seed: int, mean_diameter: float = 0.05,
                     spacing: float = 0.95, jitter: float = 0.2) -> State:
    """A dense polydisperse test system without preparation: eq. (9) diameters on a jittered
    triangular lattice of about ``n_target`` sites (for the large-N stress test)."""
    rng = np.random.default_rng(seed)
    nx = max(4, int(round(math.sqrt(n_target / 0.866))))
    ny = max(4, 2 * int(round(n_target / nx / 2)))
    a = spacing * mean_diameter
    col, row = np.meshgrid(np.arange(nx), np.arange(ny))
    x = np.stack([(col + 0.5 * (row % 2)).ravel() * a, row.ravel() * a * math.sqrt(3) / 2], axis=1)
    x += rng.uniform(-jitter, jitter, x.shape) * a
    cell = np.array([nx * a, ny * a * math.sqrt(3) / 2])
    x -= cell * np.floor(x / cell)
    d = mean_diameter * np.sqrt(1.5 - rng.random(nx * ny))
    return State.from_disks(x, 0.5 * d, cell)


def large_n_trial(n: int, kv: float, safety_factor: float, steps: int, seed: int = 1,
                  ks: float = 2.5e5, pstar: float = 0.00625, mu: float = 0.5,
                  strain_rate=(0.02, -0.02)) -> dict:
    """A short viscous-plastic run of a large system at a given safety factor."""
    state = jittered_lattice(n, seed)
    probe = Phase(duration=1.0, interval=1.0, kv=kv, ks=ks, pstar=pstar, mu=mu,
                  safety_factor=safety_factor)
    dt, _, _, _ = time_step(state, probe)
    duration = steps * dt
    phase = Phase(duration=duration, interval=duration / 4, kv=kv, ks=ks, pstar=pstar, mu=mu,
                  strain_rate=tuple(strain_rate), safety_factor=safety_factor)
    t0 = _time.perf_counter()
    try:
        _, res = run_phase(state, phase)
        finite = all(np.all(np.isfinite(np.asarray(v))) for v in res.intervals.values())
        status = "completed" if finite else "non-finite"
        st = int(res.steps)
    except InstabilityError as e:
        status, st = "exception", int(e.step)
    wall = _time.perf_counter() - t0
    return dict(kv=float(kv), N=state.n, safety_factor=float(safety_factor), status=status,
                steps=st, wall_s=wall, particle_steps_per_s=state.n * st / wall if wall > 0 else math.nan)


def stability_dataset(limits: Sequence[dict], vp: dict, large: Sequence[dict],
                      settings: dict) -> xr.Dataset:
    """The elastic limits per kv, their trials, the viscous-plastic runs past the limit and
    the large-N runs, as one dataset."""
    kvs = [d["kv"] for d in limits]
    scalar = ("sf_exception", "sf_exception_upper", "sf_exception_displacement",
              "sf_exception_displacement_upper", "sf_energy", "sf_energy_upper",
              "dt_oscillator", "sf_two_disks", "energy_reference", "exception_before_nonfinite",
              "energy_residual_stable_max")
    data = {name: xr.Variable(("kv",), np.array([float(d[name]) for d in limits]),
                              {"units": "s" if name.startswith("dt") else ("J" if "energy_ref" in name else "1"),
                               "missing": "allowed"})
            for name in scalar}
    trials = [dict(t, kv=d["kv"]) for d in limits for t in d["trials"]]
    for name in ("kv", "safety_factor", "step", "kinetic_energy", "wall_s", "finite_before",
                 "energy_check", "energy_residual"):
        data[f"trial_{name}"] = xr.Variable(("trial",), np.array([float(t[name]) for t in trials]),
                                            {"missing": "allowed"})
    data["trial_status"] = xr.Variable(("trial",), np.array([t["status"] for t in trials], dtype=str))
    data["trial_what"] = xr.Variable(("trial",), np.array([t["what"] for t in trials], dtype=str))
    vprows = [dict(r, kv=kv) for kv, rows in vp.items() for r in rows]
    for name in ("kv", "safety_factor", "finite", "chatter"):
        data[f"vp_{name}"] = xr.Variable(("vp_trial",), np.array([float(r[name]) for r in vprows]),
                                         {"missing": "allowed"})
    data["vp_status"] = xr.Variable(("vp_trial",), np.array([r["status"] for r in vprows], dtype=str))
    for name in ("kv", "N", "safety_factor", "steps", "wall_s", "particle_steps_per_s"):
        data[f"large_{name}"] = xr.Variable(("large",), np.array([float(r[name]) for r in large]),
                                            {"missing": "allowed"})
    data["large_status"] = xr.Variable(("large",), np.array([r["status"] for r in large], dtype=str))
    ds = xr.Dataset(data, coords={"kv": ("kv", np.array(kvs, dtype=float))})
    ds.attrs.update({k: v for k, v in settings.items() if isinstance(v, (int, float, str))})
    ds.attrs.update(io.provenance())
    return ds


def _finite_or_nan(v):
    v = float(v)
    return v if math.isfinite(v) else math.nan


def recommend(df: pd.DataFrame, kv: float, main_n: int, margin: float,
              chatter_limit: Optional[float] = None, step_limit: Optional[float] = None) -> dict:
    """The fastest safety factor of the sweep grid whose error (:func:`rel_error`: the mean
    stress and sigma1', both relative to the mean stress) is under the tolerance for every
    ratio at the sweep's N, with every smaller grid value under it too (so at or under the
    accuracy limit), whose chatter stays under ``chatter_limit`` (default: the threshold over
    :data:`RECOMMEND_MARGIN`: below the onset, where the failing fraction is still right;
    ``math.inf``: stresses only), which the half-step check does not flag (its change at or
    under ``step_limit``, default :data:`floedem.step_check.STEP_CHECK_THRESHOLD`, or its
    chatter at or under :data:`floedem.step_check.STEP_CHECK_CHATTER`), and
    which every other N's sweep confirms (all of its safety factors up to this one under the
    same limits)."""
    from .step_check import STEP_CHECK_CHATTER, STEP_CHECK_THRESHOLD

    if chatter_limit is None:
        chatter_limit = CHATTER_THRESHOLD / RECOMMEND_MARGIN
    if step_limit is None:
        step_limit = STEP_CHECK_THRESHOLD if math.isfinite(chatter_limit) else math.inf

    def fails(g) -> bool:
        checked = (g.step_check_change > step_limit) & (g.chatter > STEP_CHECK_CHATTER)
        return bool(g.rel_error.max() > TOLERANCE or g.chatter.max() > chatter_limit
                    or checked.any())

    d = df[(df.kv == kv) & (df.kind == "sweep") & (df.neighbour_margin == margin)]
    main = d[d.N == main_n]
    n_ratios = main.ratio.nunique()
    best = dict(sf=math.nan, error=math.nan, chatter=math.nan, step_check=math.nan)
    for sf, g in main.groupby("safety_factor"):
        if g.ratio.nunique() < n_ratios:
            continue
        if fails(g):
            break
        others = d[(d.N != main_n) & (d.safety_factor <= sf * (1 + 1e-12))]
        if len(others) and fails(others):
            break
        every = d[np.isclose(d.safety_factor, sf)]
        best = dict(sf=float(sf), error=float(every.rel_error.max()),
                    chatter=float(every.chatter.max()),
                    step_check=float(every.step_check_change.max()))
    return best


def stability_table(study: xr.Dataset, stab: xr.Dataset, defaults: dict) -> pd.DataFrame:
    """results/tables/stability.csv: per kv, the oscillator estimate, the elastic blow-up
    limits, the accuracy limit (the lowest over the ratios), the recommended safety factor,
    the configured one and its error, and the chatter threshold with how it separates the
    study; ``defaults`` maps kv to the safety factor of config/config.yaml
    (experiments.timing). Every kv's study runs past the limits on purpose: ``flagged`` says
    whether a run at the configured safety factor is flagged, ``n_flagged_runs`` how many of
    the kv's runs are (perturbed runs left out)."""
    df = runs_frame(study)
    cases = cases_frame(study)
    main_n = int(study.attrs["main_N"])
    margin = float(study.attrs["neighbour_margin"])
    from .step_check import STEP_CHECK_THRESHOLD

    sep = {**chatter_separation(study),
           **flag_summary(study, "flag", "flag_value", STEP_CHECK_THRESHOLD)}
    rows = []
    for kv in stab["kv"].values:
        kv = float(kv)
        s = stab.sel(kv=kv)
        c = cases[(cases.kv == kv) & (cases.N == main_n)]
        if len(c):
            k = int(np.argmin(c["accuracy_limit"].values))
            acc, acc_hi = float(c["accuracy_limit"].values[k]), float(c["accuracy_limit_upper"].values[k])
            limiting_ratio = float(c["ratio"].values[k])
        else:
            acc = acc_hi = limiting_ratio = math.nan
        vp_sel = ((stab["vp_kv"].values == kv) & (stab["vp_status"].values == "completed")
                  & (stab["vp_finite"].values == 1))
        vp = stab["vp_safety_factor"].values[vp_sel]
        large_sel = stab["large_kv"].values == kv
        fastest = recommend(df, kv, main_n, margin, chatter_limit=math.inf)
        rec = recommend(df, kv, main_n, margin)
        d = float(defaults.get(kv, math.nan))
        at_d = df[(df.kv == kv) & (df.kind != "perturbed") & (df.neighbour_margin == margin)
                  & np.isclose(df.safety_factor, d)]
        rows.append(dict(
            kv=kv,
            dt_oscillator_s=float(s["dt_oscillator"]),
            sf_two_disks=float(s["sf_two_disks"]),
            sf_blowup_exception=float(s["sf_exception"]),
            sf_blowup_exception_upper=_finite_or_nan(s["sf_exception_upper"]),
            sf_blowup_displacement=float(s["sf_exception_displacement"]),
            sf_blowup_displacement_upper=_finite_or_nan(s["sf_exception_displacement_upper"]),
            sf_blowup_energy=float(s["sf_energy"]),
            sf_blowup_energy_upper=_finite_or_nan(s["sf_energy_upper"]),
            exception_before_nonfinite=int(s["exception_before_nonfinite"]),
            energy_residual_stable_max=float(s["energy_residual_stable_max"]),
            energy_tolerance=ENERGY_TOLERANCE,
            vp_largest_sf_completed=float(vp.max()) if vp.size else math.nan,
            sf_accuracy=acc, sf_accuracy_upper=acc_hi, limiting_ratio=limiting_ratio,
            sf_fastest_stress_only=fastest["sf"], error_at_fastest=fastest["error"],
            chatter_at_fastest=fastest["chatter"],
            sf_recommended=rec["sf"], error_at_recommended=rec["error"],
            chatter_at_recommended=rec["chatter"], step_check_at_recommended=rec["step_check"],
            sf_config=d,
            error_at_config=float(at_d.rel_error.max()) if len(at_d) else math.nan,
            error_mean_at_config=float(at_d.rel_error_mean.max()) if len(at_d) else math.nan,
            error_dev_at_config=float(at_d.rel_error_dev.max()) if len(at_d) else math.nan,
            chatter_at_config=float(at_d.chatter.max()) if len(at_d) else math.nan,
            flagged=bool(at_d.flagged.any()),
            n_flagged_runs=int(df[(df.kv == kv) & (df.kind != "perturbed")].flagged.sum()),
            step_check_at_config=float(at_d.step_check_change.max()) if len(at_d) else math.nan,
            large_n=int(stab["large_N"].values[large_sel].max()) if large_sel.any() else 0,
            large_n_status="/".join(sorted(set(stab["large_status"].values[large_sel].tolist()))),
            **sep,
        ))
    return pd.DataFrame(rows)
