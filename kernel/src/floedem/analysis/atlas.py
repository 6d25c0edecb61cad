"""A campaign's yield atlas (``results/campaigns/<name>/yield_atlas.nc``): the fits of
``fits.csv`` (:func:`floedem.analysis.set_fits`) on a grid of friction mu and viscous
coefficient kv, for continuum models that take Hibler's ellipse: its aspect ratio e and
strength P, the pure-shear strength and the mean flow-rule angle, each with its standard error
over samples (``<name>_standard_error``, linked by CF's ``ancillary_variables``). Stresses in
N m-1 (the table's P*/m^2 times P*); a (mu, kv) the campaign has not run is NaN."""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from ..core import VERSION
from ..data.variables import ATLAS

# the atlas's variable -> (the fits table's column, whether it is a stress)
COLUMNS = {"ellipse_aspect_ratio": ("ellipse_e", False), "ellipse_strength": ("ellipse_P", True),
           "pure_shear_strength": ("pure_shear_strength", True),
           "flow_rule_angle": ("flow_rule_angle_mean", False)}


def yield_atlas(fits: pd.DataFrame, pstar: float, title: str = "yield atlas") -> xr.Dataset:
    """The atlas of a fits table (one row per curve; each (mu, kv) once)."""
    twice = fits.duplicated(["mu", "kv"], keep=False)
    if twice.any():
        pairs = sorted({(m, k) for m, k in fits.loc[twice, ["mu", "kv"]].itertuples(index=False)})
        raise ValueError(f"the atlas takes each (mu, kv) once; the campaign has several curves "
                         f"at {pairs}")
    mu, kv = np.unique(fits["mu"].to_numpy(float)), np.unique(fits["kv"].to_numpy(float))
    i = np.searchsorted(mu, fits["mu"].to_numpy(float))
    j = np.searchsorted(kv, fits["kv"].to_numpy(float))

    def grid(values, fill=np.nan, dtype=float):
        out = np.full((mu.size, kv.size), fill, dtype=dtype)
        out[i, j] = values
        return out

    ds = xr.Dataset(coords={
        "mu": ("mu", mu, {"units": "1", "long_name": "friction coefficient mu"}),
        "kv": ("kv", kv, {"units": "N s m-1",
                          "long_name": "viscous coefficient kv of the normal force"})})
    for name, (column, stress) in COLUMNS.items():
        scale = float(pstar) if stress else 1.0
        var = ATLAS[name]
        se = f"{name}_standard_error"
        # NaN where the campaign has no curve, no fit or one sample (floedem.data.io: allowed)
        ds[name] = (var.dims, grid(fits[column].to_numpy(float) * scale),
                    {**var.attrs, "ancillary_variables": se, "missing": "allowed"})
        ds[se] = (var.dims, grid(fits[f"{column}_se"].to_numpy(float) * scale),
                  {"units": var.units, "missing": "allowed",
                   "long_name": f"standard error over samples of the {var.long_name}"})
    ds["n_samples"] = (ATLAS["n_samples"].dims,
                       grid(fits["n_samples"].to_numpy(int), 0, np.int32), ATLAS["n_samples"].attrs)
    ds.attrs.update(title=title, pstar=float(pstar), pstar_units="N",
                    sign_convention="compression and convergence positive",
                    standard_error="std (ddof = 1) over the samples of each sample's own fit, "
                                   "over sqrt(n); NaN with one sample",
                    floedem_version=VERSION)
    return ds
