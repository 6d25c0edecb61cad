"""The run-time-against-error figure (results/figures/runtime_vs_error.png), from the stored
study alone (:mod:`floedem.convergence`)."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from . import convergence as cv
from .plots import mark_flagged

DPI = 200
FIGSIZE = (15.0, 4.8)
_COLOURS = {25.0: "#1b6ca8", 100.0: "#d1495b", 2000.0: "#2e933c"}
_MARKERS = {25.0: "^", 100.0: "s", 2000.0: "D"}  # as Figure 3 (SPEC 9)
_N_STYLES = ("-", "--", ":", "-.")
_FLOOR = 1e-6  # errors below this are drawn on it


def _colour(kv):
    return _COLOURS.get(float(kv), "#6a4c93")


def _tolerances(ax, horizontal=False):
    line = ax.axhline if horizontal else ax.axvline
    line(cv.TOLERANCE, color="k", ls="--", lw=0.8)
    line(cv.QUIET, color="0.5", ls=":", lw=0.8)


def plot_runtime_vs_error(ds: xr.Dataset, path) -> Path:
    """(a) wall time per experiment against the error, one curve per kv, at the sweep's N:
    the largest error over the strain-rate ratios and the mean wall time at each safety
    factor (labelled), the reference drawn at its estimated error (open marker); (b) the
    same in pure shear for each N against its own finest run; (c) the chatter statistic
    against the error of every run, with :data:`floedem.convergence.CHATTER_THRESHOLD`.
    Flagged runs (a setting with one, in (a)) are marked (:func:`floedem.plots.mark_flagged`)."""
    df = cv.runs_frame(ds)
    cases = cv.cases_frame(ds)
    main_n = int(ds.attrs["main_N"])
    m0 = float(ds.attrs["neighbour_margin"])
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    ax_a, ax_b, ax_c = fig.subplots(1, 3)

    sweep = df[(df.kind == "sweep") & (df.neighbour_margin == m0)]
    for kv in sorted(sweep.kv.unique()):
        d = sweep[(sweep.kv == kv) & (sweep.N == main_n)]
        g = d.groupby("safety_factor").agg(err=("rel_error", "max"), wall=("wall_s", "mean"),
                                            flagged=("flagged", "any"))
        c = cases[(cases.kv == kv) & (cases.N == main_n)]
        est = np.nanmax(np.concatenate([c.richardson_first_order.values,
                                        c.sensitivity_floor.values]))
        ref = g.index.min()
        rest = g[g.index > ref]
        ax_a.plot(np.maximum(rest.err, _FLOOR), rest.wall, marker=_MARKERS.get(kv, "o"),
                  color=_colour(kv), label=f"$k_v$ = {kv:g}")
        ax_a.plot([max(est, _FLOOR)], [g.wall[ref]], marker=_MARKERS.get(kv, "o"),
                  mfc="none", color=_colour(kv), ls="none")
        for sf, row in g.iterrows():
            x = max(row.err if sf > ref else est, _FLOOR)
            ax_a.annotate(f"{sf:g}", (x, row.wall), fontsize=6, xytext=(3, 2),
                          textcoords="offset points", color=_colour(kv))
            if row.flagged:
                mark_flagged(ax_a, [x], [row.wall])
    _tolerances(ax_a)
    ax_a.set(xscale="log", yscale="log", xlabel="error (largest over the strain-rate ratios)",
             ylabel="wall time per experiment (s)",
             title=f"(a) safety-factor sweep, N = {main_n}, $\\mu$ = {ds.attrs['mu']:g}")
    ax_a.legend(fontsize=7, title="open: reference at its estimated error\n(Richardson or "
                                   "sensitivity floor)", title_fontsize=6)

    for kv in sorted(sweep.kv.unique()):
        d = sweep[(sweep.kv == kv) & (sweep.ratio == -1.0)]
        for k, n in enumerate(sorted(d.N.unique())):
            g = d[d.N == n].sort_values("safety_factor")
            g = g[g.safety_factor > g.safety_factor.min()]
            ax_b.plot(np.maximum(g.rel_error, _FLOOR), g.wall_s, marker=_MARKERS.get(kv, "o"),
                      ls=_N_STYLES[k % len(_N_STYLES)], color=_colour(kv), ms=4,
                      label=f"$k_v$ = {kv:g}, N = {n}")
            f = g.flagged.to_numpy(bool)
            mark_flagged(ax_b, np.maximum(g.rel_error, _FLOOR)[f], g.wall_s[f])
    _tolerances(ax_b)
    ax_b.set(xscale="log", yscale="log", xlabel="error against the same N's finest run",
             ylabel="wall time per experiment (s)", title="(b) N, pure shear")
    ax_b.legend(fontsize=6, ncol=1)

    runs = df[df.kind != "perturbed"]
    for kv in sorted(runs.kv.unique()):
        d = runs[runs.kv == kv]
        ax_c.scatter(np.maximum(d.rel_error, _FLOOR), np.maximum(d.chatter, 1e-9), s=10,
                     marker=_MARKERS.get(kv, "o"), color=_colour(kv), label=f"$k_v$ = {kv:g}")
        f = d.flagged.to_numpy(bool)
        mark_flagged(ax_c, np.maximum(d.rel_error, _FLOOR)[f], np.maximum(d.chatter, 1e-9)[f])
    _tolerances(ax_c)
    ax_c.axhline(cv.CHATTER_THRESHOLD, color="r", lw=1,
                 label=f"threshold {cv.CHATTER_THRESHOLD:.2g}")
    ax_c.set(xscale="log", yscale="log", xlabel="error", ylabel="chatter fraction",
             title="(c) chatter flags the inaccurate runs")
    ax_c.legend(fontsize=7)

    png = Path(path)
    png.parent.mkdir(parents=True, exist_ok=True)
    tmp = png.with_name(f".{png.name}.part")
    try:
        fig.savefig(tmp, format="png", dpi=DPI, metadata={"Software": None})
        os.replace(tmp, png)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    return png
