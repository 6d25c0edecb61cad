"""The normal flow rule: the angle between the outward normal of a measured yield curve and
the strain-rate vector of each point.

The outward normal is estimated from **neighbouring points** (:func:`outward_normals`): the
mirrored curve is ordered by strain-rate ratio, parametrised by chord length, and
differentiated with the second-order three-point formula for uneven spacing (one-sided at
the two ends). Its truncation error is measured, not assumed: :func:`normality_floor`
applies the same estimate to the fitted ellipse sampled where the flow rule holds exactly
at the measured ratios (about 3 degrees at e = 2 for the paper's ratios 1 ... -1, largest at
the uneven steps and the ends). ``method="ellipse"`` uses the normal of the fitted ellipse
at the closest point instead (exact for an ellipse, biased for other shapes).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .curves import mirrored
from .ellipse import EllipseFit, ellipse_normal, fit_hibler_ellipse, hibler_ellipse_point


def outward_normals(s_c, s_v, ratio):
    """Outward unit normals of the measured curve at each point (sigma_c, sigma_v), from
    neighbouring points: the mirrored curve (see :func:`mirrored`) is parametrised by chord
    length and differentiated with the second-order three-point formula for uneven spacing
    (``numpy.gradient``, one-sided at the ends). Outward is fixed by the turning sense of
    the closed polygon. Needs three points on the mirrored curve; NaN points give NaN."""
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    n_c, n_v = np.full(s_c.shape, np.nan), np.full(s_c.shape, np.nan)
    ok = np.isfinite(s_c) & np.isfinite(s_v) & np.isfinite(ratio)
    s1, s2, idx = mirrored(s_c[ok], s_v[ok], ratio[ok])
    if s1.size < 3:
        return n_c, n_v
    seg = np.hypot(np.diff(s1), np.diff(s2))
    seg = np.maximum(seg, 1e-12 * max(float(np.max(seg)), 1e-300))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t1, t2 = np.gradient(s1, s, edge_order=2), np.gradient(s2, s, edge_order=2)
    area = 0.5 * np.sum(s1 * np.roll(s2, -1) - np.roll(s1, -1) * s2)
    a1, a2 = (-t2, t1) if area < 0 else (t2, -t1)   # right of the tangent when clockwise
    norm = np.hypot(a1, a2)
    n_c[ok], n_v[ok] = (a1 / norm)[idx], (a2 / norm)[idx]
    return n_c, n_v


def normality_angles(s_c, s_v, e_c, e_v, ratio=None, method: str = "neighbours",
                     fit: Optional[EllipseFit] = None):
    """Signed angle in degrees, in (-180, 180], from the outward normal of the yield curve
    at each point (sigma_c, sigma_v) to the strain-rate vector (e_c, e_v) drawn on the same
    axes (counter-clockwise positive in the sigma_c-sigma_v plane); its absolute value is
    the deviation from the normal flow rule.

    ``method``: "neighbours" (default; see :func:`outward_normals`, needs ``ratio`` or the
    rates for the order along the curve) or "ellipse" (normal of the fitted Hibler ellipse
    ``fit`` at the closest point; fitted here if not given)."""
    s_c, s_v, e_c, e_v = np.broadcast_arrays(*(np.asarray(a, float) for a in (s_c, s_v, e_c, e_v)))
    if method == "neighbours":
        if ratio is None:
            ratio = e_v / e_c
        n_c, n_v = outward_normals(s_c, s_v, ratio)
    elif method == "ellipse":
        if fit is None:
            s1, s2, _ = mirrored(s_c, s_v, ratio if ratio is not None else e_v / e_c)
            fit = fit_hibler_ellipse(s1, s2)
        n_c, n_v = ellipse_normal(s_c, s_v, fit.P, fit.e)
    else:
        raise ValueError(f"method must be 'neighbours' or 'ellipse', got {method!r}")
    cross = n_c * e_v - n_v * e_c
    dot = n_c * e_c + n_v * e_v
    return np.degrees(np.arctan2(cross, dot))


def normality_floor(fit: EllipseFit, ratio) -> np.ndarray:
    """The neighbour estimate of :func:`normality_angles` on the fitted ellipse, drawn where
    the flow rule holds exactly at the measured ratios: what the estimate reports for a
    normal curve (degrees, per ratio)."""
    ratio = np.asarray(ratio, float)
    fc, fv = hibler_ellipse_point(fit.P, fit.e, ratio)
    return normality_angles(fc, fv, np.ones_like(fc), ratio, ratio)
