"""Every comparison of one yield curve: the Hibler-ellipse fit with the bootstrap of its
aspect ratio, the Rothrock-type misfits and the normal flow rule (:func:`analyse_curve`),
and the misfits on equal terms (:func:`fit_comparison`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import xarray as xr

from .curves import CurvePoints, curve_points, isotropic_strength
from .ellipse import EllipseFit, bootstrap_aspect_ratio, fit_hibler_ellipse
from .normality import normality_angles, normality_floor
from .rothrock import aic, fit_zr_size, zr_misfit


@dataclass
class CurveAnalysis:
    """Every comparison of one curve, stresses in P*/m^2 (see :func:`analyse_curve`)."""

    set: str
    curve: str
    points: CurvePoints
    fit: Optional[EllipseFit]
    e_std: float                 # bootstrap over runs (NaN with fewer than two runs)
    e_boot: np.ndarray
    P_measured: float            # isotropic strength of the measured curve
    zr_rms: dict                 # kind -> rms orthogonal distance
    zr_fit: dict                 # kind -> ZRFit, the teardrop and the lens with fitted size
    normality: np.ndarray        # signed angles per point, degrees (order of points)
    normality_floor: np.ndarray  # the neighbour estimate on an exactly normal ellipse

    @property
    def max_normality(self) -> float:
        a = np.abs(self.normality)
        return float(np.nanmax(a)) if np.any(np.isfinite(a)) else math.nan

    @property
    def mean_normality(self) -> float:
        a = np.abs(self.normality)
        return float(np.nanmean(a)) if np.any(np.isfinite(a)) else math.nan


def analyse_curve(yc: xr.Dataset, curve: str, n_boot: int = 200, seed: int = 0,
                  method: str = "neighbours") -> CurveAnalysis:
    """Hibler-ellipse fit (with the bootstrap of e), Rothrock-type misfits and normal flow
    rule of one curve, stresses in P*/m^2. The bootstrap uses a fixed ``seed`` so figures
    and tables agree."""
    cp = curve_points(yc, curve)
    # the points once each: the same fit as the mirrored curve (see fit_hibler_ellipse)
    fit = fit_hibler_ellipse(cp.sigma_c, cp.sigma_v) if cp.ratio.size >= 3 else None
    boot = bootstrap_aspect_ratio(cp.raw_c, cp.raw_v, cp.ratio, n_boot, seed)
    e_std = float(np.std(boot, ddof=1)) if boot.size >= 2 else math.nan
    P = isotropic_strength(cp.sigma_c, cp.sigma_v, cp.ratio)
    zr = {k: zr_misfit(cp.sigma_c, cp.sigma_v, P, k) for k in ("teardrop", "lens")}
    zr["ellipse"] = zr_misfit(cp.sigma_c, cp.sigma_v, P, "ellipse", fit.e) if fit else math.nan
    zr_fit = {k: fit_zr_size(cp.sigma_c, cp.sigma_v, k, P0=P) for k in ("teardrop", "lens")} \
        if cp.ratio.size else {}
    if method == "ellipse" and fit is None:
        angles = np.full(cp.ratio.shape, np.nan)
    else:
        angles = normality_angles(cp.sigma_c, cp.sigma_v, cp.e_c, cp.e_v, cp.ratio,
                                  method=method, fit=fit)
    floor = np.full(cp.ratio.shape, np.nan)
    if fit is not None and method == "neighbours":
        floor = normality_floor(fit, cp.ratio)
    return CurveAnalysis(set=str(yc.attrs["set"]), curve=curve, points=cp, fit=fit,
                         e_std=e_std, e_boot=boot, P_measured=P, zr_rms=zr, zr_fit=zr_fit,
                         normality=angles, normality_floor=floor)


def fit_comparison(a: CurveAnalysis) -> dict:
    """The misfits of one curve on equal terms: the number of points, the fitted parameters
    beside each misfit (ellipse P and e: 2; teardrop and lens with P from the isotropic
    point: 0; with fitted P: 1) and Akaike's criterion (:func:`aic`) of the three fitted
    curves. Stresses in P*/m^2."""
    n = int(a.points.ratio.size)
    out = {"n_points": n, "fit_n_params": 2, "teardrop_n_params": 0, "lens_n_params": 0}
    for k in ("teardrop", "lens"):
        f = a.zr_fit.get(k)
        out.update({f"{k}_fit_P": f.P if f else math.nan, f"{k}_fit_rms": f.rms if f else math.nan,
                    f"{k}_fit_n_params": 1})
    floor = 1e-9 * max(abs(a.P_measured), 1.0)
    out["ellipse_aic"] = aic(a.fit.rms, n, 2, floor) if a.fit else math.nan
    for k in ("teardrop", "lens"):
        out[f"{k}_fit_aic"] = aic(out[f"{k}_fit_rms"], n, 1, floor)
    return out
