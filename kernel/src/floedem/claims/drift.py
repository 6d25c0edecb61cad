"""The drift of the kv = 2000 runs over their intervals, ``results/tables/kv2000_drift.csv``
(:data:`DRIFT_COLUMNS`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..data.io import write_csv_atomic
from .series import RUN_KEYS, interval_table

DRIFT_COLUMNS = ("ratio", "interval", "time", "n_runs",
                 "sigma_dev", "sigma_dev_std", "sigma_c", "sigma_c_std", "sigma_v", "sigma_v_std",
                 "mean_stress", "mean_stress_std", "isotropic_point",
                 "failing_fraction", "failing_fraction_std", "kinetic_energy", "kinetic_energy_std",
                 "sigma_dev_minus_last", "sigma_dev_minus_last_std",
                 "point_sigma_dev", "point_minus_last", "point_minus_last_std", "flagged")


def kv_drift(sweeps, kv: float, mu: float) -> pd.DataFrame:
    """The drift of the runs at ``kv`` and ``mu`` (normal-size cell) over their intervals:
    per (ratio, interval), mean over the runs (samples x orientations) and standard
    deviation (ddof = 1) of sigma1' = (sigma_c - sigma_v)/2, sigma_c, sigma_v, the mean
    stress (sigma_c + sigma_v)/2 (``isotropic_point``: its value at ratio 1 in that
    interval), the failing fraction, the kinetic energy (J) and sigma1' minus the last
    interval's; and per ratio the yield point's sigma1' (the mean of the intervals after the
    first) and how far it lies from the last interval (``point_minus_last``); ``flagged``: a
    flagged run at that ratio. Stresses in P*/m^2; :data:`DRIFT_COLUMNS`."""
    iv = sweeps if isinstance(sweeps, pd.DataFrame) else interval_table(sweeps)
    if len(iv):
        iv = iv[np.isclose(iv["kv"], kv) & np.isclose(iv["mu"], mu) & (iv["size"] == "normal")]
    if not len(iv):
        raise ValueError(f"kv drift: no experiments at kv = {kv:g}, mu = {mu:g}")
    iv = iv.sort_values([*RUN_KEYS, "interval"]).copy()
    run = iv.groupby(list(RUN_KEYS))
    last_dev = run["sigma_dev"].transform("last")
    iv["sigma_dev_minus_last"] = iv["sigma_dev"] - last_dev
    iv["point_minus_last"] = iv["point_sigma_dev"] - last_dev
    is_last = iv["interval"] == run["interval"].transform("max")
    g = iv.groupby(["ratio", "interval"])
    out = g["time"].mean().to_frame()
    out["n_runs"] = g.size()
    for name in ("sigma_dev", "sigma_c", "sigma_v", "mean_stress", "failing_fraction",
                 "kinetic_energy", "sigma_dev_minus_last"):
        out[name] = g[name].mean()
        out[f"{name}_std"] = g[name].std(ddof=1)
    out["point_sigma_dev"] = g["point_sigma_dev"].mean()
    out["flagged"] = g["flagged"].any() if "flagged" in iv else False
    point = iv[is_last].groupby("ratio")["point_minus_last"].agg(["mean", lambda x: x.std(ddof=1)])
    point.columns = ["point_minus_last", "point_minus_last_std"]
    out = out.reset_index().merge(point, on="ratio", how="left")
    iso = out[np.isclose(out["ratio"], 1.0)].set_index("interval")["mean_stress"]
    out["isotropic_point"] = out["interval"].map(iso)
    return out.sort_values(["ratio", "interval"], ascending=[False, True],
                           ignore_index=True).reindex(columns=list(DRIFT_COLUMNS))


def write_kv_drift(sweeps, path, kv: float, mu: float) -> Path:
    """Write :func:`kv_drift` as CSV with :data:`DRIFT_COLUMNS`."""
    return write_csv_atomic(kv_drift(sweeps, kv, mu), path)
