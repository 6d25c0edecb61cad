"""The yield-curve point of one experiment (docs/model.md, section 9; docs/choices.md,
"Measurement").

By default the tensor averaged over the interval averages after the first (the first holds
a start-up transient); with ``at_time`` the one interval that ends at that time (the
divergence curves). The last interval alone is kept beside it.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
import xarray as xr

from .stresses import interval_tensors, role_stresses


class NoIntervalError(ValueError):
    """No averaging interval of the experiment ends at the requested time."""


def interval_at(ds: xr.Dataset, at_time: float, time_tolerance: Optional[float] = None) -> int:
    """Index of the interval that ends at ``at_time`` (within ``time_tolerance``; default a
    quarter of the averaging interval)."""
    t = np.asarray(ds["time"].values, dtype=float)
    if time_tolerance is None:
        if "interval" in ds.attrs:
            time_tolerance = 0.25 * float(ds.attrs["interval"])
        elif t.size > 1:
            time_tolerance = 0.25 * float(np.min(np.diff(t)))
        else:
            time_tolerance = 1e-9 * max(abs(at_time), 1.0)
    k = int(np.argmin(np.abs(t - at_time)))
    if abs(t[k] - at_time) > time_tolerance:
        raise NoIntervalError(f"no interval ends at t = {at_time:g} s within {time_tolerance:g} s "
                              f"(nearest ends at {t[k]:g} s)")
    return k


def point_window(ds: xr.Dataset, at_time: Optional[float] = None,
                 time_tolerance: Optional[float] = None) -> np.ndarray:
    """The intervals a yield point averages (:func:`yield_point`): those after the first (all
    of them if there is only one), or with ``at_time`` the one that ends then."""
    if at_time is None:
        n = ds.sizes["interval"]
        return np.arange(1, n) if n > 1 else np.arange(n)
    return np.array([interval_at(ds, at_time, time_tolerance)])


def yield_point(ds: xr.Dataset, at_time: Optional[float] = None,
                time_tolerance: Optional[float] = None) -> dict:
    """The yield-curve point of one experiment.

    Default: the tensors averaged over the interval averages after the first (all of them if
    there is only one), principal stresses from that averaged tensor
    (:func:`~floedem.analysis.stresses.role_stresses`). With
    ``at_time``: the interval that ends at that time (see :func:`interval_at`).

    Returns scalars: ``sigma_c, sigma_v, angle, sigma_dev`` and their ``_normal`` /
    ``_tangential`` parts, ``failing_fraction, coordination`` (means over the same
    intervals), ``sigma_c_last, sigma_v_last, sigma_dev_last`` (the last interval alone),
    ``t_start, t_end`` (window) and ``n_intervals``.
    """
    t = ds["time"].values
    sel = point_window(ds, at_time, time_tolerance)
    mean = {name: interval_tensors(ds, name)[sel].mean(axis=0)
            for name in ("stress", "stress_normal", "stress_tangential")}
    out = {k: float(v) for k, v in role_stresses(mean["stress"], ds.attrs["orientation"],
                                                 mean["stress_normal"],
                                                 mean["stress_tangential"]).items()}
    last = role_stresses(interval_tensors(ds, "stress")[-1], ds.attrs["orientation"])
    out["sigma_c_last"] = float(last["sigma_c"])
    out["sigma_v_last"] = float(last["sigma_v"])
    out["sigma_dev_last"] = float(last["sigma_dev"])
    for name in ("failing_fraction", "coordination"):
        out[name] = float(ds[name].values[sel].mean()) if name in ds else math.nan
    # the window starts where the interval before the first selected one ends
    dt_int = float(ds.attrs.get("interval", t[0]))
    out["t_start"] = float(t[sel[0]] - dt_int)
    out["t_end"] = float(t[sel[-1]])
    out["n_intervals"] = int(sel.size)
    return out
