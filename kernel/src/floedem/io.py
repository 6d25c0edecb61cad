"""netCDF I/O: every file is written to a temporary name and renamed when complete, so a
killed job never leaves a file that looks finished.

The layout of every file floedem writes is documented in ``docs/data.md``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import platform
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from . import __version__
from .kernel import KERNEL_HASH, BUILD_FLAGS, State

# variables of a stored state: name -> (dims, units, long_name)
STATE_VARS = {
    "x": (("disk", "axis"), "m", "disk centre position"),
    "v": (("disk", "axis"), "m s-1", "peculiar velocity at the half step"),
    "omega": (("disk",), "rad s-1", "angular velocity at the half step"),
    "radius": (("disk",), "m", "disk radius"),
    "mass": (("disk",), "kg", "disk mass (unit thickness)"),
    "inertia": (("disk",), "kg m2", "moment of inertia about the disk centre"),
    "cell": (("axis",), "m", "periodic cell side length"),
    "pairs": (("pair", "pair_end"), "1", "near-neighbour pair (disk indices i < j)"),
    "shifts": (("pair", "pair_end"), "1", "periodic image of disk j, in cell lengths"),
    "ft": (("pair",), "N", "tangential contact force history (on j along t)"),
    "fstate": (("pair",), "1", "normal force state: 0 none, 1 creeping, 2 failing"),
    "disp": (("disk", "axis"), "m", "peculiar displacement since the last neighbour refresh"),
    "growth": (("axis",), "1", "growth of space since the last neighbour refresh"),
}


def provenance() -> dict:
    """Attributes every output records: which kernel and package made it, and when."""
    return {
        "kernel_hash": KERNEL_HASH,
        "kernel_build_flags": BUILD_FLAGS,
        "floedem_version": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "host": platform.node(),
        "Conventions": "CF-1.8",
        "source": "floedem (Hopkins & Hibler 1991 disk experiments)",
    }


# Attributes that change from run to run of the same inputs; comparisons ignore them.
RUNTIME_ATTRS = ("created", "host", "wall_time_s", "wall_time_fill_s", "wall_time_compact_s",
                 "wall_time_relax_s")


def state_to_dataset(state: State) -> xr.Dataset:
    data = {}
    for name, (dims, units, long_name) in STATE_VARS.items():
        a = getattr(state, name)
        if a is None:
            continue
        data[name] = xr.Variable(dims, a, {"units": units, "long_name": long_name})
    ds = xr.Dataset(data, coords={"axis": ["x", "y"]})
    if "pair_end" in ds.dims:
        ds = ds.assign_coords(pair_end=["i", "j"])
    ds.attrs.update(time=float(state.time), pressure_prev=float(state.pressure_prev))
    return ds


def state_from_dataset(ds: xr.Dataset) -> State:
    kw = {}
    for name in STATE_VARS:
        if name in ds:
            a = ds[name].values
            if name in ("pairs", "shifts"):
                a = a.astype(np.int32)
            elif name == "fstate":
                a = a.astype(np.int8)
            kw[name] = np.ascontiguousarray(a)
    return State(time=float(ds.attrs["time"]), pressure_prev=float(ds.attrs["pressure_prev"]), **kw)


def write_atomic(ds: xr.Dataset, path) -> Path:
    """Write ``ds`` as netCDF4 to ``path`` via a temporary file in the same folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4")
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    return path


def open_dataset(path) -> xr.Dataset:
    """Load a floedem netCDF file fully into memory (the file is closed on return)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


def assert_finite(ds: xr.Dataset) -> None:
    """No NaN or infinity is ever written to disk (NaN placeholders are declared per variable
    with the attribute ``missing="allowed"``)."""
    for name, var in ds.data_vars.items():
        if var.attrs.get("missing") == "allowed" or not np.issubdtype(var.dtype, np.floating):
            continue
        if not np.all(np.isfinite(var.values)):
            raise ValueError(f"refusing to write non-finite values in variable {name!r}")


def write_csv_atomic(table, path) -> Path:
    """Write a pandas DataFrame as CSV via a temporary file in the same folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.part")
    table.to_csv(tmp, index=False, float_format="%.6g")
    os.replace(tmp, path)
    return path
