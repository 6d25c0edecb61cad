"""Figures of SPEC 9, each from stored results alone.

Every figure function takes loaded datasets (yield curves from
:func:`floedem.analysis.load_yield_curve`, experiments or a snapshot opened with xarray) and
an output path ``<name>.png``; it writes the PNG at :data:`DPI` and a PDF beside it, each
to a temporary name renamed when complete. Figures are drawn on Agg canvases without
pyplot, so no global backend or figure state is touched. Each figure has the fixed size
:data:`FIGSIZE` (inches; :func:`pixel_size` gives the PNG size). Stresses are drawn in the
paper's units, stress / P* ("P*/m^2").

The numbers a figure finds (fitted aspect ratio, deviation from the normal flow rule,
where the divergent curves end, the size-check verdict) are written on it, from the same
functions of :mod:`floedem.analysis` that make the tables.

Flagged points (:mod:`floedem.flags`, carried with ``experiments.allow_flagged``) are drawn
under a red open circle of their own, with the legend entry :data:`floedem.flags.LABEL`
(:func:`mark_flagged`; every plot module uses it).
"""

from __future__ import annotations

import contextlib
import math
import os
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PatchCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from . import analysis as an
from .flags import FLAGS, LABEL as FLAG_LABEL, is_flagged

DPI = 200
FIGSIZE = {
    "fig1": (6.0, 6.0),
    "fig2": (6.0, 7.5),
    "fig3": (6.0, 7.5),
    "fig4": (6.0, 7.0),
    "normality": (10.0, 4.0),
    "failing_fraction": (12.0, 4.0),
    "size_check": (10.0, 4.5),
}
STRESS_LABEL = "(P*/m$^2$)"
_COLOURS = ("#1b6ca8", "#d1495b", "#2e933c", "#edae49", "#6a4c93", "#00798c", "#8d6a9f")
_MARKERS = ("o", "s", "D", "^", "v", "P", "X")
# Figure 3 (SPEC 9): kv = 25 triangles, 100 squares, 2000 diamonds
_KV_MARKERS = {25.0: "^", 100.0: "s", 2000.0: "D"}
_MU_MARKERS = {0.1: "o", 0.5: "s", 1.0: "^"}


FLAG_STYLE = dict(s=120, facecolors="none", edgecolors="#e41a1c", linewidths=1.5, zorder=8)


def mark_flagged(ax, x, y):
    """A red open circle over each flagged point (x, y), labelled once per axes."""
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    if not x.size:
        return None
    label = "_nolegend_" if FLAG_LABEL in ax.get_legend_handles_labels()[1] else FLAG_LABEL
    return ax.scatter(x, y, label=label, gid="flagged", **FLAG_STYLE)


def pixel_size(name: str) -> tuple:
    """(width, height) in pixels of the PNG of figure ``name``."""
    w, h = FIGSIZE[name]
    return int(round(w * DPI)), int(round(h * DPI))


def _figure(name: str) -> Figure:
    fig = Figure(figsize=FIGSIZE[name], dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path) -> tuple:
    """Write ``path`` (PNG, DPI) and the PDF beside it, each through a temporary name."""
    png = Path(path)
    if png.suffix.lower() != ".png":
        raise ValueError(f"figure path must end in .png, got {path}")
    png.parent.mkdir(parents=True, exist_ok=True)
    pdf = png.with_suffix(".pdf")
    for target, fmt, meta in ((png, "png", {"Software": None}),
                              (pdf, "pdf", {"CreationDate": None, "Creator": None})):
        tmp = target.with_name(f".{target.name}.part")
        try:
            fig.savefig(tmp, format=fmt, dpi=DPI, metadata=meta)
            os.replace(tmp, target)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
    return png, pdf


def _zero_nan(a):
    a = np.asarray(a, float)
    return np.where(np.isfinite(a), a, 0.0)


