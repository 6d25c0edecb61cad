"""The fits of every curve of a set with their uncertainty over samples (a campaign's
``fits.csv``, docs/running.md): Hibler's ellipse (aspect ratio e and strength P), the
Rothrock-type teardrop and lens with fitted size, the deviation of the strain rate from the
normal flow rule, and the pure-shear strength, each of the curve averaged over every run and
its standard error over the samples, from the same fit of each sample's own curve (the mean
of its orientations): std(ddof=1) / sqrt(n) over the samples (:func:`mean_se`), NaN with one
sample. Stresses in P*/m^2, angles in degrees."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import xarray as xr

from ..data.variables import POINT
from .comparison import analyse_curve
from .curves import curve_flagged, nanstat
from .statistics import mean_se

# each fitted quantity: (column, its value from a CurveAnalysis)
QUANTITIES = {
    "ellipse_e": lambda a: a.fit.e if a.fit else math.nan,
    "ellipse_P": lambda a: a.fit.P if a.fit else math.nan,
    "ellipse_rms": lambda a: a.fit.rms if a.fit else math.nan,
    "isotropic_P": lambda a: a.P_measured,
    "pure_shear_strength": lambda a: _pure_shear(a),
    "teardrop_P": lambda a: a.zr_fit["teardrop"].P if a.zr_fit else math.nan,
    "teardrop_rms": lambda a: a.zr_fit["teardrop"].rms if a.zr_fit else math.nan,
    "lens_P": lambda a: a.zr_fit["lens"].P if a.zr_fit else math.nan,
    "lens_rms": lambda a: a.zr_fit["lens"].rms if a.zr_fit else math.nan,
    "flow_rule_angle_mean": lambda a: a.mean_normality,
    "flow_rule_angle_max": lambda a: a.max_normality,
}
FITS_COLUMNS = ("set", "curve", "mu", "kv", "n_disks", "n_samples", "n_points",
                *(c for q in QUANTITIES for c in (q, f"{q}_se")), "flagged")


def _pure_shear(a) -> float:
    """The deviatoric principal stress (sigma_c - sigma_v) / 2 at e_v = -e_c (Table 1's)."""
    hit = np.isclose(a.points.ratio, -1.0)
    if not np.any(hit):
        return math.nan
    return float(0.5 * (a.points.sigma_c[hit][0] - a.points.sigma_v[hit][0]))


def one_sample(yc: xr.Dataset, seed: int) -> xr.Dataset:
    """``yc`` with the runs of sample ``seed`` alone: the other runs' raw values NaN, the
    means, spreads, run counts and flags over what is left."""
    keep = np.asarray(yc["seed"].transpose("curve", "run").values) == int(seed)
    out = yc.copy(deep=True)
    mask = keep[:, None, :]
    for name in POINT:
        raw = np.where(mask, out[f"{name}_raw"].transpose("curve", "ratio", "run").values, np.nan)
        out[f"{name}_raw"] = (("curve", "ratio", "run"), raw)
        out[name] = (("curve", "ratio"), nanstat(raw, "mean"))
        if f"{name}_std" in out:
            out[f"{name}_std"] = (("curve", "ratio"), nanstat(raw, "std", ddof=1))
    out["n_runs"] = (("curve", "ratio"),
                     np.sum(np.isfinite(out["sigma_c_raw"].values), axis=-1).astype(np.int32))
    flagged = out["flagged_raw"].transpose("curve", "ratio", "run").values & mask
    out["flagged_raw"] = (("curve", "ratio", "run"), flagged)
    out["flagged"] = (("curve", "ratio"), flagged.any(axis=-1))
    out["seed"] = (("curve", "run"), np.where(keep, yc["seed"].transpose("curve", "run").values, -1))
    return out


def set_fits(yc: xr.Dataset) -> pd.DataFrame:
    """One row per curve of ``yc`` with :data:`FITS_COLUMNS`."""
    seeds = sorted({int(s) for s in np.asarray(yc["seed"].values).ravel() if s >= 0})
    per_sample = [one_sample(yc, s) for s in seeds]
    rows = []
    for c, curve in enumerate(str(v) for v in yc["curve"].values):
        whole = analyse_curve(yc, curve, n_boot=0)
        parts = []
        for ds in per_sample:
            if int(np.sum(ds["n_runs"].values[c])) > 0:
                parts.append(analyse_curve(ds, curve, n_boot=0))
        row = {"set": str(yc.attrs["set"]), "curve": curve, "mu": float(yc["mu"].values[c]),
               "kv": float(yc["kv"].values[c]), "n_disks": int(yc["n_disks"].values[c]),
               "n_samples": len(parts), "n_points": int(whole.points.ratio.size)}
        for q, value in QUANTITIES.items():
            row[q] = value(whole)
            row[f"{q}_se"] = mean_se([value(a) for a in parts]).se
        row["flagged"] = curve_flagged(yc, curve)
        rows.append(row)
    return pd.DataFrame(rows, columns=list(FITS_COLUMNS))
