"""A campaign's figures (docs/running.md, "Your own campaign"): the yield curves of one set,
as Figures 2 and 3 draw theirs (points with mirrors, spread, fitted Hibler ellipse dashed,
e and the flow-rule deviation in the legend), and every set's curves overlaid, a colour per
set. Stresses in P*/m^2."""

from __future__ import annotations

from typing import Mapping

import numpy as np
import xarray as xr

from .. import analysis as an
from .canvas import new_figure, save
from .style import COLOURS, MARKERS, curve_name, curve_style
from .yield_curves import _draw_curve, _extent, _legend_below, _pm, _principal_axes_frame

SIZE = (6.0, 7.5)
NOTE = ("filled: measured, open: mirror, dashed: fitted Hibler ellipse, error bars: std over "
        "samples and orientations")


def _label(a: an.CurveAnalysis) -> str:
    label = curve_name(a.curve)
    if a.fit is not None:
        label += f": e = {_pm(a.fit.e, a.e_std)}, P = {a.fit.P:.2f}"
    return label + f"; flow rule {a.mean_normality:.1f}$^\\circ$ mean"


def set_figure(yc: xr.Dataset, path, n_boot: int = 200) -> tuple:
    """The yield curves of one set of a campaign."""
    analyses = [an.analyse_curve(yc, str(c), n_boot=n_boot) for c in yc["curve"].values]
    fig = new_figure("campaign", size=SIZE)
    ax = fig.add_subplot()
    _principal_axes_frame(ax, *_extent(analyses))
    for k, a in enumerate(analyses):
        colour, marker = curve_style(yc, k)
        _draw_curve(ax, a, colour, marker, _label(a))
    _legend_below(fig, ax, NOTE)
    mu, kv = np.unique(yc["mu"].values), np.unique(yc["kv"].values)
    fixed = ([f"$\\mu$ = {mu[0]:g}"] if mu.size == 1 else []) + \
        ([f"$k_v$ = {kv[0]:g} N s m$^{{-1}}$"] if kv.size == 1 else [])
    ax.set_title(f"Yield curves, set {yc.attrs['set']}"
                 + (f" ({', '.join(fixed)})" if fixed else ""), fontsize=9)
    return save(fig, path)


def overlay_figure(curves: Mapping[str, xr.Dataset], path) -> tuple:
    """Every set's curves in one frame: a colour per set, a marker per curve within it."""
    analyses = {s: [an.analyse_curve(yc, str(c), n_boot=0) for c in yc["curve"].values]
                for s, yc in curves.items()}
    fig = new_figure("campaign", size=SIZE)
    ax = fig.add_subplot()
    _principal_axes_frame(ax, *_extent([a for v in analyses.values() for a in v]))
    for j, (s, group) in enumerate(analyses.items()):
        for k, a in enumerate(group):
            _draw_curve(ax, a, COLOURS[j % len(COLOURS)], MARKERS[k % len(MARKERS)],
                        f"{s}, {_label(a)}")
    _legend_below(fig, ax, NOTE)
    ax.set_title("Yield curves, every set of the campaign", fontsize=9)
    return save(fig, path)


def atlas_figure(atlas: xr.Dataset, path) -> tuple:
    """A yield atlas (:func:`floedem.analysis.yield_atlas`): the fitted ellipse's aspect ratio
    e and strength P against mu, one line per kv, with two standard errors over samples."""
    fig = new_figure("campaign", size=(9.0, 4.0))
    axes = fig.subplots(1, 2)
    pstar = float(atlas.attrs["pstar"])
    for k, kv in enumerate(atlas["kv"].values):
        at = atlas.sel(kv=kv)
        for ax, name, scale in ((axes[0], "ellipse_aspect_ratio", 1.0),
                                (axes[1], "ellipse_strength", pstar)):
            y = at[name].values / scale
            se = at[f"{name}_standard_error"].values / scale
            ax.errorbar(at["mu"].values, y, yerr=2 * np.where(np.isfinite(se), se, 0.0),
                        fmt=MARKERS[k % len(MARKERS)] + "-", color=COLOURS[k % len(COLOURS)],
                        ms=5, capsize=2, lw=1.0, label=f"$k_v$ = {kv:g} N s m$^{{-1}}$")
    axes[0].set_ylabel("ellipse aspect ratio e")
    axes[1].set_ylabel("ellipse strength P (P*/m$^2$)")
    for ax in axes:
        ax.set_xlabel(r"friction $\mu$")
    axes[0].axhline(2.0, color="0.6", ls=":", lw=0.8)
    axes[0].legend(fontsize=7, frameon=False)
    fig.suptitle("Yield atlas: fitted Hibler ellipse against friction per kv "
                 "(error bars: two standard errors over samples; dotted: e = 2)", fontsize=8)
    return save(fig, path)


