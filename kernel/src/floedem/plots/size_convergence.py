"""The size-convergence figure (floedem.studies.size): per point, the mean of each quantity
against N with its sample spread, and the spread relative to the mean stress against N with
its fitted c N^(-1/2) and the tolerance; a point with a flagged run is marked
(floedem.plots.style.mark_flagged)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .canvas import new_figure, save
from .style import mark_flagged

_LABELS = {"mean_stress": "mean stress $p$", "sigma1_dev": "$\\sigma_1'$"}
_MARKERS = {"mean_stress": "s", "sigma1_dev": "o"}


def plot_size_convergence(table: pd.DataFrame, fit: pd.DataFrame, path) -> None:
    """``table``, ``fit``: floedem.studies.size.size_table and size_fit."""
    points = list(dict.fromkeys(table.point))
    fig = new_figure("size_convergence", (4.0 * len(points), 6.4))
    axes = fig.subplots(2, len(points), squeeze=False)
    for k, point in enumerate(points):
        top, bottom = axes[0, k], axes[1, k]
        for q, g in table[table.point == point].groupby("quantity", sort=False):
            g = g.sort_values("n_disks")
            n = g.n_disks.to_numpy(dtype=float)
            top.errorbar(n, g["mean"], yerr=g["std"], marker=_MARKERS.get(q, "o"), capsize=3,
                         label=_LABELS.get(q, q))
            flagged = g.flagged.to_numpy(bool)
            mark_flagged(top, n[flagged], g["mean"].to_numpy()[flagged])
            line = bottom.plot(n, 100 * g.relative_std, _MARKERS.get(q, "o"), label=_LABELS.get(q, q))[0]
            f = fit[(fit.point == point) & (fit.quantity == q)]
            if len(f) and np.isfinite(f.spread_coefficient.iloc[0]):
                grid = np.geomspace(n.min(), n.max(), 50)
                c = float(f.spread_coefficient.iloc[0])
                bottom.plot(grid, 100 * c / np.sqrt(grid), color=line.get_color(), lw=1,
                            label=f"{_LABELS.get(q, q)}: {100 * c:.3g}% $N^{{-1/2}}$")
        tolerance = float(fit.tolerance.iloc[0]) if len(fit) else 0.01
        bottom.axhline(100 * tolerance, color="k", ls=":", lw=1, label=f"{100 * tolerance:g}%")
        top.set(xscale="log", title=point.replace("_", " "), ylabel="stress (P*/m$^2$)")
        bottom.set(xscale="log", yscale="log", xlabel="N (disks)",
                   ylabel="sample spread / mean stress (%)")
        top.legend(fontsize=7)
        bottom.legend(fontsize=7)
    save(fig, path)
