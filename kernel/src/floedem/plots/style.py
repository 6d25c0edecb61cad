"""What the figures share: the stress unit of the axes, the colours and markers of the curves
(Figure 3 of the paper: kv = 25 triangles, 100 squares, 2000 diamonds), the curve names, and
the red open circle over a flagged point (:mod:`floedem.runs.flags`, carried with
``experiments.allow_flagged``), with the legend entry :data:`floedem.runs.flags.LABEL`."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..runs.flags import LABEL as FLAG_LABEL

STRESS_LABEL = "(P*/m$^2$)"
COLOURS = ("#1b6ca8", "#d1495b", "#2e933c", "#edae49", "#6a4c93", "#00798c", "#8d6a9f")
MARKERS = ("o", "s", "D", "^", "v", "P", "X")
KV_MARKERS = {25.0: "^", 100.0: "s", 2000.0: "D"}
_MU_MARKERS = {0.1: "o", 0.5: "s", 1.0: "^"}

FLAG_STYLE = dict(s=120, facecolors="none", edgecolors="#e41a1c", linewidths=1.5, zorder=8)


def mark_flagged(ax, x, y):
    """A red open circle over each flagged point (x, y), labelled once per axes."""
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    if not x.size:
        return None
    label = "_nolegend_" if FLAG_LABEL in ax.get_legend_handles_labels()[1] else FLAG_LABEL
    return ax.scatter(x, y, label=label, gid="flagged", **FLAG_STYLE)


def zero_nan(a):
    a = np.asarray(a, float)
    return np.where(np.isfinite(a), a, 0.0)


def curve_style(yc: xr.Dataset, k: int):
    """Colour and marker of the k-th curve of ``yc``."""
    value = yc["curve_value"].values[k]
    key = yc.attrs["curve_key"]
    table = {"kv": KV_MARKERS, "mu": _MU_MARKERS}.get(key, {})
    marker = MARKERS[k % len(MARKERS)]
    if key in ("kv", "mu"):
        marker = table.get(float(value), marker)
    return COLOURS[k % len(COLOURS)], marker


def curve_name(curve: str) -> str:
    key, _, value = curve.partition("=")
    name = {"mu": r"$\mu$", "kv": r"$k_v$", "t": "$t$", "size": "size"}.get(key, key)
    unit = {"kv": r" N s m$^{-1}$", "t": " s"}.get(key, "")
    return f"{name} = {value}{unit}"
