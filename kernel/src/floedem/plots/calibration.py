"""The preparation-sensitivity figure: pure-shear and isotropic stresses against each
preparation parameter varied alone, with the defaults' run in every panel; a variant with a
flagged run is marked (floedem.plots.style.mark_flagged)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .canvas import new_figure, save
from .style import mark_flagged


def plot_sensitivity(table: pd.DataFrame, target: float, overlap_limit: float, path,
                     defaults: dict, baseline: str, mu: float, kv: float) -> None:
    """``table``: floedem.studies.calibration.summarize rows; ``defaults``: parameter -> its default
    value (None: the sample's own friction); ``baseline``: the variant run with the defaults,
    drawn in every panel at the parameter's default value. A panel whose values are not all
    positive numbers (compaction_mu: 0 and "own") has categorical x."""
    params = list(dict.fromkeys(table.parameter))
    base = table[table.variant == baseline]
    # (tight layout on matplotlib's default canvas, as the figure has always been drawn)
    fig = new_figure("preparation_sensitivity", (4.2 * len(params), 3.6), layout=None, dpi=None)
    axes = fig.subplots(1, len(params), squeeze=False)
    for ax, param in zip(axes[0], params):
        t = table[table.parameter == param]
        if param != "stop_pressure":  # (the defaults' run is a stop_pressure variant)
            t = pd.concat([t, base.assign(parameter=param, value=_number(defaults.get(param)))])
        t = t.drop_duplicates("variant").sort_values("value", na_position="last")
        numeric = bool(np.all(np.isfinite(t.value)) and np.all(t.value > 0))
        x = t.value.to_numpy() if numeric else np.arange(len(t))
        ax.errorbar(x, t.dev_pure_shear, yerr=t.dev_pure_shear_std, marker="o",
                    label="pure shear: $\\sigma_1'$")
        ax.errorbar(x, t.pressure_isotropic, yerr=t.pressure_isotropic_std, marker="s",
                    label="isotropic: pressure")
        ax.axhline(target, color="k", ls=":", lw=1, label=f"paper: {target} (pure shear)")
        is_base = (t.variant == baseline).to_numpy()
        ax.plot(x[is_base], t.dev_pure_shear[is_base], "k*", ms=10, label="defaults")
        f = t["flagged"].to_numpy(bool) if "flagged" in t else np.zeros(len(t), bool)
        mark_flagged(ax, np.r_[x[f], x[f]], np.r_[t.dev_pure_shear.to_numpy()[f],
                                                  t.pressure_isotropic.to_numpy()[f]])
        for xi, (_, row) in zip(x, t.iterrows()):
            if not row.sensible:
                ax.axvspan(xi * 0.985 if numeric else xi - 0.2, xi * 1.015 if numeric else xi + 0.2,
                           color="r", alpha=0.15)
            ax.annotate(f"$\\phi$={row.area_fraction:.3f}\noverlap {row.overlap_mean:.3f}",
                        (xi, row.dev_pure_shear), fontsize=6, xytext=(3, -18),
                        textcoords="offset points")
        if numeric and x.max() / x.min() > 5:  # (a scan near one value stays linear)
            ax.set_xscale("log")
            ax.set_xticks(x, [f"{v:g}" for v in x])
            ax.minorticks_off()
        elif not numeric:
            ax.set_xticks(x, [("own" if math.isnan(v) else f"{v:g}") for v in t.value])
            ax.set_xlim(-0.5, len(t) - 0.5)
        ax.set_xlabel(param)
        ax.set_ylabel("stress (P*/m$^2$)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"mu = {mu:g}, kv = {kv:g}; star: the defaults; red: mean overlap above "
                 f"{overlap_limit} d", fontsize=9)
    fig.tight_layout()
    save(fig, path)


def _number(v) -> float:
    return math.nan if v is None else float(v)
