"""The tables of the yield curves (``results/tables/``, rule ``tables``), stresses in
P*/m^2: Table 1 (:func:`table1`), the fits of every curve (:func:`yield_fits`), the size
check (:func:`size_check`), the point against the last interval (:func:`point_vs_last`) and
where the divergent curves end (:func:`divergence_intercepts`); each ``write_*`` writes its
CSV atomically with exactly the columns named beside it."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..data.io import write_csv_atomic
from .comparison import analyse_curve, fit_comparison
from .curves import curve_flagged, curve_points, nanstat, point_flags
from .intercepts import axis_intercepts

TABLE1_COLUMNS = ("mu", "sigma1_dev_normal", "sigma1_dev_tangential", "sigma1_dev_total",
                  "sigma1_dev_total_std", "n_runs", "flagged")
YIELD_FITS_COLUMNS = ("set", "curve", "ellipse_P", "ellipse_aspect_ratio",
                      "ellipse_aspect_ratio_std", "fit_rms", "teardrop_rms", "lens_rms",
                      "max_normality_deviation_deg", "mean_normality_deviation_deg",
                      "n_points", "fit_n_params", "teardrop_n_params", "lens_n_params",
                      "teardrop_fit_P", "teardrop_fit_rms", "teardrop_fit_n_params",
                      "lens_fit_P", "lens_fit_rms", "lens_fit_n_params",
                      "ellipse_aic", "teardrop_fit_aic", "lens_fit_aic", "flagged")


def table1(yc: xr.Dataset, e_c: float = 0.02, e_v: float = -0.02,
           kv: float = 100.0) -> pd.DataFrame:
    """Table 1 (docs/model.md, section 10): the deviatoric principal stress in pure shear
    (e_c, e_v) at ``kv``, one row per mu, split into normal- and tangential-force parts, in
    P*/m^2; std over samples and orientations (ddof=1); n_runs the number of runs averaged;
    flagged: a flagged run is among them."""
    ps = float(yc.attrs["pstar"])
    r = round(e_v / e_c, 9)
    hit = np.isclose(yc["ratio"].values, r)
    if not np.any(hit):
        raise ValueError(f"no strain-rate ratio {r} in set {yc.attrs['set']!r}")
    at = yc.isel(ratio=int(np.argmax(hit)))
    marks = point_flags(yc)[:, int(np.argmax(hit))]
    rows = []
    for c in range(yc.sizes["curve"]):
        row = at.isel(curve=c)
        if not np.isclose(float(row["kv"]), kv) or int(row["n_runs"]) == 0:
            continue
        if not np.isclose(float(row["e_c"]), e_c, rtol=1e-6):
            continue
        rows.append({"mu": float(row["mu"]),
                     "sigma1_dev_normal": float(row["sigma_dev_normal"]) / ps,
                     "sigma1_dev_tangential": float(row["sigma_dev_tangential"]) / ps,
                     "sigma1_dev_total": float(row["sigma_dev"]) / ps,
                     "sigma1_dev_total_std": float(row["sigma_dev_std"]) / ps,
                     "n_runs": int(row["n_runs"]), "flagged": bool(marks[c])})
    if not rows:
        raise ValueError(f"no curve at kv = {kv} and e_c = {e_c} in set {yc.attrs['set']!r}")
    return pd.DataFrame(rows, columns=list(TABLE1_COLUMNS)).sort_values("mu", ignore_index=True)


def write_table1(yc: xr.Dataset, path, **kw) -> Path:
    """Write :func:`table1` as CSV with exactly :data:`TABLE1_COLUMNS`."""
    return write_csv_atomic(table1(yc, **kw), path)


def yield_fits(yield_curves: Sequence[xr.Dataset], n_boot: int = 200, seed: int = 0,
               method: str = "neighbours") -> pd.DataFrame:
    """One row per curve of every set given (docs/model.md, section 10), stresses in P*/m^2:
    ``ellipse_P``, ``ellipse_aspect_ratio`` (fit), ``ellipse_aspect_ratio_std`` (bootstrap
    over runs), ``fit_rms`` (rms orthogonal distance to the fitted ellipse),
    ``teardrop_rms``, ``lens_rms`` (same measure, P from the measured isotropic point), the
    absolute deviation from the normal flow rule, max and mean over the points, and the
    comparison on equal terms of :func:`fit_comparison` (fitted teardrop and lens sizes,
    parameter counts, Akaike's criterion); ``flagged``: a flagged run contributes to the
    curve."""
    rows = []
    for yc in yield_curves:
        for curve in yc["curve"].values:
            a = analyse_curve(yc, str(curve), n_boot=n_boot, seed=seed, method=method)
            rows.append({"set": a.set, "curve": a.curve,
                         "ellipse_P": a.fit.P if a.fit else math.nan,
                         "ellipse_aspect_ratio": a.fit.e if a.fit else math.nan,
                         "ellipse_aspect_ratio_std": a.e_std,
                         "fit_rms": a.fit.rms if a.fit else math.nan,
                         "teardrop_rms": a.zr_rms["teardrop"], "lens_rms": a.zr_rms["lens"],
                         "max_normality_deviation_deg": a.max_normality,
                         "mean_normality_deviation_deg": a.mean_normality,
                         **fit_comparison(a), "flagged": curve_flagged(yc, str(curve))})
    return pd.DataFrame(rows, columns=list(YIELD_FITS_COLUMNS))


def write_yield_fits(yield_curves: Sequence[xr.Dataset], path, **kw) -> Path:
    """Write :func:`yield_fits` as CSV with exactly :data:`YIELD_FITS_COLUMNS`."""
    return write_csv_atomic(yield_fits(yield_curves, **kw), path)


def per_sample(raw: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """(ratio, run) -> (ratio, sample): the mean over the orientations of each seed."""
    u = np.unique(seeds[seeds >= 0])
    return np.stack([nanstat(raw[:, seeds == s], "mean") for s in u], axis=1) \
        if u.size else np.empty((raw.shape[0], 0))


def size_check(yc: xr.Dataset, normal: str = "size=normal",
               doubled: str = "size=doubled") -> pd.DataFrame:
    """The size check (docs/model.md, section 9): per strain-rate ratio, the normal-CA
    samples (each the mean of its two orientations) give mean, min, max and std (ddof=1) of
    sigma_c and sigma_v; the doubled CA gives its mean over runs; ``*_within_spread`` is
    min <= doubled <= max and ``within_spread`` holds for both stresses; ``flagged``: a
    flagged run of either cell at that ratio. Stresses in P*/m^2."""
    ps = float(yc.attrs["pstar"])
    rows = []
    n = yc.sel(curve=normal)
    d = yc.sel(curve=doubled)
    marks = point_flags(yc)
    labels = list(np.asarray(yc["curve"].values).astype(str))
    marked = marks[labels.index(normal)] | marks[labels.index(doubled)]
    seeds = n["seed"].values
    for r in range(yc.sizes["ratio"]):
        if int(n["n_runs"][r]) == 0 or int(d["n_runs"][r]) == 0:
            continue
        row = {"ratio": float(yc["ratio"][r]), "e_c": float(n["e_c"][r]), "e_v": float(n["e_v"][r])}
        within = True
        for s in ("sigma_c", "sigma_v"):
            per = per_sample(n[f"{s}_raw"].values[r:r + 1], seeds)[0] / ps
            per = per[np.isfinite(per)]
            dbl = float(d[s][r]) / ps
            lo, hi = float(per.min()), float(per.max())
            ok = bool(lo <= dbl <= hi)
            within &= ok
            row.update({f"{s}_normal_mean": float(per.mean()), f"{s}_normal_min": lo,
                        f"{s}_normal_max": hi,
                        f"{s}_normal_std": float(per.std(ddof=1)) if per.size > 1 else math.nan,
                        f"{s}_doubled": dbl, f"{s}_within_spread": ok})
        row.update({"within_spread": within, "n_normal_samples": int(per.size),
                    "n_doubled_runs": int(d["n_runs"][r]), "flagged": bool(marked[r])})
        rows.append(row)
    return pd.DataFrame(rows)


SIZE_CHECK_COLUMNS = ("ratio", "e_c", "e_v",
                      *(f"{s}_{k}" for s in ("sigma_c", "sigma_v")
                        for k in ("normal_mean", "normal_min", "normal_max", "normal_std",
                                  "doubled", "within_spread")),
                      "within_spread", "n_normal_samples", "n_doubled_runs", "flagged")


def write_size_check(yc: xr.Dataset, path, **kw) -> Path:
    """Write :func:`size_check` as CSV with :data:`SIZE_CHECK_COLUMNS`."""
    return write_csv_atomic(size_check(yc, **kw).reindex(columns=list(SIZE_CHECK_COLUMNS)), path)


def size_check_verdict(table: pd.DataFrame) -> str:
    """One line: at how many strain-rate ratios the doubled CA lies within the spread."""
    k, n = int(table["within_spread"].sum()), len(table)
    return (f"doubled CA within the normal-CA range at {k} of {n} ratios"
            + ("" if k == n else f" ({n - k} outside)"))


def divergence_intercepts(yc: xr.Dataset, origin_tolerance: float = 0.05) -> pd.DataFrame:
    """:func:`axis_intercepts` of every curve of ``yc``, stresses in P*/m^2."""
    rows = []
    for curve in yc["curve"].values:
        cp = curve_points(yc, str(curve))
        rows.append({"set": yc.attrs["set"], "curve": str(curve),
                     **axis_intercepts(cp.sigma_c, cp.sigma_v, cp.ratio, origin_tolerance),
                     "flagged": curve_flagged(yc, str(curve))})
    return pd.DataFrame(rows)


def point_vs_last(yc: xr.Dataset) -> pd.DataFrame:
    """How much the yield-curve point differs from the last interval alone, per
    (curve, ratio), in P*/m^2 and relative to the point; ``flagged``: a flagged run
    contributes to the point."""
    ps = float(yc.attrs["pstar"])
    marks = point_flags(yc)
    rows = []
    for c in range(yc.sizes["curve"]):
        for r in range(yc.sizes["ratio"]):
            x = yc.isel(curve=c, ratio=r)
            if int(x["n_runs"]) == 0:
                continue
            row = {"set": yc.attrs["set"], "curve": str(x["curve"].values),
                   "ratio": float(x["ratio"])}
            for s in ("sigma_c", "sigma_v"):
                point, diff = float(x[s]) / ps, float(x[f"{s}_minus_last"]) / ps
                row.update({s: point, f"{s}_last": float(x[f"{s}_last"]) / ps,
                            f"{s}_minus_last": diff,
                            f"{s}_relative_difference": diff / point if point else math.nan})
            row["flagged"] = bool(marks[c, r])
            rows.append(row)
    return pd.DataFrame(rows)


def write_point_vs_last(yc: xr.Dataset, path) -> Path:
    """CSV of :func:`point_vs_last`."""
    return write_csv_atomic(point_vs_last(yc), path)


def write_divergence_intercepts(yc: xr.Dataset, path) -> Path:
    """CSV of :func:`divergence_intercepts`."""
    return write_csv_atomic(divergence_intercepts(yc), path)
