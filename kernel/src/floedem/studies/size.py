"""Size convergence (``snakemake -j2 size``, docs/model.md "Size convergence"): the yield
points of one (mu, kv) at a few strain-rate ratios on cells of N = 1000 to 16000 disks, three
samples each, every sample prepared at the programme's calibrated stop criterion.

Per point and N (:func:`size_table`, ``results/tables/size_convergence.csv``): the mean over
samples of the mean stress p = (sigma_c + sigma_v)/2 and of sigma1' = (sigma_c - sigma_v)/2,
each sample being the mean of its two orientations (the replicate), their standard deviation
over samples (ddof = 1) and standard error, and the spread relative to the point's mean stress
(the project's error measure: docs/implicit.md); sigma1' is left out at isotropic
convergence, where a sample's two orientations (the axes swapped) average it to zero. Per point and quantity (:func:`size_fit`,
``results/tables/size_convergence_fit.csv``): the spread fitted as c N^(-1/2) (a sample's
stress is a mean over N contacts' forces: independent regions add as 1/sqrt(N)), the N where
that fit falls below the tolerance and the smallest measured N from which every spread is
below it, and whether the mean moves with N beyond its uncertainty: a chi-square test of one
common mean against the per-N means and their standard errors, at the stated confidence.
Stresses in P*/m^2, as Table 1.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr
from scipy import stats

from ..analysis.tables import per_sample
from ..data.io import write_csv_atomic

POINTS = {1.0: "isotropic_convergence", 0.0: "uniaxial_convergence", -1.0: "pure_shear"}
QUANTITIES = ("mean_stress", "sigma1_dev")

TABLE_COLUMNS = ("point", "ratio", "n_disks", "quantity", "mean", "std", "se", "relative_std",
                 "mean_stress", "n_samples", "kernel_s_per_run", "flagged")
FIT_COLUMNS = ("point", "ratio", "quantity", "spread_coefficient", "fit_rms",
               "n_below_tolerance_fit", "n_below_tolerance_measured", "tolerance",
               "mean_first", "mean_last", "mean_change", "chi2", "dof", "p", "confidence",
               "mean_moves")


def point_name(ratio: float) -> str:
    """The name of a strain-rate ratio's point (``ratio_<r>`` for one the paper does not name)."""
    return next((name for r, name in POINTS.items() if math.isclose(r, ratio, abs_tol=1e-9)),
                f"ratio_{ratio:g}")


def size_table(yc: xr.Dataset, kernel_s: Optional[Mapping[int, float]] = None) -> pd.DataFrame:
    """:data:`TABLE_COLUMNS`, one row per (ratio, N, quantity) of a yield-curve dataset whose
    curves are the cell sizes (``curve_key = "n_disks"``, floedem.analysis.assemble);
    ``kernel_s``: N -> mean kernel seconds per experiment (NaN where not given)."""
    if yc.attrs.get("curve_key") != "n_disks":
        raise ValueError(f"the size study's curves must differ by n_disks, got curve_key = "
                         f"{yc.attrs.get('curve_key')!r}")
    ps = float(yc.attrs["pstar"])
    kernel_s = kernel_s or {}
    rows = []
    for c in range(yc.sizes["curve"]):
        at = yc.isel(curve=c)
        n = int(round(float(at["n_disks"])))
        seeds = at["seed"].values
        sc = per_sample(at["sigma_c_raw"].values, seeds) / ps
        sv = per_sample(at["sigma_v_raw"].values, seeds) / ps
        for r in range(yc.sizes["ratio"]):
            values = {"mean_stress": 0.5 * (sc[r] + sv[r]), "sigma1_dev": 0.5 * (sc[r] - sv[r])}
            ok = np.isfinite(values["mean_stress"])
            if not ok.any():
                continue
            p = float(np.mean(values["mean_stress"][ok]))
            ratio = float(yc["ratio"].values[r])
            for q in QUANTITIES:
                if q == "sigma1_dev" and math.isclose(ratio, 1.0):
                    continue  # isotropic: zero by symmetry once a sample's orientations are averaged
                v = values[q][ok]
                sd = float(np.std(v, ddof=1)) if v.size > 1 else math.nan
                rows.append(dict(point=point_name(ratio), ratio=ratio, n_disks=n, quantity=q,
                                 mean=float(np.mean(v)), std=sd, se=sd / math.sqrt(v.size),
                                 relative_std=sd / abs(p), mean_stress=p, n_samples=int(v.size),
                                 kernel_s_per_run=float(kernel_s.get(n, math.nan)),
                                 flagged=bool(at["flagged"].values[r])))
    if not rows:
        raise ValueError("the size study's yield curves hold no point")
    df = pd.DataFrame(rows, columns=TABLE_COLUMNS)
    order = {name: k for k, name in enumerate(POINTS.values())}
    df["_point"] = [order.get(p, len(order)) for p in df["point"]]
    return (df.sort_values(["_point", "ratio", "quantity", "n_disks"], kind="stable")
              .drop(columns="_point").reset_index(drop=True))


