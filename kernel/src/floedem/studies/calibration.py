"""Calibration of the densest state (docs/model.md section 8): the one published value, the deviatoric
principal stress of mu = 0.5, kv = 100 in pure shear (6.9 P*/m^2), against the preparation's
stop criterion ``stop_pressure`` (one for every mu); and the sensitivity of the experiment
stresses to the preparation's choices.

A *variant* is the default preparation with one parameter changed, named ``<parameter>=<value>``
(``compaction_mu=own``: compacting with the sample's own friction, the old choice). For each
variant and seed the sample is prepared in memory (fill, compact, relax) and run in pure shear
(both orientations) and in isotropic convergence.

The calibration: a scan of ``stop_pressure`` near the target; a polynomial of low degree in
``stop_pressure`` fitted through the scan's means (least squares), required to be monotone over
the scan; its root at the target (``scipy.optimize.brentq`` inside the scan); the root rounded to
``significant_digits`` significant digits (the chosen value, what the config holds); and a
confirmation, the same samples prepared and sheared at the chosen value. The confirmation meets
the tolerance when its mean is within ``max(tolerance, se / target)`` of the target (relative),
``se`` the standard error of its mean over the seeds x orientations.

Each variant file keeps the flags of every run it made (:func:`floedem.runs.flags.run_records`); a
variant with a flagged run is refused by :func:`summarize` (the fit and the tables), unless
allowed, and then marked ``flagged`` in both tables (the root where a scan variant is).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time as _time
from typing import Callable, Optional

import numpy as np
import pandas as pd
import xarray as xr
from numpy.polynomial import Polynomial
from scipy.optimize import brentq

from ..data import io
from ..runs import samples
from ..analysis import yield_point
from ..runs.flags import Advice, run_records, variant_runs
from ..runs.experiment import Experiment, run_experiment

OWN = "own"                         # variant value: compaction_mu null, the sample's own friction
OWN_WORDS = (OWN, "none", "null")   # accepted spellings of it in a variant name
ORIENTATIONS = ("x", "y")

logger = logging.getLogger(__name__)


# --------------------------------------------------------------------------------------
# variants
# --------------------------------------------------------------------------------------

def variant_name(parameter: str, value) -> str:
    """``<parameter>=<value>`` with the value written by ``%g``; None (or "own") for
    ``compaction_mu`` is ``compaction_mu=own``."""
    if value is None or (isinstance(value, str) and value.lower() in OWN_WORDS):
        if parameter != "compaction_mu":
            raise ValueError(f"calibration: only compaction_mu may be {value!r} (the sample's own "
                             f"friction), not {parameter}")
        return f"{parameter}={OWN}"
    return f"{parameter}={float(value):g}"


def parse_variant(name: str) -> tuple[str, Optional[float]]:
    """(parameter, value) of a variant name; the value None means the sample's own friction
    (``compaction_mu=own``, ``=none`` or ``=null``)."""
    parameter, sep, text = name.partition("=")
    fields = {f.name: f for f in dataclasses.fields(samples.Preparation)}
    if not sep or parameter not in fields:
        raise ValueError(f"calibration variant {name!r}: not <preparation parameter>=<value> "
                         f"(parameters: {sorted(fields)})")
    if text.lower() in OWN_WORDS:
        if parameter != "compaction_mu":
            raise ValueError(f"calibration variant {name!r}: only compaction_mu may be {text!r}")
        return parameter, None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"calibration variant {name!r}: {text!r} is not a number") from None
    if isinstance(fields[parameter].default, int) and value.is_integer():
        value = int(value)
    return parameter, value


def variant_preparation(base: dict, name: str) -> dict:
    """The preparation config of a variant: ``base`` with the variant's one change."""
    parameter, value = parse_variant(name)
    return {**base, parameter: value}