def _style(yc: xr.Dataset, k: int):
    """Colour and marker of the k-th curve of ``yc``."""
    value = yc["curve_value"].values[k]
    key = yc.attrs["curve_key"]
    table = {"kv": _KV_MARKERS, "mu": _MU_MARKERS}.get(key, {})
    marker = _MARKERS[k % len(_MARKERS)]
    if key in ("kv", "mu"):
        marker = table.get(float(value), marker)
    return _COLOURS[k % len(_COLOURS)], marker


def _curve_name(curve: str) -> str:
    key, _, value = curve.partition("=")
    name = {"mu": r"$\mu$", "kv": r"$k_v$", "t": "$t$", "size": "size"}.get(key, key)
    unit = {"kv": r" N s m$^{-1}$", "t": " s"}.get(key, "")
    return f"{name} = {value}{unit}"


def _pm(value: float, std: float) -> str:
    return f"{value:.2f}" + ("" if not math.isfinite(std) else f" $\\pm$ {std:.2f}")


def _draw_curve(ax, a: an.CurveAnalysis, colour, marker, label, ellipse=True):
    """Points with their mirrors (open markers), error bars from the sample spread (std
    over runs), the whole curve as a thin line, and the fitted ellipse dashed."""
    p = a.points
    kw = dict(color=colour, ms=5, capsize=2, elinewidth=0.8, lw=0)
    ax.errorbar(p.sigma_c, p.sigma_v, xerr=_zero_nan(p.sigma_c_std), yerr=_zero_nan(p.sigma_v_std),
                fmt=marker, mfc=colour, label=label, **kw)
    mirror = ~np.isclose(p.ratio, 1.0)
    ax.errorbar(p.sigma_v[mirror], p.sigma_c[mirror], xerr=_zero_nan(p.sigma_v_std[mirror]),
                yerr=_zero_nan(p.sigma_c_std[mirror]), fmt=marker, mfc="white", **kw)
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
    vals = np.concatenate([np.r_[a.points.sigma_c + _zero_nan(a.points.sigma_c_std),
                                 a.points.sigma_v + _zero_nan(a.points.sigma_v_std),
                                 a.points.sigma_c - _zero_nan(a.points.sigma_c_std),
                                 a.points.sigma_v - _zero_nan(a.points.sigma_v_std)]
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
    fig = _figure(name)
    ax = fig.add_subplot()
    lo, hi = _extent(analyses, grow=0.12 if vector_curve else 0.0)
    _principal_axes_frame(ax, lo, hi)
    for k, a in enumerate(analyses):
        colour, marker = _style(yc, k)
        label = _curve_name(a.curve)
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
        notes.append(f"arrows: strain-rate vectors at the {_curve_name(va.curve)} points")
    floors = [float(np.nanmax(np.abs(a.normality_floor))) for a in analyses
              if np.any(np.isfinite(a.normality_floor))]
    if floors:
        notes.append("angles from neighbouring points; the same estimate gives up to "
                     f"{max(floors):.1f}$^\\circ$ on an exactly normal ellipse")
    _legend_below(fig, ax, "\n".join(notes))
    ax.set_title(title, fontsize=9)
    return _save(fig, path)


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
    fig = _figure("fig4")
    ax = fig.add_subplot()
    lo, hi = _extent(analyses)
    _principal_axes_frame(ax, lo, hi)
    for k, a in enumerate(analyses):
        colour, marker = _style(divergence, k)
        x = an.axis_intercepts(a.points.sigma_c, a.points.sigma_v, a.points.ratio,
                               origin_tolerance)
        _draw_curve(ax, a, colour, marker, f"{_curve_name(a.curve)}: {x['verdict']}",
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
    return _save(fig, path)


# --------------------------------------------------------------------------------------
# Figure 1: the control area
# --------------------------------------------------------------------------------------


def _images(pos: np.ndarray, reach: np.ndarray, cell: np.ndarray):
    """Periodic images of points whose reach crosses a side of the cell: (positions, index)."""
    out, idx = [pos], [np.arange(pos.shape[0])]
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            if sx == sy == 0:
                continue
            shifted = pos + np.array([sx, sy]) * cell
            near = ((shifted[:, 0] + reach > 0) & (shifted[:, 0] - reach < cell[0])
                    & (shifted[:, 1] + reach > 0) & (shifted[:, 1] - reach < cell[1]))
            out.append(shifted[near])
            idx.append(np.nonzero(near)[0])
    return np.concatenate(out), np.concatenate(idx)


def fig1(snapshot: xr.Dataset, path, bar_length: Optional[float] = None,
         max_bar_width: Optional[float] = None) -> tuple:
    """Figure 1: the periodic control area, disks with their periodic images at the edges
    (clipped to the cell), and a bar at every contact centred on the contact point, along
    the contact force F = fn n + ft t (t = (-n_y, n_x)), so its angle from the normal shows
    the tangential/normal ratio, and its width proportional to |F|. Failing contacts
    (fn at P*, when the snapshot has a ``pstar`` attribute) are drawn red.

    ``snapshot``: x(disk, axis), radius(disk), cell(axis), and per contact pairs(contact,
    end), point(contact, axis), normal(contact, axis), fn(contact), ft(contact).
    Defaults: bars half a mean diameter long, at most a fifth of it wide."""
    cell = np.asarray(snapshot["cell"].values, float)
    x = np.mod(np.asarray(snapshot["x"].values, float), cell)
    r = np.asarray(snapshot["radius"].values, float)
    d_mean = 2.0 * float(np.mean(r))
    bar_length = 0.5 * d_mean if bar_length is None else bar_length
    max_bar_width = 0.2 * d_mean if max_bar_width is None else max_bar_width

    fig = _figure("fig1")
    ax = fig.add_subplot()
    clip = Rectangle((0, 0), cell[0], cell[1], transform=ax.transData)
    xi, ii = _images(x, r, cell)
    disks = PatchCollection([Circle(tuple(c), r[k]) for c, k in zip(xi, ii)],
                            facecolor="0.88", edgecolor="0.45", linewidth=0.25)
    disks.set_clip_path(clip)
    ax.add_collection(disks)

    n_contacts = snapshot.sizes.get("contact", 0)
    note = f"{x.shape[0]} disks, {n_contacts} contacts"
    if n_contacts:
        point = np.mod(np.asarray(snapshot["point"].values, float), cell)
        n = np.asarray(snapshot["normal"].values, float)
        fn = np.asarray(snapshot["fn"].values, float)
        ft = np.asarray(snapshot["ft"].values, float)
        t = np.column_stack([-n[:, 1], n[:, 0]])
        F = fn[:, None] * n + ft[:, None] * t
        mag = np.hypot(F[:, 0], F[:, 1])
        fmax = float(np.max(mag)) if np.max(mag) > 0 else 1.0
        along = F / np.where(mag > 0, mag, 1.0)[:, None]
        along[mag == 0] = n[mag == 0]
        across = np.column_stack([-along[:, 1], along[:, 0]])
        half_l = 0.5 * bar_length
        half_w = 0.5 * max_bar_width * mag / fmax
        pi, ci = _images(point, np.full(point.shape[0], half_l), cell)
        a, c = along[ci], across[ci]
        hw = half_w[ci][:, None]
        corners = np.stack([pi - half_l * a - hw * c, pi + half_l * a - hw * c,
                            pi + half_l * a + hw * c, pi - half_l * a + hw * c], axis=1)
        pstar = snapshot.attrs.get("pstar")
        failing = (fn >= (1 - 1e-9) * float(pstar) if pstar is not None
                   else np.zeros(fn.size, bool))
        colours = np.where(failing[ci], "#c0392b", "black")
        bars = PolyCollection(corners, facecolors=colours, edgecolors="none")
        bars.set_clip_path(clip)
        ax.add_collection(bars)
        ratio = np.abs(ft) / np.where(fn > 0, fn, np.nan)
        note += (f"; bar width $\\propto$ |F| (widest: {fmax / float(pstar):.2f} P*)"
                 if pstar is not None else f"; bar width $\\propto$ |F| (widest: {fmax:.3g} N)")
        if np.any(np.isfinite(ratio)):
            note += f"\nmean |ft|/fn = {np.nanmean(ratio):.2f}"
        if pstar is not None:
            note += f", failing (red): {np.mean(failing):.0%}"
    ax.add_patch(Rectangle((0, 0), cell[0], cell[1], fill=False, ec="k", lw=1.0))
    ax.set_xlim(0, cell[0])
    ax.set_ylim(0, cell[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    when = f" at t = {float(snapshot.attrs['time']):.3g} s" if "time" in snapshot.attrs else ""
    ax.set_title(f"Periodic control area{when}", fontsize=9)
    ax.text(0.5, -0.12, note, transform=ax.transAxes, ha="center", va="top", fontsize=7)
    if is_flagged(snapshot.attrs):
        which = ", ".join(f"{k} = 1" for k in FLAGS if int(snapshot.attrs.get(k, 0)))
        ax.text(0.5, 0.5, f"{FLAG_LABEL}: {which}", transform=ax.transAxes, ha="center",
                va="center", fontsize=10, color="#e41a1c", gid="flagged",
                bbox=dict(facecolor="white", edgecolor="#e41a1c", alpha=0.85))
    return _save(fig, path)


# --------------------------------------------------------------------------------------
# the normal flow rule, failing contacts, size check
# --------------------------------------------------------------------------------------


def fig_normality(yield_curves: Sequence[xr.Dataset], path) -> tuple:
    """Deviation from the normal flow rule against the strain-rate ratio, one panel per set:
    the signed angle from the outward normal of the measured curve (neighbouring points) to
    the strain-rate vector; dotted: the same estimate on an exactly normal ellipse, the
    resolution of the method at those ratios."""
    fig = _figure("normality")
    axes = fig.subplots(1, max(len(yield_curves), 1), sharey=True, squeeze=False)[0]
    for ax, yc in zip(axes, yield_curves):
        for k, curve in enumerate(yc["curve"].values):
            a = an.analyse_curve(yc, str(curve), n_boot=0)
            colour, marker = _style(yc, k)
            ax.plot(a.points.ratio, a.normality, "-", marker=marker, color=colour, ms=4, lw=1,
                    label=f"{_curve_name(a.curve)}: {a.mean_normality:.1f}$^\\circ$ mean, "
                          f"{a.max_normality:.1f}$^\\circ$ max")
            ax.plot(a.points.ratio, a.normality_floor, ":", color=colour, lw=0.8)
            f = np.asarray(a.points.flagged, bool)
            mark_flagged(ax, a.points.ratio[f], a.normality[f])
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_title(f"{yc.attrs['set']} set", fontsize=9)
        ax.set_xlabel(r"strain-rate ratio $\dot\epsilon_v/\dot\epsilon_c$")
        ax.legend(fontsize=6, loc="best")
        ax.invert_xaxis()
    axes[0].set_ylabel("strain rate from outward normal (deg)")
    return _save(fig, path)


def fig_failing_fraction(yield_curves: Sequence[xr.Dataset], experiments: Sequence[xr.Dataset],
                         path) -> tuple:
    """Failing-contact fraction and coordination number against K = <d> e_c kv / P*, every
    (curve, ratio) of the sets given (colour: strain-rate ratio, marker: set), and for the
    ``experiments`` given both over time, interval by interval."""
    fig = _figure("failing_fraction")
    ax_f, ax_z, ax_t = fig.subplots(1, 3)
    vmin = min(float(np.nanmin(yc["ratio"])) for yc in yield_curves) if yield_curves else -1
    vmax = max(float(np.nanmax(yc["ratio"])) for yc in yield_curves) if yield_curves else 1
    sc = None
    for k, yc in enumerate(yield_curves):
        has = yc["n_runs"].values > 0
        K = yc["K"].values[has]
        ratio = np.broadcast_to(yc["ratio"].values, has.shape)[has]
        m = _MARKERS[k % len(_MARKERS)]
        for ax, var in ((ax_f, "failing_fraction"), (ax_z, "coordination")):
            sc = ax.scatter(K, yc[var].values[has], c=ratio, cmap="viridis", vmin=vmin, vmax=vmax,
                            marker=m, s=22, edgecolors="k", linewidths=0.3,
                            label=f"{yc.attrs['set']} set")
            f = an.point_flags(yc)[has]
            mark_flagged(ax, K[f], yc[var].values[has][f])
    for ax, lab in ((ax_f, "failing-contact fraction"), (ax_z, "coordination number")):
        ax.set_xscale("log")
        ax.set_xlabel(r"$K = \langle d\rangle\,\dot\epsilon_c\,k_v / P^*$")
        ax.set_ylabel(lab)
        if yield_curves:
            ax.legend(fontsize=6.5, loc="best")
    if sc is not None:
        fig.colorbar(sc, ax=[ax_f, ax_z], label=r"$\dot\epsilon_v/\dot\epsilon_c$", shrink=0.85)
    ax_t2 = ax_t.twinx()
    for k, ds in enumerate(experiments):
        colour = _COLOURS[k % len(_COLOURS)]
        a = ds.attrs
        t = ds["time"].values
        ax_t.plot(t, ds["failing_fraction"].values, "-o", color=colour, ms=3, lw=1,
                  label=f"$\\mu$={float(a['mu']):g}, $k_v$={float(a['kv']):g}, "
                        f"ratio {float(a['ratio']):g} ({a['orientation']})")
        ax_t2.plot(t, ds["coordination"].values, "--s", color=colour, ms=3, lw=1, mfc="white")
        if is_flagged(a):
            mark_flagged(ax_t, t, ds["failing_fraction"].values)
            mark_flagged(ax_t2, t, ds["coordination"].values)
    ax_t.set_xlabel("time (s), end of interval")
    ax_t.set_ylabel("failing-contact fraction (solid)")
    ax_t2.set_ylabel("coordination number (dashed)")
    if experiments:
        ax_t.legend(fontsize=6, loc="best")
    else:
        ax_t.text(0.5, 0.5, "no experiments given", ha="center", transform=ax_t.transAxes)
    ax_t.set_title("per interval", fontsize=9)
    return _save(fig, path)


def fig_size_check(size: xr.Dataset, path) -> tuple:
    """The size check: per strain-rate ratio, sigma_c and sigma_v of the doubled CA against
    the normal-CA samples (mean, min-max range as bars, std as a band), with the verdict of
    :func:`floedem.analysis.size_check_verdict`."""
    table = an.size_check(size)
    verdict = an.size_check_verdict(table)
    fig = _figure("size_check")
    axes = fig.subplots(1, 2)
    for ax, s, sym in zip(axes, ("sigma_c", "sigma_v"), (r"$\sigma_c$", r"$\sigma_v$")):
        r = table["ratio"].values
        mean = table[f"{s}_normal_mean"].values
        lo, hi = table[f"{s}_normal_min"].values, table[f"{s}_normal_max"].values
        std = _zero_nan(table[f"{s}_normal_std"].values)
        ax.fill_between(r, mean - std, mean + std, color="#1b6ca8", alpha=0.15,
                        label="normal CA, mean $\\pm$ std")
        ax.errorbar(r, mean, yerr=[mean - lo, hi - mean], fmt="s", color="#1b6ca8", capsize=3,
                    ms=4, label="normal CA, mean and range (samples)")
        inside = table[f"{s}_within_spread"].values.astype(bool)
        d = table[f"{s}_doubled"].values
        ax.plot(r[inside], d[inside], "D", color="#2e933c", ms=5, label="doubled CA, within")
        ax.plot(r[~inside], d[~inside], "D", color="#d1495b", ms=5, label="doubled CA, outside")
        f = table["flagged"].values.astype(bool)
        mark_flagged(ax, np.r_[r[f], r[f]], np.r_[mean[f], d[f]])
        ax.set_xlabel(r"strain-rate ratio $\dot\epsilon_v/\dot\epsilon_c$")
        ax.set_ylabel(f"{sym} {STRESS_LABEL}")
        ax.invert_xaxis()
        ax.legend(fontsize=6.5, loc="best")
    fig.suptitle(f"Size check: {verdict}", fontsize=9)
    return _save(fig, path)
