"""The figures of the run-time-against-error study (:mod:`floedem.studies.convergence`), from
the stored study alone: run time against error, and the misses and false flags of every
candidate flag (:mod:`floedem.studies.flag_quality`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..core import EXPLICIT, IMPLICIT, SCHEMES
from ..runs.checks import CHATTER_THRESHOLD
from ..runs.step_check import STEP_CHECK_THRESHOLD
from ..studies import convergence as cv, flag_quality as fq
from .canvas import new_figure, save
from .style import KV_MARKERS as _MARKERS, mark_flagged

_COLOURS = {25.0: "#1b6ca8", 100.0: "#d1495b", 2000.0: "#2e933c"}
_N_STYLES = ("-", "--", ":", "-.")
_SOLVER_STYLES = (("--", "x"), (":", "+"), ("-.", "1"), ((0, (1, 3)), "2"))  # implicit: per solver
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
    setting with one, in (a)) are marked (:func:`floedem.plots.style.mark_flagged`). The
    implicit scheme's runs are drawn distinctly: in (a) one broken line per kv and solver
    setting (crosses, against the same explicit references), in (c) and (d) crosses."""
    df = cv.runs_frame(ds, EXPLICIT)
    cases = cv.cases_frame(ds, EXPLICIT)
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
    _plot_implicit(ax_a, cv.runs_frame(ds, IMPLICIT), main_n, m0)
    _tolerances(ax_a)
    ax_a.set(xscale="log", yscale="log", xlabel="error (largest over the strain-rate ratios)",
             ylabel="wall time per experiment (s)",
             title=f"(a) safety-factor sweep, N = {main_n}, $\\mu$ = {ds.attrs['mu']:g}")
    ax_a.legend(fontsize=6, title="open: reference at its estimated error\n(Richardson or "
                                   "sensitivity floor); crosses: implicit", title_fontsize=6)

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

    every = fq.judged_runs(ds)
    runs, implicit = (every[every.scheme == s] for s in SCHEMES)
    for ax, column, threshold, ylabel, title in (
            (ax_c, "chatter", CHATTER_THRESHOLD, "chatter fraction", "(c) chatter (old flag)"),
            (ax_d, "step_check_change", STEP_CHECK_THRESHOLD,
             "stress change at half the step", "(d) half-step check (the flag)")):
        for kv in sorted(runs.kv.unique()):
            d = runs[runs.kv == kv]
            ax.scatter(np.maximum(d.rel_error, _FLOOR), np.maximum(d[column], 1e-9), s=10,
                       marker=_MARKERS.get(kv, "o"), color=_colour(kv), label=f"$k_v$ = {kv:g}")
        for kv in sorted(implicit.kv.unique()):
            d = implicit[implicit.kv == kv]
            ax.scatter(np.maximum(d.rel_error, _FLOOR), np.maximum(d[column], 1e-9), s=14,
                       marker="x", lw=0.8, color=_colour(kv), label=f"implicit, $k_v$ = {kv:g}")
        f = every.flagged.to_numpy(bool)
        mark_flagged(ax, np.maximum(every.rel_error, _FLOOR)[f], np.maximum(every[column], 1e-9)[f])
        _tolerances(ax)
        ax.axhline(threshold, color="r", lw=1, label=f"threshold {threshold:.2g}")
        ax.set(xscale="log", yscale="log", xlabel="error (mean stress and $\\sigma_1'$, over the "
               "mean stress)", ylabel=ylabel, title=title)
        ax.legend(fontsize=7)

    return save(fig, path)[0]


def _plot_implicit(ax, df, main_n: int, margin: float) -> None:
    """Panel (a)'s implicit curves: per kv and solver setting, the largest error over the
    ratios and the mean wall time at each safety factor (labelled), flagged settings marked."""
    sweep = df[(df.kind == "sweep") & (df.N == main_n) & (df.neighbour_margin == margin)]
    solvers = list(dict.fromkeys(sweep.case_solver))
    for kv in sorted(sweep.kv.unique()):
        for solver, g in sweep[sweep.kv == kv].groupby("case_solver", sort=False):
            ls, marker = _SOLVER_STYLES[solvers.index(solver) % len(_SOLVER_STYLES)]
            g = g.groupby("safety_factor").agg(err=("rel_error", "max"), wall=("wall_s", "mean"),
                                                flagged=("flagged", "any"))
            x = np.maximum(g.err.values, _FLOOR)
            ax.plot(x, g.wall.values, ls=ls, marker=marker, color=_colour(kv), lw=0.9, ms=5,
                    label=f"implicit $k_v$ = {kv:g}, {solver}")
            for sf, xi, wi in zip(g.index, x, g.wall.values):
                ax.annotate(f"{sf:g}", (xi, wi), fontsize=5, xytext=(3, -6),
                            textcoords="offset points", color=_colour(kv))
            f = g.flagged.to_numpy(bool)
            mark_flagged(ax, x[f], g.wall.values[f])