def run_variant(prep: samples.Preparation, mu: float, seeds, exp: Experiment,
                start: Optional[Callable[[io.Sample], io.Sample]] = None) -> xr.Dataset:
    """Prepare each seed's sample and measure it: the pure-shear deviatoric principal stress
    per orientation (with its normal and tangential parts, as Table 1 measures them), the
    isotropic pressure, and the sample's density, contacts and overlaps; and the flags of each
    run (:func:`floedem.runs.flags.run_records`: per seed, pure shear in each orientation, then
    isotropic convergence). ``start``, where given, makes the sample the experiments start
    from out of the prepared one (a reading of the model, :mod:`floedem.studies.readings`)."""
    per_seed, dev = [], {k: [] for k in ("", "_normal", "_tangential")}
    experiments = []
    for seed in seeds:
        t0 = _time.perf_counter()
        sample = samples.prepare(prep, mu, seed)
        if start is not None:
            sample = start(sample)
        shear = [run_experiment(sample, dataclasses.replace(exp, e_v=-exp.e_c, orientation=o))
                 for o in ORIENTATIONS]
        points = [yield_point(ds) for ds in shear]
        for part in dev:
            dev[part].append([p[f"sigma_dev{part}"] / exp.pstar for p in points])
        iso_run = run_experiment(sample, dataclasses.replace(exp, e_v=exp.e_c))
        experiments += [*shear, iso_run]
        iso = yield_point(iso_run)
        a = sample.attrs
        per_seed.append(dict(
            pressure_isotropic=float(0.5 * (iso["sigma_c"] + iso["sigma_v"]) / exp.pstar),
            area_fraction=a["area_fraction"], coordination=float(a["coordination"]),
            coordination_no_rattlers=float(a["coordination_no_rattlers"]),
            n_rattlers=int(a["n_rattlers"]), overlap_mean=a["overlap_mean"],
            overlap_max=a["overlap_max"], wall_time_s=_time.perf_counter() - t0))
        logger.info(f"seed {seed}: deviatoric stress {np.mean(dev[''][-1]):.3f} P*/m^2 (x {dev[''][-1][0]:.3f}, "
            f"y {dev[''][-1][1]:.3f}), area fraction {a['area_fraction']:.4f}, coordination "
            f"{float(a['coordination']):.3f}, mean overlap {a['overlap_mean']:.4f} d")
    out = xr.Dataset.from_dataframe(pd.DataFrame(per_seed, index=pd.Index(list(seeds), name="seed")))
    out = out.assign_coords(orientation=list(ORIENTATIONS))
    for part, values in dev.items():
        out[f"dev_pure_shear{part}"] = (("seed", "orientation"), np.array(values))
    units = dict(pressure_isotropic="P* m-2", wall_time_s="s")
    long_names = {"dev_pure_shear": "pure-shear deviatoric principal stress",
                  "dev_pure_shear_normal": "its part from normal contact forces",
                  "dev_pure_shear_tangential": "its part from tangential contact forces"}
    for name in out.data_vars:
        out[name].attrs.update(units="P* m-2" if name in long_names else units.get(name, "1"),
                               long_name=long_names.get(name, name.replace("_", " ")))
    out.attrs.update({f"prep_{k}": samples.attr_value(v)
                      for k, v in dataclasses.asdict(prep).items()})
    out.attrs.update(mu=mu, kv=exp.kv, e_c=exp.e_c, duration=exp.duration, interval=exp.interval)
    out.attrs.update(io.provenance())
    return xr.merge([out, run_records(experiments)], combine_attrs="override")


# --------------------------------------------------------------------------------------
# summary, fit, tolerance
# --------------------------------------------------------------------------------------