def spread_fit(n_disks: Sequence[float], relative_std: Sequence[float]) -> tuple:
    """The least-squares c of relative_std = c N^(-1/2) (through the origin) and the rms of
    its residuals; NaN where no spread is finite."""
    x = 1.0 / np.sqrt(np.asarray(n_disks, dtype=float))
    y = np.asarray(relative_std, dtype=float)
    ok = np.isfinite(y)
    if not ok.any():
        return math.nan, math.nan
    c = float(np.sum(x[ok] * y[ok]) / np.sum(x[ok] ** 2))
    return c, float(np.sqrt(np.mean((y[ok] - c * x[ok]) ** 2)))


def first_n_below(n_disks: Sequence[int], relative_std: Sequence[float], tolerance: float) -> float:
    """The smallest measured N from which every larger N's spread is below ``tolerance``
    (NaN where the largest is not)."""
    out = math.nan
    for n, s in sorted(zip(n_disks, relative_std), reverse=True):
        if not (np.isfinite(s) and s < tolerance):
            break
        out = float(n)
    return out


def common_mean_test(means: Sequence[float], se: Sequence[float]) -> tuple:
    """Chi-square test of one mean for every N: (chi2, degrees of freedom, p). The common
    mean is the inverse-variance weighted one."""
    m, s = np.asarray(means, dtype=float), np.asarray(se, dtype=float)
    ok = np.isfinite(m) & np.isfinite(s) & (s > 0)
    if ok.sum() < 2:
        return math.nan, 0, math.nan
    w = 1.0 / s[ok] ** 2
    mean = float(np.sum(w * m[ok]) / np.sum(w))
    chi2 = float(np.sum(w * (m[ok] - mean) ** 2))
    dof = int(ok.sum() - 1)
    return chi2, dof, float(stats.chi2.sf(chi2, dof))


def size_fit(table: pd.DataFrame, tolerance: float = 0.01,
             confidence: float = 0.95) -> pd.DataFrame:
    """:data:`FIT_COLUMNS`, one row per (point, quantity) of :func:`size_table`: the spread's
    c N^(-1/2) fit and the N where it falls below ``tolerance`` ((c / tolerance)^2), the
    smallest measured N from which it is (:func:`first_n_below`), the mean at the smallest
    and the largest N (their difference relative to the mean stress at the largest), and the
    common-mean test (:func:`common_mean_test`): the mean moves with N where p < 1 -
    ``confidence``."""
    if not 0 < tolerance < 1:
        raise ValueError(f"tolerance must lie in (0, 1), got {tolerance!r}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")
    rows = []
    for (point, ratio, q), g in table.groupby(["point", "ratio", "quantity"], sort=False):
        g = g.sort_values("n_disks")
        c, rms = spread_fit(g["n_disks"], g["relative_std"])
        chi2, dof, p = common_mean_test(g["mean"], g["se"])
        first, last = g.iloc[0], g.iloc[-1]
        rows.append(dict(point=point, ratio=float(ratio), quantity=q, spread_coefficient=c,
                         fit_rms=rms, n_below_tolerance_fit=(c / tolerance) ** 2,
                         n_below_tolerance_measured=first_n_below(
                             g["n_disks"].tolist(), g["relative_std"].tolist(), tolerance),
                         tolerance=float(tolerance), mean_first=float(first["mean"]),
                         mean_last=float(last["mean"]),
                         mean_change=float((last["mean"] - first["mean"]) / abs(last["mean_stress"])),
                         chi2=chi2, dof=dof, p=p, confidence=float(confidence),
                         mean_moves=bool(np.isfinite(p) and p < 1 - confidence)))
    return pd.DataFrame(rows, columns=FIT_COLUMNS)


def kernel_seconds(experiments: Sequence[xr.Dataset]) -> dict:
    """N -> the mean kernel wall time per experiment (``wall_time_s``), from their attributes."""
    by_n: dict = {}
    for ds in experiments:
        by_n.setdefault(int(ds.attrs["n_disks"]), []).append(float(ds.attrs["wall_time_s"]))
    return {n: float(np.mean(t)) for n, t in sorted(by_n.items())}


def write_size_tables(yc: xr.Dataset, table_path, fit_path,
                      kernel_s: Optional[Mapping[int, float]] = None,
                      tolerance: float = 0.01, confidence: float = 0.95) -> tuple:
    """Write :func:`size_table` and :func:`size_fit` as CSV; returns both paths."""
    table = size_table(yc, kernel_s)
    fit = size_fit(table, tolerance, confidence)
    return (write_csv_atomic(table, table_path), write_csv_atomic(fit, Path(fit_path)))
