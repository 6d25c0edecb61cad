"""Run time against error: how the stresses of one experiment depend on its time step
(docs/model.md, section 6).

The study (``snakemake -j2 benchmarks``) runs one *case* per job: one kv, one strain-rate
ratio e_v / e_c and one N, from one relaxed sample. A case sweeps the time-step safety factor
one setting at a time, everything else fixed; the reference is the case's smallest safety
factor. The errors of a run are those of the mean stress p = (sigma_c + sigma_v) / 2 and of
the deviatoric stress s = sigma1' = (sigma_c - sigma_v) / 2, both relative to the reference's
mean stress (:func:`floedem.runs.stress_error.rel_errors`):

    rel_error_mean = |p - p_ref| / |p_ref|,   rel_error_dev = |s - s_ref| / |p_ref|,
    rel_error = max(rel_error_mean, rel_error_dev)   (the error the tolerance applies to),

on the yield-curve point (the mean of the interval averages after the first, docs/model.md).
In divergence the mean stress falls over the run; p_ref is the reference's mean stress over
the same window as the compared stresses (the yield-curve point's window for ``rel_error``,
the last interval for ``rel_error_last``), never a value from another time. How far the
reference itself is from converged is estimated twice: by Richardson extrapolation from the
two smallest safety factors (first order assumed, and with the order observed from the three
smallest where the differences resolve it, :func:`richardson`), and by two floors: the same
run repeated from positions scaled by 1 + p, with p = 1e-12 (round-off: the *chaos floor*)
and p = 1e-6 (a displacement of about 2e-5 diameters: the *sensitivity floor*). A dense
packing amplifies such a perturbation by 10 ... 1e4 (the contact network rearranges a little
differently), so any change of the time step moves the stresses of one experiment by about
the sensitivity floor, whatever its accuracy; differences at that level are noise, which
averages out over samples and orientations.

In the case of the sweep's N the case also bisects the accuracy limit (the largest safety
factor whose error stays under the tolerance, with every smaller one on the grid under it
too), varies the neighbour margin (cost only: the stresses must agree to round-off) and
measures the chaos floor. The other N sweep a shorter grid against their own finest run.

Every run records the flags of its experiment (:mod:`floedem.runs.checks`, the half-step check of
:mod:`floedem.runs.step_check`, :func:`floedem.runs.flags.is_flagged`); how well each separates the
runs past the tolerance is :mod:`floedem.studies.flag_quality`, the limits of the scheme and
the recommended safety factors :mod:`floedem.studies.stability`.

Wall times are the kernel's own (``wall_time_s`` of each experiment) on whatever machine ran
the study; ``steps`` is the machine-independent cost.

The study runs past the limits on purpose: its flagged runs (:mod:`floedem.runs.flags`) are kept
and marked (``flagged`` in both tables, a marker in the figure), never refused.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import warnings
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..core import EXPLICIT, IMPLICIT, SCHEMES, SolverSettings
from ..data import io
from ..analysis import richardson as stats_richardson, yield_point
from ..runs.checks import (CHATTER_THRESHOLD, ChatterWarning, SlipWarning, chatter_statistic,
                           slip_statistic)
from ..runs.experiment import Experiment, point_mean_stress, run_experiment_state
from ..runs.step_check import StepCheckWarning, half_step_check
from ..runs.stress_error import rel_error, rel_errors
from ..data.variables import STUDY_RUN, STUDY_WINDOW
from ..core.numbers import is_integer, is_real

logger = logging.getLogger(__name__)

TOLERANCE = 0.01          # the accuracy the defaults must meet (1%)
QUIET = 0.005             # errors under this must never be flagged (0.5%)
ROUNDOFF = 1e-9           # relative stress difference that counts as "agrees to round-off"

TEXT = ("kind", "scheme", "solver_tangential")  # the run variables that are strings
SOLVER_NUMBERS = ("solver_relaxation", "solver_tolerance", "solver_sweeps_mean",
                  "solver_residual_max")  # NaN for the explicit scheme


def richardson(h: Sequence[float], err: Sequence[float]) -> dict:
    """Error of the finest run h[0] from the errors err[1], err[2] of the next two safety
    factors against it (err[0] = 0), by :func:`floedem.analysis.richardson` toward h -> 0.
    First order assumed: e(h0) ~ err1 h0 / (h1 - h0). The observed order p solves
    err2 / err1 = (h2^p - h0^p) / (h1^p - h0^p) in [0.25, 4], the orders a time step's error
    can plausibly show, where the ratio allows (else NaN: the differences are at the chaos
    floor, not a power law)."""
    first = stats_richardson(h[:2], err[:2], 1.0, form="from_nearest").error
    observed = stats_richardson(h[:3], err[:3], (0.25, 4.0), form="from_nearest",
                                solver="brentq") if len(h) > 2 else None
    return dict(richardson_first_order=float(first),
                observed_order=observed.order if observed else math.nan,
                richardson_observed=observed.error if observed else math.nan)


def bisect_limit(lo: float, hi: float, bad: Callable[[float], bool], steps: int) -> tuple:
    """``steps`` halvings of the bracket (lo, hi) of a limit, ``bad(lo)`` false and ``bad(hi)``
    true: each runs the midpoint. A limit's criterion is a run that fails or not, so the
    bisection (not a root finder) is the method, and its steps are the study's budget."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if bad(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