def summarize(variants: dict, target: float, overlap_limit: float, allow_flagged: bool = False,
              advice: Optional[Advice] = None) -> pd.DataFrame:
    """One row per variant (name -> dataset): the pure-shear deviatoric stress as its mean,
    standard deviation and standard error of the mean over every seed and orientation
    (``n_runs`` values); the other quantities as means (and spreads) over seeds; ``flagged``
    where a run of the variant is. Flagged runs are refused
    (:class:`~floedem.runs.flags.FlaggedRunsError`, ``advice`` names the fix) unless
    ``allow_flagged``."""
    marked = variant_runs(variants, allow_flagged, "calibration", advice)
    rows = []
    for name, ds in variants.items():
        parameter, value = parse_variant(name)
        row = dict(variant=name, parameter=parameter, value=np.nan if value is None else float(value))
        runs = ds["dev_pure_shear"].values.ravel()
        n = runs.size
        row["dev_pure_shear"] = float(runs.mean())
        row["dev_pure_shear_std"] = float(runs.std(ddof=1)) if n > 1 else 0.0
        row["dev_pure_shear_se"] = row["dev_pure_shear_std"] / math.sqrt(n)
        for part in ("normal", "tangential"):
            row[f"dev_pure_shear_{part}"] = float(ds[f"dev_pure_shear_{part}"].mean())
        row["pressure_isotropic"] = float(ds["pressure_isotropic"].mean())
        row["pressure_isotropic_std"] = (float(ds["pressure_isotropic"].std(ddof=1))
                                         if ds.sizes["seed"] > 1 else 0.0)
        for v in ("area_fraction", "coordination", "coordination_no_rattlers", "overlap_mean",
                  "overlap_max"):
            row[v] = float(ds[v].mean())
        row["n_seeds"] = int(ds.sizes["seed"])
        row["n_runs"] = int(n)
        row["sensible"] = bool(row["overlap_mean"] <= overlap_limit)
        row["misfit"] = row["dev_pure_shear"] / target - 1.0
        row["flagged"] = marked[name]
        rows.append(row)
    return pd.DataFrame(rows)


def round_significant(x: float, digits: int) -> float:
    """``x`` to ``digits`` significant digits, as a person would write it in the config."""
    if not (isinstance(digits, int) and digits >= 1):
        raise ValueError(f"calibration.significant_digits must be an integer >= 1, got {digits!r}")
    return float(f"{x:.{digits}g}")


def fit_root(stop_pressure, dev, target: float, degree: int, digits: int) -> dict:
    """The polynomial of ``degree`` through the scan (least squares), its root at ``target``
    inside the scan (brentq) and that root rounded to ``digits`` significant digits.

    Returns ``degree``, ``coefficients`` (power basis in stop_pressure, lowest first),
    ``scan_min``, ``scan_max``, ``target``, ``root``, ``chosen``, ``rms`` (of the residuals).
    Errors name what to change: too few scan points, a fit that is not monotone, a target
    outside the fitted range of the scan."""
    x, y = np.asarray(stop_pressure, dtype=float), np.asarray(dev, dtype=float)
    if not (isinstance(degree, int) and degree >= 1):
        raise ValueError(f"calibration.fit_degree must be an integer >= 1, got {degree!r}")
    if np.unique(x).size <= degree:
        raise ValueError(f"calibration: a fit of degree {degree} needs more than {degree} distinct "
                         f"stop_pressure values, the scan has {np.unique(x).size}")
    poly = Polynomial.fit(x, y, degree).convert()
    lo, hi = float(x.min()), float(x.max())
    grid = poly(np.linspace(lo, hi, 401))
    step = np.diff(grid)
    if not (np.all(step > 0) or np.all(step < 0)):
        raise ValueError(f"calibration: the fit of degree {degree} through the scan is not "
                         f"monotone in stop_pressure over [{lo:g}, {hi:g}]: lower "
                         f"calibration.fit_degree or scan more points")
    f_lo, f_hi = float(poly(lo)) - target, float(poly(hi)) - target
    if f_lo * f_hi > 0:
        raise ValueError(f"calibration: the target {target:g} lies outside the fitted range "
                         f"{poly(lo):.4g} .. {poly(hi):.4g} of the scan stop_pressure = "
                         f"{lo:g} .. {hi:g}: extend calibration.stop_pressure")
    root = lo if f_lo == 0 else hi if f_hi == 0 else brentq(lambda s: poly(s) - target, lo, hi,
                                                            xtol=1e-12, rtol=1e-12)
    return dict(degree=degree, coefficients=[float(c) for c in poly.coef], scan_min=lo,
                scan_max=hi, target=float(target), root=float(root),
                chosen=round_significant(float(root), digits),
                rms=float(np.sqrt(np.mean((poly(x) - y) ** 2))))


