"""Claims 15-16, the shape of the yield curve apart from its size: the shapes for the three
values of mu are similar while the size increases (Figure 2), and increasing kv changes the
shape (Figure 3). The shape is read two ways: the aspect ratio of the fitted Hibler ellipse,
and a shape-only distance between two curves, each scaled to its own isotropic point
(:func:`shape_distance`: the curves' q(p) compared over the range of mean stress both
cover, so that it does not matter where along a curve a ratio's point lies)."""

from __future__ import annotations

import itertools
import math
from typing import Optional

import numpy as np
import pandas as pd
import xarray as xr

from .. import analysis
from ..analysis import jackknife, mean_se, paired
from .geometry import _curves_by_value, _flagged, _mean_curve, _pairs, _seeds, per_seed
from .verdicts import JACKKNIFE, PAIRED, SEEDS, Tolerances, _fmt, _missing, _stat_row


def isotropic_points(yc: xr.Dataset, curve: str) -> pd.Series:
    """Per seed, the isotropic point P of one curve (:func:`analysis.isotropic_strength`),
    P*/m^2."""
    c, v = per_seed(yc, curve, "sigma_c"), per_seed(yc, curve, "sigma_v")
    return pd.Series({s: analysis.isotropic_strength(c[s].values, v[s].values, c.index.values)
                      for s in c.columns}, dtype=float)


def scaled_curve(yc: xr.Dataset, curve: str) -> tuple:
    """(sigma_c / P, sigma_v / P) per seed (rows the ratios, columns the seeds), each seed's
    points over its own isotropic point P: the curve's shape without its size."""
    P = isotropic_points(yc, curve)
    c, v = per_seed(yc, curve, "sigma_c"), per_seed(yc, curve, "sigma_v")
    return c / P, v / P


# points of the common range of mean stress at which two scaled curves are compared
GRID = 41


def _q_of_p(c: np.ndarray, v: np.ndarray) -> tuple:
    """A scaled curve's points as mean stress p = (c + v)/2 (increasing) and deviatoric
    stress q = |c - v|/2, finite points only."""
    c, v = np.asarray(c, float), np.asarray(v, float)
    ok = np.isfinite(c) & np.isfinite(v)
    p, q = 0.5 * (c[ok] + v[ok]), 0.5 * np.abs(c[ok] - v[ok])
    order = np.argsort(p)
    return p[order], q[order]


def curve_distance(c_a, v_a, c_b, v_b) -> float:
    """The shape-only distance of two scaled curves: the rms over :data:`GRID` mean stresses
    spanning the range both cover of the difference of their q(p), each curve's points
    joined by straight lines in the (p, q) plane; NaN where the ranges do not overlap. Where
    along a curve a strain-rate ratio lands (kv moves the points along it, claim 5) does not
    enter."""
    pa, qa = _q_of_p(c_a, v_a)
    pb, qb = _q_of_p(c_b, v_b)
    if pa.size < 2 or pb.size < 2:
        return math.nan
    lo, hi = max(pa[0], pb[0]), min(pa[-1], pb[-1])
    if not hi > lo:
        return math.nan
    x = np.linspace(lo, hi, GRID)
    return float(np.sqrt(np.mean((np.interp(x, pa, qa) - np.interp(x, pb, qb)) ** 2)))


def shape_distance(yc_a: xr.Dataset, a: str, yc_b: xr.Dataset, b: str) -> pd.Series:
    """Per seed the seeds both curves have, :func:`curve_distance` of the two curves each
    scaled to its own isotropic point (:func:`scaled_curve`): 0 for curves of the same shape
    whatever their sizes (dimensionless)."""
    ca, va = scaled_curve(yc_a, a)
    cb, vb = scaled_curve(yc_b, b)
    seeds = [s for s in ca.columns if s in cb.columns]
    return pd.Series({s: curve_distance(ca[s].values, va[s].values, cb[s].values, vb[s].values)
                      for s in seeds}, dtype=float).dropna()


def _aspect(yc: xr.Dataset, curve: str, seeds) -> float:
    """The aspect ratio e of the Hibler ellipse fitted to the mean curve of ``seeds``."""
    c, v, _, _, ratio = _mean_curve(yc, curve, seeds)
    return analysis.fit_hibler_ellipse(c, v).e if ratio.size >= 3 else math.nan


def _shared_seeds(yc: xr.Dataset, a: str, b: str) -> list:
    return sorted(set(_seeds(yc, a)) & set(_seeds(yc, b)))


# the quantity of the shape distance (claims 15 and 16)
Q_DISTANCE = ("per seed, rms difference of q(p) over the common range of p, each curve over its "
              "own isotropic point P (p, q = (sigma_c +- sigma_v)/2)")


def _shape_pair(yc: xr.Dataset, ca: str, cb: str) -> tuple:
    """What claims 15 and 16 compare of two curves: their shared seeds, the aspect ratio of
    each one's mean curve over those seeds (NaN without any), and the shape distance."""
    seeds = _shared_seeds(yc, ca, cb)
    e_a, e_b = (_aspect(yc, c, seeds) if seeds else math.nan for c in (ca, cb))
    return seeds, e_a, e_b, shape_distance(yc, ca, yc, cb)