_FAMILIES = (  # panel title, indicator names (a trailing "_w": every window)
    ("(a) chatter (the old flag), slip reversals (implicit)", ("chatter", "slip")),
    ("(b) the experiments' flag: half-step check", ("step_check", "chattering_step_check",
                                                    "flagged")),
    ("(c) stress change at half the step, by window", ("step_change_w",)),
    ("(d) failing-fraction change at half the step", ("failing_change_w",)),
    ("(e) kinetic-energy change at half the step", ("kinetic_change_w",)),
    ("(f) safety factor", ("safety_factor",)),
)
_SHORT = {"explicit": "expl", "implicit": "impl", "implicit_tangential": "tang"}
_LABELS = {"step_check": "step_check_change alone",
           "chattering_step_check": "step_check_change where the run chatters",
           "flagged": "flagged (is_flagged, the scheme's rule)", "slip": "slip reversals",
           "chatter": "chatter"}
_WINDOW_COLOURS = ("#1b6ca8", "#d1495b", "#2e933c", "#6a4c93", "#e07a1f", "#555555")


def plot_flag_quality(table, path) -> Path:
    """results/figures/flag_quality.png from the table of
    :func:`floedem.studies.flag_quality.flag_quality`: for each candidate indicator, the share of the
    runs past the tolerance that it misses (dashed) and of the runs under 0.5% error that it
    flags (solid) against its threshold; the experiments' thresholds are marked (dots). Where
    the table has the implicit scheme (column ``scheme``), its curves are drawn thick and pale
    beside the explicit ones, its thresholds marked with squares."""
    fig = new_figure("flag_quality")
    axes = fig.subplots(2, 3).ravel()
    if "domain" in table:  # every run of the study (the programme's are a part of them)
        table = table[table.domain == "study"]
    if "scheme" not in table:
        table = table.assign(scheme=EXPLICIT)
    schemes = [s for s in cv.VARIANTS if (table.scheme == s).any()]
    for ax, (title, wanted) in zip(axes, _FAMILIES):
        names = [n for n in dict.fromkeys(table.indicator)
                 if any(n.startswith(w) if w.endswith("_w") else n == w for w in wanted)]
        active = []  # thresholds where the curves still change
        line = 0      # annotations, one line each
        for k, name in enumerate(names):
            colour = _WINDOW_COLOURS[k % len(_WINDOW_COLOURS)]
            prefix = next((w for w in wanted if w.endswith("_w") and name.startswith(w)), None)
            label = f"window {name[len(prefix):]}" if prefix else _LABELS.get(name, name)
            for scheme in schemes:
                d = table[(table.indicator == name) & (table.scheme == scheme)].sort_values("threshold")
                if d.empty:
                    continue
                implicit = scheme != EXPLICIT
                style = (dict(lw=2.5, alpha=0.45) if scheme == IMPLICIT
                         else dict(lw=1.8, alpha=0.8) if implicit else dict(lw=1.2))
                n_high = max(int(d.n_high.iloc[0]), 1)
                n_quiet = max(int(d.n_quiet.iloc[0]), 1)
                ax.plot(d.threshold, d.false_flags / n_quiet, color=colour, **style,
                        label=f"{label}, {scheme}" if len(schemes) > 1 else label)
                ax.plot(d.threshold, d.missed / n_high, color=colour, ls="--", **style)
                moving = d[(d.false_flags < d.n_quiet) & (d.missed < d.n_high)]
                active += moving.threshold.tolist()
                for _, r in d[d.own == 1].iterrows():
                    ax.plot([r.threshold] * 2, [r.false_flags / n_quiet, r.missed / n_high],
                            "s" if implicit else "o", color=colour, ms=4)
                    ax.annotate(f"{_SHORT[scheme]} {r.threshold:.2g}: missed {r.missed} of "
                                f"{r.n_high}, false {r.false_flags} of {r.n_quiet}",
                                (r.threshold, 0.62 - 0.07 * line), fontsize=6, xytext=(4, 0),
                                textcoords="offset points", color=colour)
                    line += 1
        if active:
            ax.set_xlim(min(active) / 10, max(active) * 10)
        ax.axhline(0.05, color="0.5", ls=":", lw=0.8)
        ax.set(xscale="log", ylim=(-0.02, 1.02), xlabel="threshold", ylabel="share of runs",
               title=title)
        if any(n in _LABELS or any(n.startswith(w) for w in wanted if w.endswith("_w"))
               for n in names):
            ax.legend(fontsize=6, loc="lower left" if len(schemes) > 1 else "center left",
                      title="solid: false flags (error < 0.5%)\ndashed: missed (error > 1%)"
                      + ("\nthick, pale: implicit (lagged); mid: tangential"
                         if len(schemes) > 1 else ""), title_fontsize=6)
    return save(fig, path)[0]
