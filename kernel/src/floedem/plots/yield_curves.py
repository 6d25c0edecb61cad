"""Figures 2-4 of the paper: yield curves in principal-stress space, each point with its
mirror about sigma1 = sigma2, error bars from the sample spread, the fitted Hibler ellipse
dashed; the numbers a figure finds (fitted aspect ratio, deviation from the normal flow rule,
where the divergent curves end) are written on it, from the same functions of
:mod:`floedem.analysis` that make the tables. Stresses in the paper's units, stress / P*."""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from .. import analysis as an
from .canvas import new_figure, save
from .style import STRESS_LABEL, curve_name, curve_style, mark_flagged, zero_nan


def _pm(value: float, std: float) -> str:
    return f"{value:.2f}" + ("" if not math.isfinite(std) else f" $\\pm$ {std:.2f}")


def _draw_curve(ax, a: an.CurveAnalysis, colour, marker, label, ellipse=True):
    """Points with their mirrors (open markers), error bars from the sample spread (std
    over runs), the whole curve as a thin line, and the fitted ellipse dashed."""
    p = a.points
    kw = dict(color=colour, ms=5, capsize=2, elinewidth=0.8, lw=0)
    ax.errorbar(p.sigma_c, p.sigma_v, xerr=zero_nan(p.sigma_c_std), yerr=zero_nan(p.sigma_v_std),
                fmt=marker, mfc=colour, label=label, **kw)
    mirror = ~np.isclose(p.ratio, 1.0)
    ax.errorbar(p.sigma_v[mirror], p.sigma_c[mirror], xerr=zero_nan(p.sigma_v_std[mirror]),
                yerr=zero_nan(p.sigma_c_std[mirror]), fmt=marker, mfc="white", **kw)
    s1, s2, _ = an.mirrored(p.sigma_c, p.sigma_v, p.ratio)
    ax.plot(s1, s2, "-", color=colour, lw=0.8, alpha=0.6)
    f = np.zeros(p.ratio.shape, bool) if p.flagged is None else np.asarray(p.flagged, bool)
    mark_flagged(ax, np.r_[p.sigma_c[f], p.sigma_v[f & mirror]],
                 np.r_[p.sigma_v[f], p.sigma_c[f & mirror]])
    if ellipse and a.fit is not None:
        e1, e2 = an.ellipse_curve(a.fit.P, a.fit.e)
        ax.plot(e1, e2, "--", color=colour, lw=1.0)


def _principal_axes_frame(ax, extent_lo: float, extent_hi: float):
    ax.set_xlim(extent_lo, extent_hi)
    ax.set_ylim(extent_lo, extent_hi)
    ax.set_aspect("equal")
    ax.plot([extent_lo, extent_hi], [extent_lo, extent_hi], ":", color="0.6", lw=0.8)
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.axvline(0.0, color="0.3", lw=0.6)
    ax.set_xlabel(r"$\sigma_1$ " + STRESS_LABEL)
    ax.set_ylabel(r"$\sigma_2$ " + STRESS_LABEL)


def _extent(analyses: Sequence[an.CurveAnalysis], grow: float = 0.0) -> tuple:
    """Equal limits for both axes that hold every point, its mirror and error bar, and the
    origin, with room ``grow`` (a fraction) at the top for arrows."""
    vals = np.concatenate([np.r_[a.points.sigma_c + zero_nan(a.points.sigma_c_std),
                                 a.points.sigma_v + zero_nan(a.points.sigma_v_std),
                                 a.points.sigma_c - zero_nan(a.points.sigma_c_std),
                                 a.points.sigma_v - zero_nan(a.points.sigma_v_std)]
                           for a in analyses] + [np.array([0.0])])
    vals = vals[np.isfinite(vals)]
    lo, hi = float(np.min(vals)), float(np.max(vals))
    span = max(hi - lo, 1e-12)
    return lo - 0.05 * span, hi + (0.05 + grow) * span


def _strain_rate_vectors(ax, a: an.CurveAnalysis, length: float):
    """The strain-rate vectors (e_c, e_v) with their tails at the points (and mirrored),
    the longest drawn ``length`` long."""
    p = a.points
    scale = float(np.nanmax(np.hypot(p.e_c, p.e_v))) / length
    kw = dict(angles="xy", scale_units="xy", scale=scale, width=0.004, color="k", zorder=5)
    ax.quiver(p.sigma_c, p.sigma_v, p.e_c, p.e_v, **kw)
    mirror = ~np.isclose(p.ratio, 1.0)
    ax.quiver(p.sigma_v[mirror], p.sigma_c[mirror], p.e_v[mirror], p.e_c[mirror], **kw)


def _legend_below(fig: Figure, ax, title: str):
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", fontsize=7,
               title=title, title_fontsize=6.5, frameon=False)


