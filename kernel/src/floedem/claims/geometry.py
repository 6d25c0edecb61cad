"""A yield-curve set per seed, and the geometry of its curves that the claims measure:
the per-seed values of a curve (orientations averaged first, :func:`per_seed`), the curves
of a set by their value, a point's flag, and the half-breadth, the position along the
curve, the change between two curves and where a curve lies between the lens and the
teardrop."""

from __future__ import annotations

import math
from typing import Iterable, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from .. import analysis


def per_seed(yc: xr.Dataset, curve: str, name: str, normalise: bool = True) -> pd.DataFrame:
    """Per-seed values of ``<name>_raw`` on one curve: rows the strain-rate ratios with a run,
    columns the seeds, each the mean over the seed's orientations (:func:`analysis.per_sample`);
    stresses over P* when ``normalise``."""
    c = yc.sel(curve=curve)
    seeds = np.asarray(c["seed"].values)
    values = analysis.per_sample(np.asarray(c[f"{name}_raw"].values, float), seeds)
    scale = float(yc.attrs["pstar"]) if normalise and str(name).startswith("sigma") else 1.0
    df = pd.DataFrame(values / scale, index=np.asarray(yc["ratio"].values, float),
                      columns=np.unique(seeds[seeds >= 0]))
    return df.dropna(how="all")


def _curves_by_value(yc: Optional[xr.Dataset]) -> dict:
    """curve value (mu, kv, time) -> curve label, in increasing order."""
    if yc is None:
        return {}
    pairs = [(float(v), str(c)) for v, c in zip(yc["curve_value"].values, yc["curve"].values)]
    return dict(sorted(pairs))


def _pairs(values: Sequence[float]) -> list:
    """Neighbouring pairs and, with more than two values, the first with the last."""
    v = sorted(values)
    out = list(zip(v[:-1], v[1:]))
    if len(v) > 2:
        out.append((v[0], v[-1]))
    return out


def _at(df: pd.DataFrame, ratio: float) -> pd.Series:
    hit = np.isclose(df.index.values, ratio, atol=1e-9)
    return df.iloc[int(np.argmax(hit))] if np.any(hit) else pd.Series(dtype=float)


def _flagged(yc: Optional[xr.Dataset], curves: Optional[Iterable[str]] = None,
             ratios: Optional[Iterable[float]] = None) -> bool:
    """True if a flagged run contributes to the points of ``curves`` (default: all) at
    ``ratios`` (default: all) of ``yc`` (:func:`analysis.point_flags`)."""
    if yc is None:
        return False
    marks = analysis.point_flags(yc)
    labels = list(np.asarray(yc["curve"].values).astype(str))
    rows = range(len(labels)) if curves is None else [labels.index(str(c)) for c in curves]
    cols = np.ones(marks.shape[1], dtype=bool) if ratios is None else np.isclose(
        np.asarray(yc["ratio"].values, float)[:, None], np.asarray(list(ratios), float)[None, :],
        atol=1e-9).any(axis=1)
    return bool(marks[np.ix_(list(rows), cols)].any())


def _mean_curve(yc: xr.Dataset, curve: str, seeds: Sequence) -> tuple:
    """(sigma_c, sigma_v, e_c, e_v, ratio) of the mean over ``seeds`` of the per-seed curve,
    stresses in P*/m^2, ratios with a value only."""
    cols = list(seeds)
    c = per_seed(yc, curve, "sigma_c")[cols].mean(axis=1)
    v = per_seed(yc, curve, "sigma_v")[cols].mean(axis=1)
    ok = np.isfinite(c) & np.isfinite(v)
    c, v = c[ok], v[ok]
    ratio = c.index.values
    e_c = yc["e_c"].sel(curve=curve, ratio=ratio).values
    e_v = yc["e_v"].sel(curve=curve, ratio=ratio).values
    return c.values, v.values, e_c, e_v, ratio


def _seeds(yc: xr.Dataset, curve: str) -> list:
    s = np.asarray(yc["seed"].sel(curve=curve).values)
    return [int(x) for x in np.unique(s[s >= 0])]


def half_breadth(s_c: pd.DataFrame, s_v: pd.DataFrame) -> pd.Series:
    """Per seed, the largest distance of the curve from the sigma1 = sigma2 axis,
    max over the ratios of |sigma_c - sigma_v| / sqrt(2) (half the breadth of the mirrored
    curve)."""
    return ((s_c - s_v).abs() / math.sqrt(2.0)).max(axis=0, skipna=True)


def position_angle(s_c, s_v, P):
    """Position along the curve: the angle in degrees about the centre (P/2, P/2) on the
    sigma1 = sigma2 axis, P the isotropic point's mean stress, from the direction of the
    isotropic point (0) towards the origin (180)."""
    s_c, s_v = np.asarray(s_c, float), np.asarray(s_v, float)
    along = (s_c + s_v - P) / math.sqrt(2.0)
    across = np.abs(s_c - s_v) / math.sqrt(2.0)
    return np.degrees(np.arctan2(across, along))


def positions(yc: xr.Dataset, curve: str) -> pd.DataFrame:
    """Per-seed position angles (:func:`position_angle`) of one curve's points, each seed
    about its own centre (its isotropic point / 2)."""
    c, v = per_seed(yc, curve, "sigma_c"), per_seed(yc, curve, "sigma_v")
    out = pd.DataFrame(index=c.index, columns=c.columns, dtype=float)
    for s in c.columns:
        P = analysis.isotropic_strength(c[s].values, v[s].values, c.index.values)
        out[s] = position_angle(c[s].values, v[s].values, P)
    return out


def curve_change(yc: xr.Dataset, a: str, b: str) -> pd.Series:
    """Per seed, the rms over the ratios both curves have of the distance between their
    points of equal ratio, sqrt(mean((dsigma_c)^2 + (dsigma_v)^2)), P*/m^2."""
    dc = per_seed(yc, b, "sigma_c") - per_seed(yc, a, "sigma_c")
    dv = per_seed(yc, b, "sigma_v") - per_seed(yc, a, "sigma_v")
    d2 = (dc ** 2 + dv ** 2).dropna(how="all")
    return np.sqrt(d2.mean(axis=0, skipna=True))


def between_index(s_c, s_v, ratio) -> float:
    """Where a curve lies between the lens (0) and the teardrop (1) of the same isotropic
    point P: sum(q - q_lens) / sum(q_teardrop - q_lens) over the points, q = |s_c - s_v|/2
    at p = (s_c + s_v)/2 (the two curves meet at the ends, where the weight vanishes)."""
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    s_c, s_v, ratio = s_c[ok], s_v[ok], ratio[ok]
    if s_c.size == 0:
        return math.nan
    P = analysis.isotropic_strength(s_c, s_v, ratio)
    p, q = 0.5 * (s_c + s_v), 0.5 * np.abs(s_c - s_v)
    lens, tear = analysis.zr_q(p, P, "lens"), analysis.zr_q(p, P, "teardrop")
    w = float(np.sum(tear - lens))
    return float(np.sum(q - lens)) / w if w > 0 else math.nan
