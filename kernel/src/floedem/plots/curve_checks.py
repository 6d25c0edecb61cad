"""Figures beyond the paper from the same yield curves: the normal flow rule (the deviation of
the strain-rate vector from the curve's outward normal), the failing-contact fraction and
coordination number against K = <d> e_c kv / P*, and the size check."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr

from .. import analysis as an
from ..runs.flags import is_flagged
from .canvas import new_figure, save
from .style import COLOURS, MARKERS, STRESS_LABEL, curve_name, curve_style, mark_flagged, zero_nan


def fig_normality(yield_curves: Sequence[xr.Dataset], path) -> tuple:
    """Deviation from the normal flow rule against the strain-rate ratio, one panel per set:
    the signed angle from the outward normal of the measured curve (neighbouring points) to
    the strain-rate vector; dotted: the same estimate on an exactly normal ellipse, the
    resolution of the method at those ratios."""
    fig = new_figure("normality")
    axes = fig.subplots(1, max(len(yield_curves), 1), sharey=True, squeeze=False)[0]
    for ax, yc in zip(axes, yield_curves):
        for k, curve in enumerate(yc["curve"].values):
            a = an.analyse_curve(yc, str(curve), n_boot=0)
            colour, marker = curve_style(yc, k)
            ax.plot(a.points.ratio, a.normality, "-", marker=marker, color=colour, ms=4, lw=1,
                    label=f"{curve_name(a.curve)}: {a.mean_normality:.1f}$^\\circ$ mean, "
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
    return save(fig, path, pdf=True)


def fig_failing_fraction(yield_curves: Sequence[xr.Dataset], experiments: Sequence[xr.Dataset],
                         path) -> tuple:
    """Failing-contact fraction and coordination number against K = <d> e_c kv / P*, every
    (curve, ratio) of the sets given (colour: strain-rate ratio, marker: set), and for the
    ``experiments`` given both over time, interval by interval."""
    fig = new_figure("failing_fraction")
    ax_f, ax_z, ax_t = fig.subplots(1, 3)
    vmin = min(float(np.nanmin(yc["ratio"])) for yc in yield_curves) if yield_curves else -1
    vmax = max(float(np.nanmax(yc["ratio"])) for yc in yield_curves) if yield_curves else 1
    sc = None
    for k, yc in enumerate(yield_curves):
        has = yc["n_runs"].values > 0
        K = yc["K"].values[has]
        ratio = np.broadcast_to(yc["ratio"].values, has.shape)[has]
        m = MARKERS[k % len(MARKERS)]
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
        colour = COLOURS[k % len(COLOURS)]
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
    return save(fig, path, pdf=True)


def fig_size_check(size: xr.Dataset, path) -> tuple:
    """The size check: per strain-rate ratio, sigma_c and sigma_v of the doubled CA against
    the normal-CA samples (mean, min-max range as bars, std as a band), with the verdict of
    :func:`floedem.analysis.size_check_verdict`."""
    table = an.size_check(size)
    verdict = an.size_check_verdict(table)
    fig = new_figure("size_check")
    axes = fig.subplots(1, 2)
    for ax, s, sym in zip(axes, ("sigma_c", "sigma_v"), (r"$\sigma_c$", r"$\sigma_v$")):
        r = table["ratio"].values
        mean = table[f"{s}_normal_mean"].values
        lo, hi = table[f"{s}_normal_min"].values, table[f"{s}_normal_max"].values
        std = zero_nan(table[f"{s}_normal_std"].values)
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
    return save(fig, path, pdf=True)
