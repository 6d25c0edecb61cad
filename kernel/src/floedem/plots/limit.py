"""The figure of the infinite-viscosity limit (:mod:`floedem.studies.limit`), from its
tables alone."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..studies.limit import EXPLICIT, IMPLICIT, LIMIT, LimitStudy
from .canvas import new_figure, save


def plot_kv_limit(table: pd.DataFrame, fits: pd.DataFrame, study: LimitStudy, path) -> tuple:
    """``results/figures/kv_limit.png``: left, the yield points (sigma_c, sigma_v) per kv
    (implicit, explicit checks open, the limit black); right, |sigma1' / p - its limit|
    against 1/kv per ratio, p = (sigma_c + sigma_v) / 2, with the noise level dashed."""
    fig = new_figure("kv_limit")
    ax, bx = fig.subplots(1, 2)
    imp = table[table["scheme"] == IMPLICIT]
    colours = dict(zip(study.kv, [f"C{i}" for i in range(len(study.kv))]))
    for kv, g in imp.groupby("kv"):
        ax.plot(g["sigma_c"], g["sigma_v"], "o-", ms=4, color=colours[kv], label=f"kv {kv:g}")
    ex = table[table["scheme"] == EXPLICIT]
    for kv, g in ex.groupby("kv"):
        ax.plot(g["sigma_c"], g["sigma_v"], "s", mfc="none", ms=8,
                color=colours.get(kv, "grey"), label=f"explicit kv {kv:g}")
    lim = table[table["scheme"] == LIMIT]
    ax.plot(lim["sigma_c"], lim["sigma_v"], "k+", ms=10, label="limit kv -> inf")
    flagged = table[table["flagged"] > 0]
    if len(flagged):
        ax.plot(flagged["sigma_c"], flagged["sigma_v"], "o", mfc="none", color="red", ms=11,
                label="flagged")
    ax.set_xlabel("sigma_c (P*/m^2)")
    ax.set_ylabel("sigma_v (P*/m^2)")
    ax.set_title(f"yield points, mu = {study.mu:g}, orientation {study.orientation}")
    ax.legend(fontsize=7)
    ax.set_aspect("equal", adjustable="datalim")
    ratio_colours = [f"C{i}" for i in range(len(study.ratios))]
    for (ratio, g), colour in zip(imp.groupby("ratio", sort=False), ratio_colours):
        q = (g["sigma_dev"] / (0.5 * (g["sigma_c"] + g["sigma_v"]))).values
        f = fits[(fits["ratio"] == ratio)].set_index("quantity")
        lim_q = f.loc["sigma_dev", "limit"] / f.loc["mean_stress", "limit"]
        d = np.abs(q - lim_q)
        bx.loglog(1.0 / g["kv"], np.where(d > 0, d, np.nan), "o-", ms=4, color=colour,
                  label=f"e_v/e_c {ratio:+g}")
        bx.axhline(f.loc["mean_stress", "noise"] / f.loc["mean_stress", "limit"], ls=":",
                   lw=0.7, color=colour)
    bx.set_xlabel("1 / kv (m / (N s))")
    bx.set_ylabel("|sigma1'/p - limit| (dotted: noise of p, relative)")
    bx.set_title("convergence of sigma1' / mean stress")
    bx.legend(fontsize=7)
    return save(fig, path)
