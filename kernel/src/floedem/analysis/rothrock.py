"""Rothrock-type yield curves (the teardrop and the lens, in the form of Zhang & Rothrock
2005) and their comparison with the measured curves.

They are compared by the rms **orthogonal distance** in the (sigma1, sigma2) plane from each
measured point to the curve (both branches, drawn densely), P taken from the measured
isotropic point (no fitted parameter, :func:`~floedem.analysis.curves.isotropic_strength`)
and, on equal terms with the ellipse, with P fitted by least squares on the same distance
(:func:`fit_zr_size`, one parameter). This is the same measure as the ellipse's ``fit_rms``;
Akaike's criterion (:func:`aic`) weighs each misfit against its number of fitted parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.optimize import least_squares

ZR_KINDS = ("teardrop", "lens", "ellipse")


def zr_q(p, P, kind: str, e: Optional[float] = None):
    """q(p) of the comparison curves, p = (s1 + s2)/2, q = |s1 - s2|/2, for 0 <= p <= P
    (p is clipped to that range): teardrop p sqrt(1 - p/P), lens p (1 - p/P), ellipse
    (P/e) sqrt((p/P)(1 - p/P))."""
    x = np.clip(np.asarray(p, float) / P, 0.0, 1.0)
    if kind == "teardrop":
        return P * x * np.sqrt(1 - x)
    if kind == "lens":
        return P * x * (1 - x)
    if kind == "ellipse":
        if e is None:
            raise ValueError("the ellipse needs its aspect ratio e")
        return (P / e) * np.sqrt(x * (1 - x))
    raise ValueError(f"kind must be one of {ZR_KINDS}, got {kind!r}")


def zr_curve(P, kind: str, e: Optional[float] = None, n: int = 2001):
    """The whole closed curve (s1, s2), origin -> (P, P) -> origin, for drawing and for the
    distance measure (nodes dense near both tips)."""
    p = 0.5 * P * (1 - np.cos(np.linspace(0.0, np.pi, n)))
    q = zr_q(p, P, kind, e)
    s1 = np.concatenate([p - q, (p + q)[::-1][1:]])
    s2 = np.concatenate([p + q, (p - q)[::-1][1:]])
    return s1, s2


def polyline_distance(s1, s2, c1, c2):
    """Distance from each point (s1, s2) to the polyline through (c1, c2)."""
    px = np.atleast_1d(np.asarray(s1, float))[:, None]
    py = np.atleast_1d(np.asarray(s2, float))[:, None]
    ax, ay, bx, by = c1[:-1], c2[:-1], c1[1:], c2[1:]
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.where(L2 > 0, ((px - ax) * dx + (py - ay) * dy) / L2, 0.0), 0.0, 1.0)
    return np.min(np.hypot(px - (ax + t * dx), py - (ay + t * dy)), axis=1)


def zr_misfit(s_c, s_v, P, kind: str, e: Optional[float] = None) -> float:
    """Rms orthogonal distance in the (sigma1, sigma2) plane from the points to a
    comparison curve (same units as the points)."""
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    c1, c2 = zr_curve(P, kind, e)
    d = polyline_distance(np.asarray(s_c)[ok], np.asarray(s_v)[ok], c1, c2)
    return float(np.sqrt(np.mean(d ** 2))) if d.size else math.nan


def zr_signed_distance(s_c, s_v, P, kind: str, e: Optional[float] = None) -> np.ndarray:
    """Orthogonal distance from each point to a comparison curve (:func:`zr_misfit`'s
    measure), negative inside the curve."""
    s_c, s_v = np.atleast_1d(np.asarray(s_c, float)), np.atleast_1d(np.asarray(s_v, float))
    c1, c2 = zr_curve(P, kind, e)
    d = polyline_distance(s_c, s_v, c1, c2)
    p, q = 0.5 * (s_c + s_v), 0.5 * np.abs(s_c - s_v)
    inside = (p > 0) & (p < P) & (q < zr_q(p, P, kind, e))
    return np.where(inside, -d, d)


@dataclass(frozen=True)
class ZRFit:
    """A Rothrock-type curve with its size P fitted by least squares on the orthogonal
    distance (:func:`fit_zr_size`); ``n_params`` = 1 (P), the shape being fixed."""

    kind: str
    P: float
    rms: float
    n_points: int
    converged: bool
    n_params: int = 1


def fit_zr_size(s_c, s_v, kind: str, P0: Optional[float] = None) -> ZRFit:
    """Fit the size P of the teardrop or the lens to points (compression positive): least
    squares on the signed orthogonal distance of :func:`zr_signed_distance` over log P
    (``scipy.optimize.least_squares``), started from ``P0`` (default the largest
    (s_c + s_v)/2 of the points). Either branch may hold a point, so give the points once
    (as for :func:`fit_hibler_ellipse`). NaN points are dropped; needs one point."""
    if kind not in ("teardrop", "lens"):
        raise ValueError(f"fit_zr_size fits the teardrop or the lens, got {kind!r}")
    s_c, s_v = np.asarray(s_c, float).ravel(), np.asarray(s_v, float).ravel()
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    s_c, s_v = s_c[ok], s_v[ok]
    if s_c.size < 1:
        raise ValueError("fit_zr_size needs at least 1 point, got 0")
    if P0 is None:
        P0 = float(np.max(0.5 * (s_c + s_v)))
    if not P0 > 0:
        raise ValueError(f"fit_zr_size: the starting size P0 must be positive, got {P0}")
    sol = least_squares(lambda th: zr_signed_distance(s_c, s_v, math.exp(th[0]), kind),
                        [math.log(P0)], xtol=1e-12, ftol=1e-12, gtol=1e-12)
    r = sol.fun
    return ZRFit(kind=kind, P=math.exp(float(sol.x[0])), rms=float(np.sqrt(np.mean(r ** 2))),
                 n_points=int(s_c.size), converged=bool(sol.success))


def aic(rms: float, n_points: int, n_params: int, floor: float = 1e-12) -> float:
    """Akaike's information criterion of a least-squares curve fit with Gaussian residuals:
    n ln(rms^2) + 2 (k + 1), k the fitted curve parameters and 1 for the residual variance
    (the constant n (1 + ln 2 pi) dropped). ``rms`` is floored at ``floor`` so that an exact
    fit stays finite. Only differences between models fitted to the same points matter."""
    if n_points < 1 or not math.isfinite(rms):
        return math.nan
    return n_points * math.log(max(rms, floor) ** 2) + 2 * (n_params + 1)
