"""Principal stresses by role of an experiment's interval tensors (the tensor arithmetic,
:mod:`floedem.core.stress`, is re-exported here)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..core.stress import (check_orientation, principal_axes, principal_stresses,
                           project_on_axes, role_stresses, symmetric_part)
from ..data.variables import POINT

__all__ = ["check_orientation", "experiment_principal", "interval_tensors", "principal_axes",
           "principal_stresses", "project_on_axes", "role_stresses", "symmetric_part"]


def experiment_principal(ds: xr.Dataset) -> xr.Dataset:
    """Per-interval principal stresses by role of one experiment (dims ``interval``)."""
    r = role_stresses(interval_tensors(ds, "stress"), ds.attrs["orientation"],
                      interval_tensors(ds, "stress_normal"),
                      interval_tensors(ds, "stress_tangential"))
    out = xr.Dataset({k: (("interval",), np.asarray(v)) for k, v in r.items()},
                     coords={"time": ("interval", ds["time"].values)})
    for k in out.data_vars:
        out[k].attrs.update(POINT[k].attrs)
    return out


def interval_tensors(ds: xr.Dataset, name: str) -> np.ndarray:
    """The per-interval tensors ``name`` of an experiment as an array (interval, 2, 2)."""
    return ds[name].transpose(..., "i", "j").values