def concentration_figure(samples, densities, fits, laws: Mapping, series: Mapping, path) -> tuple:
    """Strength against concentration (:func:`floedem.analysis.concentration_fits`): left,
    ln P against the area fraction A with the exponential fit and Hibler's C = 20 through the
    densest point; right, P against A - A_J on log axes with the power law. Points: the
    density's mean with two standard errors over samples; dots: each sample."""
    fig = new_figure("campaign", size=(9.0, 4.2))
    axes = fig.subplots(1, 2)
    names = {"isotropic": "isotropic (e$_v$ = e$_c$)", "pure_shear": "pure shear (e$_v$ = -e$_c$)"}
    for k, (kind, law) in enumerate(laws.items()):
        colour, marker = COLOURS[k % len(COLOURS)], MARKERS[k % len(MARKERS)]
        d = densities[densities["point"] == kind]
        s = samples[samples["point"] == kind]
        value = fits[fits["point"] == kind].set_index("quantity")
        a_fine = np.linspace(d["area_fraction"].min(), d["area_fraction"].max(), 100)
        slope = value.loc["d_ln_P_dA_area_fraction"]
        top = d.iloc[-1]
        for ax, x_of in ((axes[0], lambda a: a), (axes[1], lambda a: a - law.a_j)):
            ax.plot(x_of(s["area_fraction"]), s["strength"], ".", color=colour, ms=3, alpha=0.5)
            ax.errorbar(x_of(d["area_fraction"]), d["strength"],
                        xerr=2 * d["area_fraction_se"].fillna(0),
                        yerr=2 * d["strength_se"].fillna(0), fmt=marker, color=colour, ms=5,
                        capsize=2, lw=1.0, label=f"{names[kind]}")
            ax.plot(x_of(a_fine), law(a_fine), "-", color=colour, lw=0.9)
        axes[0].plot(a_fine, top["strength"] * np.exp(slope["value"] * (a_fine - top["area_fraction"])),
                     "--", color=colour, lw=0.9,
                     label=f"exp fit: d ln P/dA = {_pm(slope['value'], slope['se'])}")
        axes[0].plot(a_fine, top["strength"] * np.exp(an.HIBLER_C * (a_fine - top["area_fraction"])),
                     ":", color=colour, lw=0.9, label=f"C = {an.HIBLER_C:g} through the densest point"
                     if k == 0 else None)
        axes[1].plot([], [], "-", color=colour, lw=0.9,
                     label=(f"P$_0$ (A - A$_J$)$^\\beta$: A$_J$ = {law.a_j:.4f}, "
                            f"$\\beta$ = {law.beta:.2f}"))
    jam = fits[(fits["point"] == "preparation") & (fits["quantity"] == "jamming_A_J")]
    axes[0].axvline(float(jam["value"].iloc[0]), color="0.5", ls="-.", lw=0.8,
                    label="the preparation's jamming point")
    axes[0].set_yscale("log")
    axes[1].set_xscale("log")
    axes[1].set_yscale("log")
    axes[0].set_xlabel("area fraction A over the yield point's window")
    axes[1].set_xlabel("A - A$_J$ (the power law's A$_J$)")
    for ax in axes:
        ax.set_ylabel("strength (P*/m$^2$)")
        ax.legend(fontsize=6, frameon=False)
    fig.suptitle(f"Strength against concentration, $\\mu$ = {series['mu']:g}, "
                 f"$k_v$ = {series['kv']:g} N s m$^{{-1}}$ (error bars: two standard errors "
                 f"over samples; dots: samples)", fontsize=8)
    return save(fig, path)