def _yield_curve_figure(name: str, yc: xr.Dataset, path, title: str, n_boot: int,
                        vector_curve: Optional[str] = None):
    analyses = [an.analyse_curve(yc, str(c), n_boot=n_boot) for c in yc["curve"].values]
    fig = new_figure(name)
    ax = fig.add_subplot()
    lo, hi = _extent(analyses, grow=0.12 if vector_curve else 0.0)
    _principal_axes_frame(ax, lo, hi)
    for k, a in enumerate(analyses):
        colour, marker = curve_style(yc, k)
        label = curve_name(a.curve)
        if a.fit is not None:
            label += f": Hibler ellipse e = {_pm(a.fit.e, a.e_std)}"
        label += (f"; strain rate from normal {a.mean_normality:.1f}$^\\circ$ mean, "
                  f"{a.max_normality:.1f}$^\\circ$ max")
        _draw_curve(ax, a, colour, marker, label)
    notes = ["filled: measured, open: mirror, dashed: fitted ellipse, "
             "error bars: std over samples and orientations"]
    if vector_curve is not None:
        va = next(a for a in analyses if a.curve == vector_curve)
        _strain_rate_vectors(ax, va, 0.1 * (hi - lo))
        notes.append(f"arrows: strain-rate vectors at the {curve_name(va.curve)} points")
    floors = [float(np.nanmax(np.abs(a.normality_floor))) for a in analyses
              if np.any(np.isfinite(a.normality_floor))]
    if floors:
        notes.append("angles from neighbouring points; the same estimate gives up to "
                     f"{max(floors):.1f}$^\\circ$ on an exactly normal ellipse")
    _legend_below(fig, ax, "\n".join(notes))
    ax.set_title(title, fontsize=9)
    return save(fig, path, pdf=True)


def _largest_curve(yc: xr.Dataset) -> str:
    v = np.asarray(yc["curve_value"].values, dtype=float)
    return str(yc["curve"].values[int(np.argmax(v))])


def fig2(friction: xr.Dataset, path, n_boot: int = 200,
         vector_curve: Optional[str] = "mu=1") -> tuple:
    """Figure 2: yield curves of the friction set (kv = 100), one per mu, each point with its
    mirror, error bars from the sample spread, the fitted Hibler ellipse dashed (aspect ratio
    in the legend), the strain-rate vectors with their tails at the ``vector_curve`` points
    (mu = 1.0; the largest mu if absent)."""
    curves = [str(c) for c in friction["curve"].values]
    if vector_curve not in curves:
        vector_curve = _largest_curve(friction)
    kv = np.unique(friction["kv"].values)
    title = "Yield curves, friction set"
    if kv.size == 1:
        title += f" ($k_v$ = {kv[0]:g} N s m$^{{-1}}$)"
    return _yield_curve_figure("fig2", friction, path, title, n_boot, vector_curve)


def fig3(damping: xr.Dataset, path, n_boot: int = 200) -> tuple:
    """Figure 3: yield curves of the damping set (mu = 0.5), kv = 25 triangles, 100 squares,
    2000 diamonds, with mirrors, spread and fitted ellipses."""
    mu = np.unique(damping["mu"].values)
    title = "Yield curves, damping set" + (f" ($\\mu$ = {mu[0]:g})" if mu.size == 1 else "")
    return _yield_curve_figure("fig3", damping, path, title, n_boot)


def fig4(divergence: xr.Dataset, path, origin_tolerance: float = 0.05) -> tuple:
    """Figure 4: the complete, deformation-dependent yield curve (divergence runs with the
    kv = 2000 sweep) at each time, with mirrors and spread; where each curve meets the axes
    or the origin is written on the figure."""
    analyses = [an.analyse_curve(divergence, str(c), n_boot=0) for c in divergence["curve"].values]
    fig = new_figure("fig4")
    ax = fig.add_subplot()
    lo, hi = _extent(analyses)
    _principal_axes_frame(ax, lo, hi)
    for k, a in enumerate(analyses):
        colour, marker = curve_style(divergence, k)
        x = an.axis_intercepts(a.points.sigma_c, a.points.sigma_v, a.points.ratio,
                               origin_tolerance)
        _draw_curve(ax, a, colour, marker, f"{curve_name(a.curve)}: {x['verdict']}",
                    ellipse=False)
        if math.isfinite(x["sigma_c_at_sigma_v_zero"]):
            ax.plot([x["sigma_c_at_sigma_v_zero"], 0.0], [0.0, x["sigma_c_at_sigma_v_zero"]],
                    "x", color=colour, ms=8, mew=1.5)
    _legend_below(fig, ax, "filled: measured, open: mirror, x: where the curve meets an axis, "
                           "error bars: std over runs")
    mu, kv = np.unique(divergence["mu"].values), np.unique(divergence["kv"].values)
    ax.set_title("Deformation-dependent yield curve, divergence set"
                 + (f" ($\\mu$ = {mu[0]:g}, $k_v$ = {kv[0]:g})" if mu.size == kv.size == 1 else ""),
                 fontsize=9)
    return save(fig, path, pdf=True)
