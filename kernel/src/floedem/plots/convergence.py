"""The figures of the run-time-against-error study (:mod:`floedem.studies.convergence`), from
the stored study alone: run time against error, and the misses and false flags of every
candidate flag (:mod:`floedem.studies.flag_quality`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..checks import CHATTER_THRESHOLD
from ..step_check import STEP_CHECK_THRESHOLD
from ..studies import convergence as cv, flag_quality as fq
from .canvas import new_figure, save
from .style import KV_MARKERS as _MARKERS, mark_flagged

_COLOURS = {25.0: "#1b6ca8", 100.0: "#d1495b", 2000.0: "#2e933c"}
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
    same in pure shear for each N against its own finest run; (c) the chatter statistic and
    (d) the half-step check against the error of every judged run
    (:func:`floedem.studies.flag_quality.judged_runs`), with their thresholds. Flagged runs (a
    setting with one, in (a)) are marked (:func:`floedem.plots.style.mark_flagged`)."""
    df = cv.runs_frame(ds)
    cases = cv.cases_frame(ds)
    main_n = int(ds.attrs["main_N"])
    m0 = float(ds.attrs["neighbour_margin"])
    fig = new_figure("runtime_vs_error")
    ax_a, ax_b, ax_c, ax_d = fig.subplots(1, 4)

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

    runs = fq.judged_runs(ds)
    for ax, column, threshold, ylabel, title in (
            (ax_c, "chatter", CHATTER_THRESHOLD, "chatter fraction", "(c) chatter (old flag)"),
            (ax_d, "step_check_change", STEP_CHECK_THRESHOLD,
             "stress change at half the step", "(d) half-step check (the flag)")):
        for kv in sorted(runs.kv.unique()):
            d = runs[runs.kv == kv]
            ax.scatter(np.maximum(d.rel_error, _FLOOR), np.maximum(d[column], 1e-9), s=10,
                       marker=_MARKERS.get(kv, "o"), color=_colour(kv), label=f"$k_v$ = {kv:g}")
        f = runs.flagged.to_numpy(bool)
        mark_flagged(ax, np.maximum(runs.rel_error, _FLOOR)[f], np.maximum(runs[column], 1e-9)[f])
        _tolerances(ax)
        ax.axhline(threshold, color="r", lw=1, label=f"threshold {threshold:.2g}")
        ax.set(xscale="log", yscale="log", xlabel="error (mean stress and $\\sigma_1'$, over the "
               "mean stress)", ylabel=ylabel, title=title)
        ax.legend(fontsize=7)

    return save(fig, path)[0]


_FAMILIES = (  # panel title, indicator names (a trailing "_w": every window)
    ("(a) chatter (the old flag)", ("chatter",)),
    ("(b) the experiments' flag: half-step check", ("step_check", "flagged")),
    ("(c) stress change at half the step, by window", ("step_change_w",)),
    ("(d) failing-fraction change at half the step", ("failing_change_w",)),
    ("(e) kinetic-energy change at half the step", ("kinetic_change_w",)),
    ("(f) safety factor", ("safety_factor",)),
)
_LABELS = {"step_check": "step_check_change alone",
           "flagged": "flagged: where the run chatters, or above_stable_limit"}
_WINDOW_COLOURS = ("#1b6ca8", "#d1495b", "#2e933c", "#6a4c93", "#e07a1f", "#555555")


def plot_flag_quality(table, path) -> Path:
    """results/figures/flag_quality.png from the table of
    :func:`floedem.studies.flag_quality.flag_quality`: for each candidate indicator, the share of the
    runs past the tolerance that it misses (dashed) and of the runs under 0.5% error that it
    flags (solid) against its threshold; the experiments' thresholds are marked (dots)."""
    fig = new_figure("flag_quality")
    axes = fig.subplots(2, 3).ravel()
    for ax, (title, wanted) in zip(axes, _FAMILIES):
        names = [n for n in dict.fromkeys(table.indicator)
                 if any(n.startswith(w) if w.endswith("_w") else n == w for w in wanted)]
        active = []  # thresholds where the curves still change
        for k, name in enumerate(names):
            d = table[table.indicator == name].sort_values("threshold")
            colour = _WINDOW_COLOURS[k % len(_WINDOW_COLOURS)]
            n_high = max(int(d.n_high.iloc[0]), 1)
            n_quiet = max(int(d.n_quiet.iloc[0]), 1)
            prefix = next((w for w in wanted if w.endswith("_w") and name.startswith(w)), None)
            label = f"window {name[len(prefix):]}" if prefix else _LABELS.get(name)
            ax.plot(d.threshold, d.false_flags / n_quiet, color=colour, label=label)
            ax.plot(d.threshold, d.missed / n_high, color=colour, ls="--")
            moving = d[(d.false_flags < d.n_quiet) & (d.missed < d.n_high)]
            active += moving.threshold.tolist()
            for j, (_, r) in enumerate(d[d.own == 1].iterrows()):
                ax.plot([r.threshold] * 2, [r.false_flags / n_quiet, r.missed / n_high], "o",
                        color=colour, ms=4)
                ax.annotate(f"{r.threshold:.2g}: missed {r.missed} of {r.n_high}, "
                            f"false flags {r.false_flags} of {r.n_quiet}",
                            (r.threshold, 0.6 - 0.08 * k), fontsize=7, xytext=(4, 0),
                            textcoords="offset points", color=colour)
        if active:
            ax.set_xlim(min(active) / 10, max(active) * 10)
        ax.axhline(0.05, color="0.5", ls=":", lw=0.8)
        ax.set(xscale="log", ylim=(-0.02, 1.02), xlabel="threshold", ylabel="share of runs",
               title=title)
        if any(n in _LABELS or any(n.startswith(w) for w in wanted if w.endswith("_w"))
               for n in names):
            ax.legend(fontsize=7, loc="center left", title="solid: false flags (error < 0.5%)\n"
                      "dashed: missed (error > 1%)", title_fontsize=7)
    return save(fig, path)[0]