def evaluate_fit(fit: dict, stop_pressure) -> np.ndarray:
    return Polynomial(fit["coefficients"])(np.asarray(stop_pressure, dtype=float))


def tolerance_band(target: float, se: float, tolerance: float) -> float:
    """The relative tolerance the confirmation must meet: ``tolerance``, or the standard error
    relative to the target where that is larger."""
    return max(float(tolerance), float(se) / float(target))


def meets_tolerance(mean: float, se: float, target: float, tolerance: float) -> bool:
    return abs(mean / target - 1.0) <= tolerance_band(target, se, tolerance)


# --------------------------------------------------------------------------------------
# the calibration table and its check
# --------------------------------------------------------------------------------------

TABLE_COLUMNS = ("role", "variant", "stop_pressure", "dev_pure_shear", "dev_pure_shear_std",
                 "dev_pure_shear_se", "n_runs", "fitted", "misfit", "tolerance", "meets_tolerance",
                 "area_fraction", "coordination", "overlap_mean", "overlap_max", "sensible",
                 "config_stop_pressure", "flagged")


def calibration_table(summary: pd.DataFrame, scan: list, confirmation: str, fit: dict,
                      tolerance: float, configured: float) -> pd.DataFrame:
    """The rows of results/calibration/calibration.csv: the scan (``role`` scan, with the
    fitted curve at each point), the fitted root (``root``, unrounded) and the confirmation at
    the chosen (rounded) value (``confirmation``: its mean, std, standard error, misfit, the
    tolerance it must meet, whether it does, and the value the config holds); where the
    config holds another value and the summary has its run, that run as ``configured``, with
    its own tolerance test (:func:`calibration_problems`); ``flagged`` where a run of the
    variant is (the root: where a run of the scan is)."""
    by = summary.set_index("variant")
    keep = ["dev_pure_shear", "dev_pure_shear_std", "dev_pure_shear_se", "n_runs", "misfit",
            "area_fraction", "coordination", "overlap_mean", "overlap_max", "sensible", "flagged"]
    rows = []
    for name in scan:
        r = by.loc[name]
        rows.append(dict(role="scan", variant=name, stop_pressure=r.value,
                         fitted=float(evaluate_fit(fit, r.value)), **{k: r[k] for k in keep}))
    rows.append(dict(role="root", stop_pressure=fit["root"], fitted=fit["target"],
                     flagged=any(r["flagged"] for r in rows)))
    r = by.loc[confirmation]
    if r.parameter != "stop_pressure" or r.value != fit["chosen"]:
        raise ValueError(f"calibration: the confirmation {confirmation!r} is not at the chosen "
                         f"stop_pressure = {fit['chosen']:g}")

    def tested(role: str, name: str, value: float) -> dict:
        """A run at one stop_pressure with its tolerance test against the target."""
        r = by.loc[name]
        return dict(role=role, variant=name, stop_pressure=value,
                    fitted=float(evaluate_fit(fit, value)),
                    tolerance=tolerance_band(fit["target"], r.dev_pure_shear_se, tolerance),
                    meets_tolerance=meets_tolerance(r.dev_pure_shear, r.dev_pure_shear_se,
                                                    fit["target"], tolerance),
                    config_stop_pressure=float(configured), **{k: r[k] for k in keep})

    rows.append(tested("confirmation", confirmation, fit["chosen"]))
    own = variant_name("stop_pressure", configured)
    if float(configured) != fit["chosen"] and own in by.index:
        rows.append(tested("configured", own, float(configured)))
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def calibration_problems(table: pd.DataFrame, configured: float) -> list:
    """What is wrong with a calibration (empty when it holds): the config holds another value
    than the chosen one and that value's own run (the ``configured`` row) misses the tolerance
    or is not in the table, the confirmation misses the tolerance, or its samples are not
    physically sensible (mean overlap above the limit). A configured value whose own run is
    within the tolerance stays, although the root has moved past its last digit (a change
    elsewhere, such as the experiments' scheme, moves the root by its noise; recalibrating
    then would change every sample for nothing the tolerance can see)."""
    c = table[table.role == "confirmation"]
    if len(c) != 1:
        raise ValueError(f"calibration table: expected one confirmation row, got {len(c)}")
    c = c.iloc[0]
    own = table[(table.role == "configured") & (table.stop_pressure == float(configured))]
    kept = len(own) == 1 and bool(own.iloc[0].meets_tolerance) and bool(own.iloc[0].sensible)
    out = []
    if float(configured) != float(c.stop_pressure) and not kept:
        out.append(f"config/config.yaml has preparation.stop_pressure = {float(configured):g}, but "
                   f"the calibration chose {c.stop_pressure:g} (root {float(table[table.role == 'root'].stop_pressure.iloc[0]):.6g}): "
                   f"set stop_pressure: {c.stop_pressure:g} by hand and run again"
                   + (f" (its own run gives {own.iloc[0].dev_pure_shear:.3f} P*/m^2, misfit "
                      f"{100 * own.iloc[0].misfit:+.2f}%, outside the tolerance)" if len(own) else ""))
    if not bool(c.meets_tolerance):
        out.append(f"the confirmation at stop_pressure = {c.stop_pressure:g} gives "
                   f"{c.dev_pure_shear:.3f} +- {c.dev_pure_shear_se:.3f} P*/m^2 (standard error), "
                   f"misfit {100 * c.misfit:+.2f}%, outside the tolerance of +-{100 * c.tolerance:.2f}%")
    if not bool(c.sensible):
        out.append(f"the samples at stop_pressure = {c.stop_pressure:g} are not physically "
                   f"sensible: mean overlap {c.overlap_mean:.4f} d above calibration.overlap_limit")
    return out