def similar_across_mu(fr: Optional[xr.Dataset], tol: Tolerances) -> list:
    """Claim 15, per pair of mu values of the friction set: the shapes are similar (the
    change of the fitted aspect ratio within ``tol.shape_aspect_ratio``, jackknife over the
    shared seeds; the shape distance within ``tol.shape_distance``, seeds) while the size
    increases (the per-seed change of the isotropic point, paired seeds)."""
    says_shape = "the shapes of the yield curves for the three values of mu are similar"
    says_size = "the size of the yield curve increases with friction"
    q_e = "change of the aspect ratio e of the Hibler ellipse fitted to the mean curve"
    q_d = Q_DISTANCE
    q_P = "per-seed change of the isotropic point P (mean stress at ratio 1)"
    curves = _curves_by_value(fr)
    if len(curves) < 2:
        reason = "fewer than two mu values"
        return [_missing("shape_similar_aspect_ratio", 15, says_shape, q_e, reason,
                         direction="within", tolerance=tol.shape_aspect_ratio,
                         uncertainty_from=JACKKNIFE),
                _missing("shape_similar_distance", 15, says_shape, q_d, reason,
                         direction="within", tolerance=tol.shape_distance),
                _missing("size_increases_with_friction", 15, says_size, q_P, reason,
                         unit="P*/m^2", uncertainty_from=PAIRED)]
    rows = []
    for a, b in itertools.combinations(curves, 2):
        ca, cb = curves[a], curves[b]
        tag = f"mu{_fmt(a)}_{_fmt(b)}"
        mark = _flagged(fr, (ca, cb))
        seeds, e_a, e_b, d = _shape_pair(fr, ca, cb)
        rows.append(_stat_row(
            f"shape_similar_aspect_ratio_{tag}", 15, says_shape, q_e,
            jackknife(lambda s: _aspect(fr, cb, s) - _aspect(fr, ca, s), seeds),
            direction="within", tolerance=tol.shape_aspect_ratio, uncertainty_from=JACKKNIFE,
            detail=f"e mu = {_fmt(a)}: {e_a:.3g}, mu = {_fmt(b)}: {e_b:.3g}", flagged=mark))
        rows.append(_stat_row(f"shape_similar_distance_{tag}", 15, says_shape, q_d,
                              mean_se(d.values),
                              direction="within", tolerance=tol.shape_distance,
                              uncertainty_from=SEEDS, flagged=mark))
        Pa, Pb = isotropic_points(fr, ca), isotropic_points(fr, cb)
        rows.append(_stat_row(f"size_increases_with_friction_{tag}", 15, says_size, q_P,
                              paired(Pa, Pb), unit="P*/m^2", uncertainty_from=PAIRED,
                              detail=f"mean P mu = {_fmt(a)}: {Pa.mean():.4g}, "
                                     f"mu = {_fmt(b)}: {Pb.mean():.4g}", flagged=mark))
    return rows


def kv_changes_shape(dm: Optional[xr.Dataset], tol: Tolerances) -> list:
    """Claim 16, per kv pair of the damping set: increasing kv changes the shape, i.e. the
    change of the fitted aspect ratio, |e_b - e_a| (jackknife over the shared seeds), and the
    shape distance (seeds) exceed the tolerances ``tol.shape_aspect_ratio`` and
    ``tol.shape_distance`` that claim 15 calls similar."""
    says = "increasing kv changes the shape of the yield curve"
    q_e = "|change of the aspect ratio e of the Hibler ellipse fitted to the mean curve|"
    q_d = Q_DISTANCE
    curves = _curves_by_value(dm)
    if len(curves) < 2:
        reason = "fewer than two kv values"
        return [_missing("kv_changes_shape_aspect_ratio", 16, says, q_e, reason,
                         reference=tol.shape_aspect_ratio, uncertainty_from=JACKKNIFE),
                _missing("kv_changes_shape_distance", 16, says, q_d, reason,
                         reference=tol.shape_distance)]
    rows = []
    for a, b in _pairs(list(curves)):
        ca, cb = curves[a], curves[b]
        tag = f"kv{_fmt(a)}_{_fmt(b)}"
        mark = _flagged(dm, (ca, cb))
        seeds, e_a, e_b, d = _shape_pair(dm, ca, cb)
        rows.append(_stat_row(
            f"kv_changes_shape_aspect_ratio_{tag}", 16, says, q_e,
            jackknife(lambda s: abs(_aspect(dm, cb, s) - _aspect(dm, ca, s)), seeds),
            reference=tol.shape_aspect_ratio, uncertainty_from=JACKKNIFE,
            detail=f"e kv = {_fmt(a)}: {e_a:.3g}, kv = {_fmt(b)}: {e_b:.3g}", flagged=mark))
        rows.append(_stat_row(f"kv_changes_shape_distance_{tag}", 16, says, q_d,
                              mean_se(d.values), reference=tol.shape_distance,
                              uncertainty_from=SEEDS, flagged=mark))
    return rows
