"""The experiments' per-interval series, read for the claims of a run (claims 10-11) and
the kv = 2000 drift: :func:`interval_table` and the first and last interval of each run."""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from .. import analysis
from ..runs.flags import is_flagged
from ..data.io import open_dataset

# the per-interval diagnostics of the divergence mechanism (dims ``interval``)
DIAGNOSTICS = ("overlaps", "unloaded_overlaps", "overlap_mean", "open_area")

RUN_KEYS = ("mu", "kv", "n_disks", "seed", "orientation", "ratio")


def interval_table(datasets: Iterable) -> pd.DataFrame:
    """Per-interval series of experiments (datasets or paths of experiment files), one row
    per (experiment, interval): the run keys :data:`RUN_KEYS` with ``e_c``, ``e_v`` and
    ``size``; ``interval`` (0 first), ``time``; ``sigma_c``, ``sigma_v``, ``sigma_dev`` and
    ``mean_stress`` = (sigma_c + sigma_v)/2 in P*/m^2; ``coordination``, ``failing_fraction``,
    ``kinetic_energy`` (J), ``cell_area`` (m2); ``point_sigma_dev``, the run's yield point
    (:func:`analysis.yield_point`, repeated); and the diagnostics :data:`DIAGNOSTICS` (NaN
    where a file lacks them); ``flagged``, the run's flags (:func:`floedem.runs.flags.is_flagged`).
    Two experiments with the same run keys are an error."""
    frames, seen = [], {}
    for d in datasets:
        ds = d if isinstance(d, xr.Dataset) else open_dataset(d)
        a = ds.attrs
        key = (float(a["mu"]), float(a["kv"]), int(a["n_disks"]), int(a["seed"]),
               str(a["orientation"]), round(float(a["e_v"]) / float(a["e_c"]), 9))
        if key in seen:
            raise ValueError(f"two experiments with the same {dict(zip(RUN_KEYS, key))}")
        seen[key] = True
        ps = float(a["pstar"])
        pr = analysis.experiment_principal(ds)
        n = ds.sizes["interval"]
        df = pd.DataFrame({k: [v] * n for k, v in zip(RUN_KEYS, key)})
        df["e_c"], df["e_v"], df["size"] = float(a["e_c"]), float(a["e_v"]), str(a.get("size", "normal"))
        df["interval"] = np.arange(n)
        df["time"] = np.asarray(ds["time"].values, float)
        for name in ("sigma_c", "sigma_v", "sigma_dev"):
            df[name] = np.asarray(pr[name].values, float) / ps
        df["mean_stress"] = 0.5 * (df["sigma_c"] + df["sigma_v"])
        for name in ("coordination", "failing_fraction", "kinetic_energy"):
            df[name] = np.asarray(ds[name].values, float)
        df["cell_area"] = np.prod(np.asarray(ds["cell"].transpose("interval", "axis").values, float),
                                  axis=1)
        df["point_sigma_dev"] = analysis.yield_point(ds)["sigma_dev"] / ps
        for name in DIAGNOSTICS:
            df[name] = np.asarray(ds[name].values, float) if name in ds else math.nan
        df["flagged"] = is_flagged(a)
        frames.append(df)
    if not frames:
        return pd.DataFrame(columns=[*RUN_KEYS, "interval", "time"])
    return pd.concat(frames, ignore_index=True)


def _first_last(iv: pd.DataFrame, names: Sequence[str]) -> pd.DataFrame:
    """One row per run: the run keys, the rates, and ``<name>_first`` and ``<name>_last``
    (the first and the last interval) of ``time``, ``cell_area`` and ``names``."""
    keys = list(RUN_KEYS)
    iv = iv.sort_values([*keys, "interval"])
    first = iv.groupby(keys).head(1).set_index(keys)
    last = iv.groupby(keys).tail(1).set_index(keys)
    out = first[["e_c", "e_v"]].copy()
    for name in ("time", "cell_area", *names):
        out[f"{name}_first"] = first[name]
        out[f"{name}_last"] = last[name]
    return out.reset_index()


def _seed_stat(runs: pd.DataFrame, column: str, by: Sequence[str]) -> pd.DataFrame:
    """Per group of ``by`` and seed: the mean over orientations of ``column``."""
    return runs.groupby([*by, "seed"])[column].mean().reset_index()


def _runs_flagged(iv: pd.DataFrame) -> bool:
    """True if a run of the interval table ``iv`` is flagged."""
    return bool(len(iv) and "flagged" in iv and iv["flagged"].any())
