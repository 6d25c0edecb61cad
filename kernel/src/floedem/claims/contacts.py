"""The contacts the experiments record at the ends of their first and last intervals
(``record_*`` variables, :func:`floedem.runs.experiment.records`), read for claim 10 by the
network itself (which contacts of the start are still there at the end, which are new) and
claim 17 (the failing contacts by orientation against the principal strain-rate axes):
:func:`contact_table`, one row per run."""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np
import pandas as pd
import xarray as xr

from ..data.io import open_dataset
from ..runs.experiment import records
from ..runs.flags import is_flagged
from .series import RUN_KEYS

# a contact fails where its normal force is at the plastic limit P* (the kernel sets fn = P*)
FAILING = 1.0 - 1e-12


def pair_keys(pairs: np.ndarray, n_disks: int) -> np.ndarray:
    """One integer per contact of ``pairs`` (m, 2), the same for (i, j) and (j, i)."""
    p = np.sort(np.asarray(pairs, np.int64).reshape(-1, 2), axis=1)
    return p[:, 0] * int(n_disks) + p[:, 1]


def turnover(first: np.ndarray, last: np.ndarray, n_disks: int) -> dict:
    """The contacts ``first`` and ``last`` (pairs (m, 2)) share: ``n_first``, ``n_last``,
    ``kept`` (in both), ``lost`` (in first only), ``made`` (in last only)."""
    a, b = set(pair_keys(first, n_disks).tolist()), set(pair_keys(last, n_disks).tolist())
    return dict(n_first=len(a), n_last=len(b), kept=len(a & b), lost=len(a - b), made=len(b - a))


def minor_axis_angle(normal: np.ndarray, orientation: str) -> np.ndarray:
    """Per contact, the angle in degrees (0 to 90) between its normal and the axis of the
    variable (minor, e_v <= e_c) principal strain rate: y for orientation ``x`` (e_c on x),
    x for ``y``."""
    n = np.asarray(normal, float).reshape(-1, 2)
    along = np.abs(n[:, 1] if orientation == "x" else n[:, 0])
    return np.degrees(np.arccos(np.clip(along, 0.0, 1.0)))


def orientation_bins(bins: int) -> list:
    """The edges (lo, hi) in degrees from the minor strain-rate axis of ``bins`` equal bins
    over 0 to 90."""
    if not (isinstance(bins, (int, np.integer)) and bins >= 2):
        raise ValueError(f"orientation bins must be an integer >= 2, got {bins!r}")
    w = 90.0 / bins
    return [(k * w, (k + 1) * w) for k in range(bins)]


def count_by_orientation(normal: np.ndarray, fn: np.ndarray, pstar: float,
                           orientation: str, bins: int) -> tuple:
    """(contacts, failing) per orientation bin (:func:`orientation_bins`; the last bin holds
    90 degrees): the number of recorded contacts whose normal lies in the bin, and of those
    at the plastic limit."""
    angle = minor_axis_angle(normal, orientation)
    k = np.minimum((angle / (90.0 / bins)).astype(int), bins - 1)
    fail = np.asarray(fn, float) >= FAILING * pstar
    return (np.bincount(k, minlength=bins)[:bins],
            np.bincount(k, weights=fail.astype(float), minlength=bins)[:bins].astype(int))


def contact_table(datasets: Iterable, bins: int = 3) -> pd.DataFrame:
    """One row per experiment with records (files without are left out): the run keys
    :data:`RUN_KEYS`, ``e_c``, ``e_v``, ``size``, ``flagged``; the first and last recorded
    intervals ``interval_first``, ``interval_last`` and their :func:`turnover`; and at the
    last record, per orientation bin k (:func:`count_by_orientation`), ``contacts_<k>`` and
    ``failing_<k>`` with ``contacts_all`` their total."""
    rows = []
    for d in datasets:
        ds = d if isinstance(d, xr.Dataset) else open_dataset(d)
        rec = records(ds)
        if not rec:
            continue
        a = ds.attrs
        key = (float(a["mu"]), float(a["kv"]), int(a["n_disks"]), int(a["seed"]),
               str(a["orientation"]), round(float(a["e_v"]) / float(a["e_c"]), 9))
        first, last = rec[0], rec[-1]
        row = dict(zip(RUN_KEYS, key), e_c=float(a["e_c"]), e_v=float(a["e_v"]),
                   size=str(a.get("size", "normal")), flagged=is_flagged(a),
                   interval_first=first["interval"], interval_last=last["interval"],
                   **turnover(first["pairs"], last["pairs"], int(a["n_disks"])))
        contacts, failing = count_by_orientation(last["normal"], last["fn"], float(a["pstar"]),
                                                   str(a["orientation"]), bins)
        row.update({f"contacts_{k}": int(c) for k, c in enumerate(contacts)})
        row.update({f"failing_{k}": int(f) for k, f in enumerate(failing)})
        row["contacts_all"] = int(contacts.sum())
        rows.append(row)
    if not rows:
        return pd.DataFrame(columns=[*RUN_KEYS, "e_c", "e_v", "size", "flagged"])
    out = pd.DataFrame(rows)
    dup = out.duplicated(list(RUN_KEYS))
    if dup.any():
        first = out.loc[dup, list(RUN_KEYS)].iloc[0].to_dict()
        raise ValueError(f"two experiments with the same {first}")
    return out


def n_bins(table: pd.DataFrame) -> int:
    """The number of orientation bins of a :func:`contact_table`."""
    return sum(1 for c in table.columns if str(c).startswith("contacts_") and c != "contacts_all")


def share(table: pd.DataFrame, column: str) -> pd.Series:
    """``column`` over ``n_first`` per run (NaN where no contact was recorded first)."""
    n = table["n_first"].astype(float)
    return table[column].astype(float) / n.where(n > 0, math.nan)
