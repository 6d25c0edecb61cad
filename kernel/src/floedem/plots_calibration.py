"""The preparation-sensitivity figure: pure-shear and isotropic stresses against each
preparation parameter varied alone."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def plot_sensitivity(table: pd.DataFrame, target: float, overlap_limit: float, path) -> None:
    params = list(dict.fromkeys(table.parameter))
    fig, axes = plt.subplots(1, len(params), figsize=(4.2 * len(params), 3.6), squeeze=False)
    for ax, param in zip(axes[0], params):
        t = table[table.parameter == param].sort_values("value")
        ax.errorbar(t.value, t.dev_pure_shear, yerr=t.dev_pure_shear_std, marker="o",
                    label="pure shear: $\\sigma_1'$")
        ax.errorbar(t.value, t.pressure_isotropic, yerr=t.pressure_isotropic_std, marker="s",
                    label="isotropic: pressure")
        ax.axhline(target, color="k", ls=":", lw=1, label=f"paper: {target} (pure shear)")
        for _, row in t[~t.sensible].iterrows():
            ax.axvspan(row.value * 0.97, row.value * 1.03, color="r", alpha=0.15)
        ax.set_xscale("log")
        ax.set_xlabel(param)
        ax.set_ylabel("stress (P*/m$^2$)")
        for _, row in t.iterrows():
            ax.annotate(f"$\\phi$={row.area_fraction:.3f}\noverlap {row.overlap_mean:.3f}",
                        (row.value, row.dev_pure_shear), fontsize=6, xytext=(3, -18),
                        textcoords="offset points")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"mu = 0.5, kv = 100; red: mean overlap above {overlap_limit} d", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=200)
    plt.close(fig)
