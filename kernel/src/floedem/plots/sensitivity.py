"""The model-sensitivity figure: the change of the pure-shear sigma1' parts for each choice
changed alone (floedem.studies.sensitivity), and, where the table has them, the readings of the
model on the whole friction set (floedem.studies.readings: the tangential share, the total and
the fitted aspect ratio against mu, beside the paper's Table 1); a variant with a flagged run
is marked (floedem.plots.style.mark_flagged)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..data import paper
from .canvas import new_figure, save
from .style import mark_flagged

PARTS = ("normal", "tangential", "total")


def _readings(table: pd.DataFrame) -> pd.DataFrame:
    if "reading" not in table:
        return table.iloc[:0]
    return table[table.reading.fillna("").astype(str) != ""]


def plot_model_sensitivity(table: pd.DataFrame, path) -> None:
    """One panel per part: each choice's change against the default in P*/m^2 with two
    standard errors; hollow orange markers: not paired per seed (other samples). Below, where
    the table has readings: per reading, against mu, the tangential share of the total, the
    total and the fitted Hibler aspect ratio (bars: two standard errors; the paper's Table 1:
    black stars)."""
    reads = _readings(table)
    choices = table.drop(reads.index)
    rows = choices[choices.variant != "default"].iloc[::-1]
    base = choices[choices.variant == "default"].iloc[0]
    top = 0.35 * len(rows) + 1.8
    fig = new_figure("model_sensitivity", (11, top + (3.6 if len(reads) else 0.0)))
    grid = fig.add_gridspec(2 if len(reads) else 1, len(PARTS),
                            height_ratios=[top, 3.6] if len(reads) else None)
    axes = [fig.add_subplot(grid[0, k]) for k in range(len(PARTS))]
    for ax, part in zip(axes, PARTS):
        for k, row in enumerate(rows.itertuples()):
            color = "C0" if row.paired else "C1"
            ax.errorbar(getattr(row, f"delta_{part}"), k,
                        xerr=2 * getattr(row, f"delta_{part}_se"), marker="o", color=color,
                        mfc=color if row.paired else "none", capsize=2)
        f = rows["flagged"].to_numpy(bool) if "flagged" in rows else np.zeros(len(rows), bool)
        mark_flagged(ax, rows[f"delta_{part}"].to_numpy()[f], np.arange(len(rows))[f])
        ax.axvline(0.0, color="k", lw=0.8)
        what = "total" if part == "total" else f"{part} part"
        ax.set_xlabel(f"change of the {what} (P*/m$^2$)")
        ax.set_title(f"default {base[f'sigma1_dev_{part}']:.3f} P*/m$^2$", fontsize=9)
        ax.grid(axis="x", lw=0.3)
        ax.set_yticks(np.arange(len(rows)), rows.variant if ax is axes[0] else [])
    if len(reads):
        _plot_readings(fig, [fig.add_subplot(grid[1, k]) for k in range(3)], reads)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:  # only the flagged marker carries a label
        fig.legend(handles, labels, loc="outside lower center", fontsize=7, frameon=False)
    fig.suptitle("pure-shear $\\sigma_1'$, each choice changed alone (bars: 2 standard errors)",
                 fontsize=10)
    save(fig, path)


def _plot_readings(fig, axes, reads: pd.DataFrame) -> None:
    mus = np.array([r.mu for r in paper.TABLE1])
    share = np.array([r.tangential / r.total for r in paper.TABLE1])
    total = np.array([r.total for r in paper.TABLE1])
    variants = list(dict.fromkeys(reads.variant))
    offsets = np.linspace(-0.02, 0.02, len(variants))
    for k, name in enumerate(variants):
        v = reads[reads.variant == name].sort_values("mu")
        x = v.mu.to_numpy() + offsets[k]
        style = dict(marker="os^vD<>ph"[k % 9], color=f"C{k % 10}", capsize=2, lw=0.8, ms=4,
                     ls="--" if bool(v.recalibrated.iloc[0]) else "-",
                     label=name.partition("=")[2])
        s_se = v.sigma1_dev_tangential_se / v.sigma1_dev_total  # the total's error left out
        axes[0].errorbar(x, v.tangential_share, yerr=2 * s_se, **style)
        axes[1].errorbar(x, v.sigma1_dev_total, yerr=2 * v.sigma1_dev_total_se, **style)
        axes[2].errorbar(x, v.ellipse_aspect_ratio, yerr=2 * v.ellipse_aspect_ratio_std, **style)
        f = v.flagged.to_numpy(bool)
        mark_flagged(axes[0], x[f], v.tangential_share.to_numpy()[f])
    axes[0].plot(mus, share, "k*", ms=9, label="paper (Table 1)")
    axes[1].plot(mus, total, "k*", ms=9)
    for ax, what in zip(axes, ("tangential share of the total", "total (P*/m$^2$)",
                               "fitted ellipse aspect ratio")):
        ax.set_xlabel("friction $\\mu$")
        ax.set_ylabel(what)
        ax.grid(lw=0.3)
    handles, labels = axes[0].get_legend_handles_labels()  # beside the panels, not over them
    axes[2].legend(handles, labels, fontsize=6, frameon=False, loc="upper left",
                   bbox_to_anchor=(1.02, 1.0))
    axes[1].set_title("readings on the friction set (dashed: recalibrated)", fontsize=9)