def check_calibration(table: pd.DataFrame, configured: float, enforce: bool = True) -> None:
    """Raise a ValueError naming every problem of :func:`calibration_problems`; with
    ``enforce`` false (a programme too small to calibrate, like config/quick.yaml) log them
    instead."""
    problems = calibration_problems(table, configured)
    c = table[table.role == "confirmation"].iloc[0]
    logger.info(f"chosen stop_pressure {c.stop_pressure:g}: {c.dev_pure_shear:.3f} +- "
        f"{c.dev_pure_shear_se:.3f} P*/m^2, misfit {100 * c.misfit:+.2f}% (tolerance "
        f"+-{100 * c.tolerance:.2f}%), mean overlap {c.overlap_mean:.4f} d; config has "
        f"{float(configured):g}")
    own = table[table.role == "configured"]
    if len(own) and not problems:
        o = own.iloc[0]
        logger.info(f"the configured stop_pressure {o.stop_pressure:g} stays: its own run gives "
                    f"{o.dev_pure_shear:.3f} +- {o.dev_pure_shear_se:.3f} P*/m^2, misfit "
                    f"{100 * o.misfit:+.2f}%, within the tolerance")
    if problems and enforce:
        raise ValueError("calibration fails: " + "; ".join(problems))
    for p in problems:
        logger.warning(f"not enforced (calibration.enforce is false): {p}")
