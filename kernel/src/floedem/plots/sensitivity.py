"""The model-sensitivity figure: the change of the pure-shear sigma1' parts for each choice
changed alone (floedem.studies.sensitivity); a variant with a flagged run is marked
(floedem.plots.style.mark_flagged)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .canvas import new_figure, save
from .style import mark_flagged

PARTS = ("normal", "tangential", "total")


def plot_model_sensitivity(table: pd.DataFrame, path) -> None:
    """One panel per part: each variant's change against the default in P*/m^2 with two
    standard errors; hollow orange markers: not paired per seed (other samples)."""
    rows = table[table.variant != "default"].iloc[::-1]
    base = table[table.variant == "default"].iloc[0]
    fig = new_figure("model_sensitivity", (11, 0.35 * len(rows) + 1.8))
    axes = fig.subplots(1, len(PARTS), sharey=True)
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
    axes[0].set_yticks(np.arange(len(rows)), rows.variant)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:  # only the flagged marker carries a label
        fig.legend(handles, labels, loc="outside lower center", fontsize=7, frameon=False)
    fig.suptitle("pure-shear $\\sigma_1'$, each choice changed alone (bars: 2 standard errors)",
                 fontsize=10)
    save(fig, path)
