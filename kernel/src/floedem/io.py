"""netCDF I/O: every file is written to a temporary name and renamed when complete, so a
killed job never leaves a file that looks finished.

Samples are read and written with netCDF4 alone (:func:`read_sample`, :func:`write_sample`),
so that the short sample-stage jobs do not pay for importing xarray and pandas; every other
file goes through xarray, which is imported only where it is needed. Both give the same
layout, documented in ``results/README.md``.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import os
import platform
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from . import __version__
from .kernel import KERNEL_HASH, BUILD_FLAGS, State

if TYPE_CHECKING:
    import xarray as xr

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
    "fn": (("pair",), "N", "normal contact force of the last implicit step (solver warm start)"),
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


@dataclass
class Sample:
    """One stored sample stage (results/samples/<stage>/...nc): the disks and their contact
    history, the stage's attributes (global attributes of the file, apart from the state's
    ``time`` and ``pressure_prev``), and the compaction history (the ``compaction_<name>``
    series along ``compaction_interval``), keyed by ``<name>``."""

    state: State
    attrs: dict
    history: dict = field(default_factory=dict)


@contextlib.contextmanager
def _atomic(path):
    """Yields a temporary name next to ``path``, renamed to ``path`` if the block succeeds and
    removed if it does not."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def write_sample(sample: Sample, path) -> Path:
    """Write a sample stage as netCDF4, with netCDF4 alone, to ``path`` (atomically)."""
    import netCDF4

    _check_finite({name: getattr(sample.state, name) for name in STATE_VARS}, "variable")
    _check_finite(sample.history, "compaction history")
    state = sample.state
    sizes = dict(disk=state.n, axis=2)
    if state.pairs is not None:
        sizes.update(pair=state.pairs.shape[0], pair_end=2)
    if sample.history:
        sizes["compaction_interval"] = len(next(iter(sample.history.values())))
    with _atomic(path) as tmp, netCDF4.Dataset(tmp, "w", format="NETCDF4") as nc:
        for dim, size in sizes.items():
            nc.createDimension(dim, size)
        for dim, labels in (("axis", ["x", "y"]), ("pair_end", ["i", "j"])):
            if dim in sizes:
                nc.createVariable(dim, str, (dim,))[:] = np.array(labels, dtype=object)
        variables = [(name, getattr(state, name), dims, units, long_name)
                     for name, (dims, units, long_name) in STATE_VARS.items()]
        variables += [(f"compaction_{name}", a, ("compaction_interval",)) + SAMPLE_HISTORY[name]
                      for name, a in sample.history.items()]
        for name, a, dims, units, long_name in variables:
            if a is None:
                continue
            a = np.asarray(a)
            var = nc.createVariable(name, a.dtype, dims)
            var.setncatts({"units": units, "long_name": long_name})
            var[...] = a
        nc.setncatts(dict(time=float(state.time), pressure_prev=float(state.pressure_prev),
                          **sample.attrs))
    return Path(path)


def read_sample(path) -> Sample:
    """Read a sample stage written by :func:`write_sample` (netCDF4 alone)."""
    import netCDF4

    with netCDF4.Dataset(path) as nc:
        nc.set_auto_mask(False)
        attrs = {k: nc.getncattr(k) for k in nc.ncattrs()}
        for name in ("x", "radius", "cell", "time", "pressure_prev"):
            if name not in nc.variables and name not in attrs:
                raise ValueError(f"{path}: not a floedem sample (no {name!r})")
        arrays = {name: nc[name][...] for name in nc.variables}
    kw = {name: np.ascontiguousarray(arrays[name], dtype=_STATE_DTYPES.get(name, np.float64))
          for name in STATE_VARS if name in arrays}
    state = State(time=float(attrs.pop("time")), pressure_prev=float(attrs.pop("pressure_prev")),
                  **kw)
    history = {name[len("compaction_"):]: np.asarray(a, dtype=np.float64)
               for name, a in arrays.items() if name.startswith("compaction_")}
    return Sample(state, attrs, history)


# the compaction history of a sample: name -> (units, long_name) of compaction_<name>
SAMPLE_HISTORY = {
    "time": ("s", "end of compaction interval"),
    "pressure": ("N m-1", "interval mean pressure (sigma_xx + sigma_yy) / 2 during compaction"),
    "area_fraction": ("1", "area fraction at the interval end during compaction"),
    "coordination": ("1", "interval mean coordination number during compaction"),
    "kinetic_energy": ("J", "kinetic energy at the interval end during compaction"),
}

_STATE_DTYPES = {"pairs": np.int32, "shifts": np.int32, "fstate": np.int8}


def write_atomic(ds: "xr.Dataset", path) -> Path:
    """Write ``ds`` as netCDF4 to ``path`` via a temporary file in the same folder."""
    with _atomic(path) as tmp:
        ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4")
    return Path(path)


def open_dataset(path) -> "xr.Dataset":
    """Load a floedem netCDF file fully into memory (the file is closed on return)."""
    import xarray as xr

    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.load()


def assert_finite(ds: "xr.Dataset") -> None:
    """No NaN or infinity is ever written to disk (NaN placeholders are declared per variable
    with the attribute ``missing="allowed"``)."""
    _check_finite({name: var.values for name, var in ds.data_vars.items()
                   if var.attrs.get("missing") != "allowed"}, "variable")


def _check_finite(arrays: dict, what: str) -> None:
    for name, a in arrays.items():
        if a is None or not np.issubdtype(np.asarray(a).dtype, np.floating):
            continue
        if not np.all(np.isfinite(a)):
            raise ValueError(f"refusing to write non-finite values in {what} {name!r}")


def write_csv_atomic(table, path) -> Path:
    """Write a pandas DataFrame as CSV via a temporary file in the same folder."""
    with _atomic(path) as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    return Path(path)


def write_json_atomic(obj, path) -> Path:
    """Write ``obj`` as indented JSON via a temporary file in the same folder."""
    import json

    with _atomic(path) as tmp, open(tmp, "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")
    return Path(path)