# --------------------------------------------------------------------------------------
# one case: a safety-factor sweep at fixed kv, ratio and N
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CaseSettings:
    """What one case runs; the experiment itself is ``base`` (floedem.runs.experiment.Experiment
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
        if len(sf) < 2 or any(not (is_real(s) and s > 0) for s in sf):
            raise ValueError(f"safety_factors must be two or more positive numbers, got {sf!r}")
        if len(set(sf)) != len(sf):
            raise ValueError(f"safety_factors must be distinct, got {sf!r}")
        for m in self.margins:
            if not (is_real(m) and m > 0):
                raise ValueError(f"margins must be positive, got {self.margins!r}")
        for p in self.perturbations:
            if not (is_real(p) and 0 < p <= 1e-3):
                raise ValueError(f"perturbations must lie in (0, 1e-3], got {self.perturbations!r}")
        if not (is_integer(self.bisection_steps) and self.bisection_steps >= 0):
            raise ValueError(f"bisection_steps must be a non-negative integer, got {self.bisection_steps!r}")
        if not 0 < self.tolerance < 1:
            raise ValueError(f"tolerance must lie in (0, 1), got {self.tolerance!r}")
        w = self.step_check_windows
        if len(set(w)) != len(w) or any(not (is_real(x) and 0 < x <= 1) for x in w):
            raise ValueError(f"step_check_windows must be distinct numbers in (0, 1], got {w!r}")




def _perturbed(sample: io.Sample, rel: float) -> io.Sample:
    state = sample.state.copy()
    state.x = state.x * (1.0 + rel)
    return dataclasses.replace(sample, state=state)




def run_one(sample: io.Sample, base: dict, safety_factor: float, margin: float,
            kind: str, perturbation: float = 0.0, windows: Sequence[float] = ()) -> dict:
    """One experiment of a case, its numbers as a dict (and its interval stresses), with
    the half-step check at each of ``windows`` (fractions of an interval) besides its own."""
    exp = Experiment(**dict(base, safety_factor=float(safety_factor), margin=float(margin)))
    s = _perturbed(sample, perturbation) if perturbation else sample
    with warnings.catch_warnings():  # the study runs past the limit on purpose
        warnings.simplefilter("ignore", ChatterWarning)
        warnings.simplefilter("ignore", StepCheckWarning)
        warnings.simplefilter("ignore", SlipWarning)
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
    implicit = exp.scheme == IMPLICIT
    solver = dict(solver_max_sweeps=int(exp.solver.max_sweeps) if implicit else 0,
                  **{f"solver_{k}": float(getattr(exp.solver, k)) if implicit else math.nan
                     for k in ("relaxation", "tolerance")},
                  **{k: float(a[k]) if implicit else math.nan
                     for k in ("solver_sweeps_mean", "solver_residual_max")},
                  solver_tangential=str(exp.solver.tangential) if implicit else "")
    return dict(
        kind=kind, scheme=str(exp.scheme), **solver, slip=slip_statistic(ds), kv=float(exp.kv), ratio=exp.e_v / exp.e_c, N=int(a["n_disks"]),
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
                  for name in STUDY_WINDOW},
    )


def _deviation(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def case_dataset(runs: Sequence[dict], ref: dict, windows: Sequence[float]) -> xr.Dataset:
    """The runs of a case (:func:`run_one`'s dicts) as its dataset (dim ``run``), with their
    errors against ``ref`` (a run's dict, or the same numbers of another case's reference)."""
    data = {}
    derived = ("rel_error", "rel_error_mean", "rel_error_dev", "rel_error_last", "failing_error")
    for name, var in STUDY_RUN.items():
        if name in derived:
            continue
        values = [r.get(name, math.nan if name == "twin_difference" else 0.0) for r in runs]
        data[name] = xr.Variable(var.dims, np.array(values, dtype=object if name in TEXT else None),
                                 var.attrs)
    for name in TEXT:
        data[name] = data[name].astype(str)
    for name in ("step_check_change", "step_check_failing_change", "step_check_wall_s",
                 "twin_difference", *SOLVER_NUMBERS):
        data[name].attrs["missing"] = "allowed"  # NaN where the experiment ran without it
    mean, dev = rel_errors([r["sigma_c"] for r in runs], [r["sigma_v"] for r in runs],
                           ref["sigma_c"], ref["sigma_v"])
    for name, values in (("rel_error_mean", mean), ("rel_error_dev", dev),
                         ("rel_error", np.maximum(mean, dev))):
        data[name] = xr.Variable(("run",), values, {"units": "1", "long_name": STUDY_RUN[name].long_name})
    data["rel_error_last"] = xr.Variable(
        ("run",), rel_error([r["sigma_c_last"] for r in runs], [r["sigma_v_last"] for r in runs],
                            ref["sigma_c_last"], ref["sigma_v_last"]),
        {"units": "1", "long_name": STUDY_RUN["rel_error_last"].long_name})
    for name, var in STUDY_WINDOW.items():
        data[name] = xr.Variable(var.dims,
                                 np.array([r["_windows"][name] for r in runs], dtype=float).reshape(
                                     len(runs), len(windows)),
                                 {**var.attrs, "missing": "allowed"})
    ff = np.array([r["failing_fraction"] for r in runs])
    data["failing_error"] = xr.Variable(
        ("run",), np.abs(ff - ref["failing_fraction"]) / max(ref["failing_fraction"], 1e-300),
        {"units": "1", "long_name": STUDY_RUN["failing_error"].long_name})
    return xr.Dataset(data, coords={"window": ("window", np.array(windows, dtype=float),
                                               {"units": "1", "long_name": "window of the half-step "
                                                                           "check, of an interval"})})


def run_case(sample: io.Sample, base: dict, settings: CaseSettings) -> xr.Dataset:
    """Every run of one case; returns the case dataset (dim ``run``, case numbers as attrs).
    Each run is logged (``logging``, INFO)."""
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
        logger.info(f"{kind}: safety factor {sf:.4g}, margin {margin:g}"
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
        lo, hi = bisect_limit(lo, hi, lambda sf: err(run(sf, kind="bisection")) > settings.tolerance,
                              settings.bisection_steps)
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
            logger.warning(f"the neighbour margin changed the stresses by {margin_dev:.3g} "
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
    ds = case_dataset(runs, ref, settings.step_check_windows)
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
        scheme=EXPLICIT, solver="",
    )
    return ds


# --------------------------------------------------------------------------------------
# the implicit scheme: a safety-factor sweep at one solver setting, against the explicit
# case's reference
# --------------------------------------------------------------------------------------


def solver_label(max_sweeps, relaxation, tangential: str = "lagged") -> str:
    """An implicit solver setting in words, as the table, figure and results page name it
    (the tangentially implicit variant, ``solver.tangential: implicit``, says so)."""
    label = f"{int(max_sweeps)} sweeps, omega {float(relaxation):g}"
    return label + (", tangential implicit" if tangential == "implicit" else "")


def variant(scheme: str, tangential: str) -> str:
    """The time scheme with its tangential force: ``explicit``, ``implicit`` (the lagged
    tangential spring) or ``implicit_tangential`` (the variant); one of :data:`VARIANTS`."""
    return f"{scheme}_tangential" if scheme == IMPLICIT and tangential == "implicit" else scheme


VARIANTS = (EXPLICIT, IMPLICIT, f"{IMPLICIT}_tangential")


@dataclass(frozen=True)
class ImplicitSettings:
    """What one implicit case runs: the safety factors (of floedem.implicit_time_step) at one
    solver setting (a :class:`floedem.core.SolverSettings`, or a mapping of its fields). The
    solver never fails here (its ``fail_factor`` is infinite whatever is given): the study
    measures the error a setting gives, and a run's final residual is recorded with it."""

    safety_factors: tuple
    solver: SolverSettings
    tolerance: float = TOLERANCE
    step_check_windows: tuple = ()
    twin_perturbation: float = 0.0       # > 0: every run again from positions x (1 + it)

    def __post_init__(self):
        object.__setattr__(self, "solver", SolverSettings.of(self.solver, fail_factor=math.inf))

    def validate(self) -> None:
        CaseSettings(safety_factors=tuple(self.safety_factors), tolerance=self.tolerance,
                     step_check_windows=tuple(self.step_check_windows),
                     perturbations=(self.twin_perturbation,) if self.twin_perturbation else ()
                     ).validate()
        self.solver.validate()

    @property
    def label(self) -> str:
        """The solver setting in words, as the table and figure name it."""
        return solver_label(self.solver.max_sweeps, self.solver.relaxation,
                            self.solver.tangential)

    def experiment(self) -> dict:
        """The Experiment fields of the implicit scheme at this setting."""
        return dict(scheme=IMPLICIT, solver=self.solver)


def reference_run(case: xr.Dataset) -> dict:
    """The numbers of an explicit case's reference run (its smallest safety factor, at the
    sweep's margin, unperturbed) that the errors of another run are measured against."""
    sel = ((case["kind"].values == "sweep")
           & np.isclose(case["safety_factor"].values, float(case.attrs["reference_safety_factor"]))
           & np.isclose(case["neighbour_margin"].values, float(case.attrs["neighbour_margin"])))
    if int(sel.sum()) != 1:
        raise ValueError(f"the explicit case has {int(sel.sum())} reference runs, expected one")
    k = int(np.flatnonzero(sel)[0])
    return {name: float(case[name].values[k]) for name in
            ("sigma_c", "sigma_v", "sigma_c_last", "sigma_v_last", "failing_fraction")}


def run_implicit_case(sample: io.Sample, base: dict, settings: ImplicitSettings,
                      reference: xr.Dataset) -> xr.Dataset:
    """The implicit scheme's sweep of one case (``base``: the explicit case's experiment),
    its errors against the explicit case ``reference`` (:func:`run_case`'s dataset of the same
    kv, ratio, N, duration and interval: its converged reference run). The accuracy limit is
    the largest grid safety factor with it and every smaller one under the tolerance (no
    bisection); the floors are the explicit case's. Returns a case dataset like
    :func:`run_case`'s, with ``scheme = "implicit"`` and ``solver`` its setting in words."""
    settings.validate()
    a = reference.attrs
    want = dict(kv=float(base["kv"]), ratio=float(base["e_v"]) / float(base["e_c"]),
                N=int(sample.attrs["n_disks"]), duration=float(base["duration"]),
                interval=float(base["interval"]))
    for key, value in want.items():
        if not math.isclose(float(a[key]), value, rel_tol=1e-12):
            raise ValueError(f"the explicit reference case has {key} = {a[key]!r}, the implicit "
                             f"case {value!r}")
    if a.get("scheme", EXPLICIT) != EXPLICIT:
        raise ValueError("the reference case of an implicit case must be explicit")
    ref = reference_run(reference)
    margin0 = float(base.get("margin", 0.1))
    exp = {**base, **settings.experiment()}
    runs = []
    grid = sorted(float(sf) for sf in settings.safety_factors)
    for sf in grid:
        r = run_one(sample, exp, sf, margin0, "sweep", windows=settings.step_check_windows)
        runs.append(r)
        logger.info(f"implicit ({settings.label}): safety factor {sf:.4g}: {r['steps']} steps, "
                    f"{r['wall_s']:.2f} s, {r['solver_sweeps_mean']:.3g} sweeps per step "
                    f"(residual {r['solver_residual_max']:.3g} P*), sigma_c {r['sigma_c']:.6g}, "
                    f"sigma_v {r['sigma_v']:.6g} N/m, slip {r['slip']:.3g}, step check "
                    f"{r['step_check_change']:.3g}")
    for r in list(runs) if settings.twin_perturbation else ():  # each run's chaos floor
        t = run_one(sample, exp, r["safety_factor"], margin0, "perturbed",
                    settings.twin_perturbation)
        t["_windows"] = {k: [math.nan] * len(settings.step_check_windows) for k in t["_windows"]}
        r["twin_difference"] = t["twin_difference"] = float(
            rel_error(t["sigma_c"], t["sigma_v"], r["sigma_c"], r["sigma_v"]))
        t["stress_deviation"] = _deviation(t["_stress"], r["_stress"])
        runs.append(t)
    ds = case_dataset(runs, ref, settings.step_check_windows)
    errs = ds["rel_error"].values
    bad = [k for k in range(len(grid)) if errs[k] > settings.tolerance]
    lo = grid[bad[0] - 1] if bad and bad[0] > 0 else (math.nan if bad else grid[-1])
    hi = grid[bad[0]] if bad else math.nan
    ds.attrs.update(
        {k: a[k] for k in ("mu", "e_c", "e_v", "orientation", "seed", "chaos_floor",
                           "sensitivity_floor", "perturbations", "perturbation_safety_factor",
                           "reference_safety_factor", "reference_mean_stress",
                           "reference_sigma_dev")},
        **want, neighbour_margin=margin0, tolerance=settings.tolerance, accuracy_limit=lo,
        accuracy_limit_upper=hi, bisection_steps=0, margin_max_deviation=0.0,
        margin_agrees_to_roundoff=1, richardson_first_order=math.nan, observed_order=math.nan,
        richardson_observed=math.nan, dt_limit=float(runs[0]["dt_limit"]), scheme=IMPLICIT,
        solver=settings.label, solver_max_sweeps=int(settings.solver.max_sweeps),
        solver_relaxation=float(settings.solver.relaxation),
        solver_tolerance=float(settings.solver.tolerance),
        solver_tangential=str(settings.solver.tangential))
    return ds


# --------------------------------------------------------------------------------------
# the whole study: cases combined, the table
# --------------------------------------------------------------------------------------

CASE_ATTRS = ("kv", "ratio", "N", "reference_safety_factor", "accuracy_limit",
              "accuracy_limit_upper", "chaos_floor", "sensitivity_floor",
              "richardson_first_order", "observed_order",
              "richardson_observed", "margin_max_deviation", "margin_agrees_to_roundoff",
              "dt_limit", "duration", "interval", "reference_mean_stress", "reference_sigma_dev")

TABLE_COLUMNS = ["kv", "ratio", "N", "safety_factor", "neighbour_margin", "wall_s", "steps",
                 "rel_error_mean", "rel_error_dev", "rel_error", "step_check_change", "flagged",
                 "scheme", "solver_max_sweeps", "solver_relaxation", "solver_tolerance",
                 "solver_sweeps_mean", "solver_residual_max", "solver_tangential"]


def _scheme_of(case: xr.Dataset) -> str:
    return str(case.attrs.get("scheme", EXPLICIT))


def _with_scheme(case: xr.Dataset) -> xr.Dataset:
    """A case written before the study had a scheme (explicit, no solver, no slip count) or
    before the tangentially implicit variant (its implicit runs lagged)."""
    n = case.sizes["run"]
    new = {}
    if "scheme" not in case:
        new = {"scheme": np.full(n, EXPLICIT), "solver_max_sweeps": np.zeros(n, dtype=int),
               "slip": np.zeros(n), **{name: np.full(n, math.nan) for name in SOLVER_NUMBERS}}
    if "solver_tangential" not in case:
        scheme = new["scheme"] if "scheme" in new else case["scheme"].values
        new["solver_tangential"] = np.where(scheme == IMPLICIT, "lagged", "")
    if "twin_difference" not in case:  # before the twins
        new["twin_difference"] = np.full(n, math.nan)
    return case.assign({name: xr.Variable(("run",), v, {**STUDY_RUN[name].attrs, "missing": "allowed"})
                        for name, v in new.items()})


def combine(cases: Sequence[xr.Dataset], main_n: int) -> xr.Dataset:
    """Every case in one dataset: runs along ``run`` (with ``case`` the index of their case),
    the case numbers along ``case``; ``main_n`` is the N of the full sweep."""
    if not cases:
        raise ValueError("no cases to combine")
    parts = [_with_scheme(c).assign(case_index=("run", np.full(c.sizes["run"], k)))
             for k, c in enumerate(cases)]
    ds = xr.concat(parts, dim="run", data_vars="all", coords="minimal", compat="override",
                   combine_attrs="drop")
    for name in TEXT:  # a case file's string width (its encoding) must not cut the others'
        ds[name].encoding.pop("dtype", None)
    for name, var in ds.variables.items():  # combine_attrs="drop" drops the variables' too
        if not var.attrs:
            var.attrs.update(next((p[name].attrs for p in parts if name in p.variables), {}))
    ds["case_index"].attrs.update(units="1", long_name="index of the run's case (dim case)")
    for name in CASE_ATTRS:
        ds[f"case_{name}"] = xr.Variable(
            ("case",), np.array([float(c.attrs[name]) for c in cases]),
            {"units": "1", "long_name": f"case {name.replace('_', ' ')}", "missing": "allowed"})
    ds["case_scheme"] = xr.Variable(("case",), np.array([_scheme_of(c) for c in cases], dtype=str),
                                    {"units": "1", "long_name": "case time scheme"})
    ds["case_solver"] = xr.Variable(("case",), np.array([str(c.attrs.get("solver", ""))
                                                         for c in cases], dtype=str),
                                    {"units": "1", "long_name": "case solver setting (implicit)"})
    keep = ("mu", "e_c", "orientation", "seed", "neighbour_margin", "tolerance",
            "perturbation_safety_factor", "bisection_steps")
    first = next((c for c in cases if _scheme_of(c) == EXPLICIT), cases[0])
    ds.attrs.update({k: first.attrs[k] for k in keep})
    ds.attrs["perturbations"] = max((c.attrs["perturbations"] for c in cases), key=np.size)
    ds.attrs.update(chatter_threshold=CHATTER_THRESHOLD, roundoff=ROUNDOFF, main_N=int(main_n),
                    quiet=QUIET)
    ds.attrs.update(io.provenance())
    for name in ("chaos_floor", "sensitivity_floor", "rel_error_last", *SOLVER_NUMBERS):
        if name in ds:
            ds[name].attrs["missing"] = "allowed"
    return ds


def table(ds: xr.Dataset) -> pd.DataFrame:
    """results/tables/runtime_vs_error.csv: one row per setting (perturbed runs left out):
    the errors of :func:`rel_errors` (``rel_error`` their larger), the half-step check's
    change and the experiment's ``flagged``."""
    ds = _with_scheme(ds)
    df = pd.DataFrame({c: ds[c].values for c in TABLE_COLUMNS if c != "flagged"})
    df["flagged"] = run_flagged(ds)
    df = df[ds["kind"].values != "perturbed"]
    df["N"] = df["N"].astype(int)
    df["steps"] = df["steps"].astype(int)
    df["solver_max_sweeps"] = pd.array([int(n) if s == IMPLICIT else pd.NA for n, s in
                                        zip(df["solver_max_sweeps"], df["scheme"])], dtype="Int64")
    df["_scheme"] = [VARIANTS.index(variant(s, t))
                     for s, t in zip(df["scheme"], df["solver_tangential"])]
    keys = ["_scheme", "kv", "ratio", "N", "solver_max_sweeps", "solver_relaxation",
            "safety_factor", "neighbour_margin"]
    df = df.sort_values(keys, ascending=[True, True, False, True, True, True, True, True],
                        kind="stable")
    return df[TABLE_COLUMNS].reset_index(drop=True)


def run_flagged(ds: xr.Dataset) -> np.ndarray:
    """Per run of the combined study: the experiment's ``flagged`` (floedem.runs.flags.is_flagged)."""
    if "flagged" not in ds:
        raise ValueError("the study records no flags (made by an older floedem): rebuild it "
                         "(snakemake -j2 benchmarks)")
    return ds["flagged"].values.astype(bool)


def runs_frame(ds: xr.Dataset, scheme: Optional[str] = None) -> pd.DataFrame:
    """Every run of the combined study as a table, with its case's numbers beside it; only
    the runs of ``scheme`` where given."""
    ds = _with_scheme(ds)
    df = pd.DataFrame({name: ds[name].values for name in ds.data_vars if ds[name].dims == ("run",)})
    df["flagged"] = run_flagged(ds)
    cases = cases_frame(ds)
    for name in ("accuracy_limit", "accuracy_limit_upper", "reference_safety_factor", "solver"):
        df[f"case_{name}"] = cases[name].values[df["case_index"].values]
    return df if scheme is None else df[df["scheme"] == scheme].reset_index(drop=True)


def cases_frame(ds: xr.Dataset, scheme: Optional[str] = None) -> pd.DataFrame:
    """The case numbers (:data:`CASE_ATTRS`, ``scheme`` and ``solver``), one row per case;
    only the cases of ``scheme`` where given."""
    df = pd.DataFrame({name: ds[f"case_{name}"].values for name in CASE_ATTRS})
    n = len(df)
    df["scheme"] = ds["case_scheme"].values if "case_scheme" in ds else np.full(n, EXPLICIT)
    df["solver"] = ds["case_solver"].values if "case_solver" in ds else np.full(n, "")
    return df if scheme is None else df[df["scheme"] == scheme].reset_index(drop=True)
