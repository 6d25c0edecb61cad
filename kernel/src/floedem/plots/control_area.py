"""Figure 1 of the paper: the periodic control area, its disks and contact forces, from a
snapshot of an experiment (:func:`floedem.runs.experiment.snapshot`)."""

from __future__ import annotations

from typing import Optional

import numpy as np
import xarray as xr
from matplotlib.collections import PatchCollection, PolyCollection
from matplotlib.patches import Circle, Rectangle

from ..runs.flags import FLAGS, LABEL as FLAG_LABEL, is_flagged
from .canvas import new_figure, save

def _images(pos: np.ndarray, reach: np.ndarray, cell: np.ndarray):
    """Periodic images of points whose reach crosses a side of the cell: (positions, index)."""
    out, idx = [pos], [np.arange(pos.shape[0])]
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            if sx == sy == 0:
                continue
            shifted = pos + np.array([sx, sy]) * cell
            near = ((shifted[:, 0] + reach > 0) & (shifted[:, 0] - reach < cell[0])
                    & (shifted[:, 1] + reach > 0) & (shifted[:, 1] - reach < cell[1]))
            out.append(shifted[near])
            idx.append(np.nonzero(near)[0])
    return np.concatenate(out), np.concatenate(idx)


def fig1(snapshot: xr.Dataset, path, bar_length: Optional[float] = None,
         max_bar_width: Optional[float] = None) -> tuple:
    """Figure 1: the periodic control area, disks with their periodic images at the edges
    (clipped to the cell), and a bar at every contact centred on the contact point, along
    the contact force F = fn n + ft t (t = (-n_y, n_x)), so its angle from the normal shows
    the tangential/normal ratio, and its width proportional to |F|. Failing contacts
    (fn at P*, when the snapshot has a ``pstar`` attribute) are drawn red.

    ``snapshot``: x(disk, axis), radius(disk), cell(axis), and per contact pairs(contact,
    end), point(contact, axis), normal(contact, axis), fn(contact), ft(contact).
    Defaults: bars half a mean diameter long, at most a fifth of it wide."""
    cell = np.asarray(snapshot["cell"].values, float)
    x = np.mod(np.asarray(snapshot["x"].values, float), cell)
    r = np.asarray(snapshot["radius"].values, float)
    d_mean = 2.0 * float(np.mean(r))
    bar_length = 0.5 * d_mean if bar_length is None else bar_length
    max_bar_width = 0.2 * d_mean if max_bar_width is None else max_bar_width

    fig = new_figure("fig1")
    ax = fig.add_subplot()
    clip = Rectangle((0, 0), cell[0], cell[1], transform=ax.transData)
    xi, ii = _images(x, r, cell)
    disks = PatchCollection([Circle(tuple(c), r[k]) for c, k in zip(xi, ii)],
                            facecolor="0.88", edgecolor="0.45", linewidth=0.25)
    disks.set_clip_path(clip)
    ax.add_collection(disks)

    n_contacts = snapshot.sizes.get("contact", 0)
    note = f"{x.shape[0]} disks, {n_contacts} contacts"
    if n_contacts:
        point = np.mod(np.asarray(snapshot["point"].values, float), cell)
        n = np.asarray(snapshot["normal"].values, float)
        fn = np.asarray(snapshot["fn"].values, float)
        ft = np.asarray(snapshot["ft"].values, float)
        t = np.column_stack([-n[:, 1], n[:, 0]])
        F = fn[:, None] * n + ft[:, None] * t
        mag = np.hypot(F[:, 0], F[:, 1])
        fmax = float(np.max(mag)) if np.max(mag) > 0 else 1.0
        along = F / np.where(mag > 0, mag, 1.0)[:, None]
        along[mag == 0] = n[mag == 0]
        across = np.column_stack([-along[:, 1], along[:, 0]])
        half_l = 0.5 * bar_length
        half_w = 0.5 * max_bar_width * mag / fmax
        pi, ci = _images(point, np.full(point.shape[0], half_l), cell)
        a, c = along[ci], across[ci]
        hw = half_w[ci][:, None]
        corners = np.stack([pi - half_l * a - hw * c, pi + half_l * a - hw * c,
                            pi + half_l * a + hw * c, pi - half_l * a + hw * c], axis=1)
        pstar = snapshot.attrs.get("pstar")
        failing = (fn >= (1 - 1e-9) * float(pstar) if pstar is not None
                   else np.zeros(fn.size, bool))
        colours = np.where(failing[ci], "#c0392b", "black")
        bars = PolyCollection(corners, facecolors=colours, edgecolors="none")
        bars.set_clip_path(clip)
        ax.add_collection(bars)
        ratio = np.abs(ft) / np.where(fn > 0, fn, np.nan)
        note += (f"; bar width $\\propto$ |F| (widest: {fmax / float(pstar):.2f} P*)"
                 if pstar is not None else f"; bar width $\\propto$ |F| (widest: {fmax:.3g} N)")
        if np.any(np.isfinite(ratio)):
            note += f"\nmean |ft|/fn = {np.nanmean(ratio):.2f}"
        if pstar is not None:
            note += f", failing (red): {np.mean(failing):.0%}"
    ax.add_patch(Rectangle((0, 0), cell[0], cell[1], fill=False, ec="k", lw=1.0))
    ax.set_xlim(0, cell[0])
    ax.set_ylim(0, cell[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    when = f" at t = {float(snapshot.attrs['time']):.3g} s" if "time" in snapshot.attrs else ""
    ax.set_title(f"Periodic control area{when}", fontsize=9)
    ax.text(0.5, -0.12, note, transform=ax.transAxes, ha="center", va="top", fontsize=7)
    if is_flagged(snapshot.attrs):
        which = ", ".join(f"{k} = 1" for k in FLAGS if int(snapshot.attrs.get(k, 0)))
        ax.text(0.5, 0.5, f"{FLAG_LABEL}: {which}", transform=ax.transAxes, ha="center",
                va="center", fontsize=10, color="#e41a1c", gid="flagged",
                bbox=dict(facecolor="white", edgecolor="#e41a1c", alpha=0.85))
    return save(fig, path, pdf=True)
