"""Calibration of the densest state (SPEC 8): the one published value, the deviatoric
principal stress of mu = 0.5, kv = 100 in pure shear (6.9 P*/m^2), against the preparation's
stop criterion; and the sensitivity of the experiment stresses to the preparation's choices.

A *variant* is the default preparation with one parameter changed. For each variant and seed
the sample is prepared in memory (fill, compact, relax) and run in pure shear (both
orientations) and in isotropic convergence.
"""

from __future__ import annotations

import dataclasses
import time as _time
from typing import Callable

import numpy as np
import pandas as pd
import xarray as xr

from . import io, samples
from .analysis import yield_point
from .experiment import Experiment, run_experiment


def run_variant(prep: samples.Preparation, mu: float, seeds, exp: Experiment,
                log: Callable[[str], None] = print) -> xr.Dataset:
    rows = []
    for seed in seeds:
        t0 = _time.perf_counter()
        sample = None
        for stage in samples.STAGES:
            sample = samples.prepare_stage(stage, prep, mu, seed, sample, log=lambda m: None)
        # the deviatoric principal stress, measured as Table 1 measures it
        dev = [yield_point(run_experiment(sample, dataclasses.replace(exp, e_v=-exp.e_c,
                                                                      orientation=o)))["sigma_dev"]
               / exp.pstar for o in ("x", "y")]
        iso = yield_point(run_experiment(sample, dataclasses.replace(exp, e_v=exp.e_c)))
        a = sample.attrs
        rows.append(dict(
            seed=seed, dev_pure_shear=float(np.mean(dev)),
            pressure_isotropic=float(0.5 * (iso["sigma_c"] + iso["sigma_v"]) / exp.pstar),
            area_fraction=a["area_fraction"], coordination=float(a["coordination"]),
            coordination_no_rattlers=float(a["coordination_no_rattlers"]),
            n_rattlers=int(a["n_rattlers"]), overlap_mean=a["overlap_mean"],
            overlap_max=a["overlap_max"], wall_time_s=_time.perf_counter() - t0))
        log(f"seed {seed}: deviatoric stress {rows[-1]['dev_pure_shear']:.3f} P*/m^2, area "
            f"fraction {a['area_fraction']:.4f}, coordination {float(a['coordination']):.3f}, "
            f"mean overlap {a['overlap_mean']:.4f} d")
    df = pd.DataFrame(rows).set_index("seed")
    out = xr.Dataset.from_dataframe(df)
    units = dict(dev_pure_shear="P* m-2", pressure_isotropic="P* m-2", wall_time_s="s")
    for name in out.data_vars:
        out[name].attrs.update(units=units.get(name, "1"), long_name=name.replace("_", " "))
    out.attrs.update({f"prep_{k}": samples.attr_value(v)
                      for k, v in dataclasses.asdict(prep).items()})
    out.attrs.update(mu=mu, kv=exp.kv, e_c=exp.e_c, duration=exp.duration, interval=exp.interval)
    out.attrs.update(io.provenance())
    return out


def summarize(variants: dict, target: float, overlap_limit: float) -> pd.DataFrame:
    """One row per variant (name -> dataset): means and spreads over seeds."""
    rows = []
    for name, ds in variants.items():
        param, _, value = name.partition("=")
        row = dict(variant=name, parameter=param, value=float(value) if value else np.nan)
        for v in ("dev_pure_shear", "pressure_isotropic", "area_fraction", "coordination",
                  "overlap_mean", "overlap_max"):
            row[v] = float(ds[v].mean())
            if v in ("dev_pure_shear", "pressure_isotropic"):
                row[f"{v}_std"] = float(ds[v].std(ddof=1)) if ds.sizes["seed"] > 1 else 0.0
        row["n_seeds"] = int(ds.sizes["seed"])
        row["sensible"] = row["overlap_mean"] <= overlap_limit
        row["misfit"] = row["dev_pure_shear"] / target - 1.0
        rows.append(row)
    return pd.DataFrame(rows)


def choose_stop_pressure(table: pd.DataFrame) -> pd.Series:
    """The stop-pressure variant closest to the target among the physically sensible ones."""
    scan = table[(table.parameter == "stop_pressure") & table.sensible]
    if scan.empty:
        raise ValueError("no stop_pressure variant has a mean overlap within overlap_limit")
    return scan.loc[scan.misfit.abs().idxmin()]
