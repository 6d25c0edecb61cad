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
import errno
import os
import platform
import resource
import secrets
import shutil
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..core import BUILD_FLAGS, KERNEL_HASH, VERSION, State, validate_state
from ..core.numbers import is_finite, is_integer
from . import digests
from .digests import ATTRIBUTES_CHECKSUM, FORMAT, FORMAT_ATTR, INPUTS, attributes_checksum
from .variables import SAMPLE_HISTORY, STATE

# The stages of a sample file (its ``stage`` attribute), in the order they are made.
STAGES = ("fill", "compact", "relax")

if TYPE_CHECKING:
    import xarray as xr


def provenance() -> dict:
    """Attributes every output records: which kernel and package made it, and when."""
    return {
        "kernel_hash": KERNEL_HASH,
        "kernel_build_flags": BUILD_FLAGS,
        "floedem_version": VERSION,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "host": platform.node(),
        "Conventions": "CF-1.8",
        "source": "floedem (Hopkins & Hibler 1991 disk experiments)",
    }


# Attributes that change from run to run of the same inputs; comparisons ignore them (the
# kernel's threads change the wall time only).
RUNTIME_ATTRS = ("created", "host", "wall_time_s", "wall_time_fill_s", "wall_time_compact_s",
                 "wall_time_relax_s", "threads")


@dataclass
class Sample:
    """One stored sample stage (results/samples/<stage>/...nc): the disks and their contact
    history, the stage's attributes (global attributes of the file, apart from the state's
    ``time`` and ``pressure_prev``), and the compaction history (the ``compaction_<name>``
    series along ``compaction_interval``), keyed by ``<name>``."""

    state: State
    attrs: dict
    history: dict = field(default_factory=dict)


class DamagedFileError(ValueError):
    """netCDF cannot read a file back: a failed Fletcher-32 checksum or a broken HDF5 structure."""


class UncheckedFileWarning(UserWarning):
    """A file written without checksums (by an earlier floedem): damage to it would go unseen."""


@contextlib.contextmanager
def _atomic(path):
    """Yields a temporary name next to ``path``, renamed to ``path`` if the block succeeds and
    removed if it does not."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_file(path.parent, f".{path.name}.", ".part")
    try:
        yield tmp
        os.replace(tmp, path)
    except (OSError, RuntimeError) as e:
        _explain_write_error(e, path)
        raise
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


# Free space below which a write that failed is taken to have filled the disk.
FULL_DISK_BYTES = 1 << 20


def _explain_write_error(e: Exception, path: Path) -> None:
    """Say "no space left on device" where it is so: netCDF-C reports a full disk as
    "NetCDF: HDF error" (or as a permission error at creation), so after a failed write the
    free space of the folder decides. Otherwise name the file in netCDF's bare message."""
    if isinstance(e, OSError) and e.errno in (errno.ENOSPC, errno.EDQUOT):
        raise OSError(errno.ENOSPC, f"no space left on device: {path} not written") from None
    try:
        free = shutil.disk_usage(path.parent).free
    except OSError:
        return
    if free < FULL_DISK_BYTES:
        raise OSError(errno.ENOSPC, f"no space left on device: {path} not written ({e}; "
                      f"{free} bytes free)") from None
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit != resource.RLIM_INFINITY:  # netCDF names a write past `ulimit -f` "HDF error" too
        raise OSError(errno.EFBIG, f"file too large: {path} not written ({e}; the file size "
                      f"limit, ulimit -f, is {limit} bytes)") from None
    if "NetCDF:" in str(e) and str(path) not in str(e):
        raise type(e)(f"{e} writing {path}") from e


def _new_file(folder: Path, prefix: str, suffix: str) -> str:
    """Create an empty file of a new random name in ``folder`` with the mode that
    ``open(name, "w")`` gives (0666 less the umask): ``tempfile.mkstemp`` makes it 0600,
    and the rename would carry that mode to the output."""
    for _ in range(100):
        name = folder / f"{prefix}{secrets.token_hex(6)}{suffix}"
        try:
            os.close(os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        return str(name)
    raise FileExistsError(f"no free temporary name {prefix}*{suffix} in {folder}")


def write_sample(sample: Sample, path, inputs=None) -> Path:
    """Write a sample stage as netCDF4, with netCDF4 alone, to ``path`` (atomically), every
    variable with its Fletcher-32 checksum (netCDF then refuses to read damaged data), the
    file signed (:func:`floedem.data.digests.sign`); ``inputs``: the files it was made from,
    as :func:`write_atomic` records them."""
    import netCDF4

    _check_finite({name: getattr(sample.state, name) for name in STATE}, "variable")
    _check_finite(sample.history, "compaction history")
    _check_finite({k: np.asarray(v) for k, v in sample.attrs.items()
                   if isinstance(v, (float, np.floating))}, "attribute")
    try:
        validate_state(sample.state)
    except ValueError as e:
        raise ValueError(f"refusing to write {path}: {e}") from None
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
                var = nc.createVariable(dim, str, (dim,), fletcher32=True)
                var[:] = np.array(labels, dtype=object)
        variables = [(name, getattr(state, name), dims, units, long_name)
                     for name, (dims, units, long_name) in STATE.items()]
        variables += [(f"compaction_{name}", a, *SAMPLE_HISTORY[name])
                      for name, a in sample.history.items()]
        for name, a, dims, units, long_name in variables:
            if a is None:
                continue
            a = np.asarray(a)
            var = nc.createVariable(name, a.dtype, dims, fletcher32=True)
            var.setncatts({"units": units, "long_name": long_name})
            var[...] = a
        nc.setncatts(dict(time=float(state.time), pressure_prev=float(state.pressure_prev),
                          **sample.attrs))
        if inputs is not None:
            nc.setncattr(INPUTS, digests.input_digests(inputs))
        digests.sign(nc)
    return Path(path)


def read_sample(path) -> Sample:
    """Read a sample stage written by :func:`write_sample` (netCDF4 alone). A damaged or
    inconsistent file is refused with one ``ValueError`` naming it: a failed checksum, a
    missing variable or attribute, an integer field stored as floats or beyond its type, and
    every field that reaches the kernel out of range (:func:`floedem.core.validate_state`)."""
    import netCDF4

    with _reading(path, "its header"), netCDF4.Dataset(path) as nc:
        attrs = {k: nc.getncattr(k) for k in nc.ncattrs() if k not in _SIGNATURE}
        for name in ("x", "radius", "cell", "time", "pressure_prev"):
            if name not in nc.variables and name not in attrs:
                raise ValueError(f"{path}: not a floedem sample (no {name!r})")
        arrays = {}
        for name, var in nc.variables.items():
            with _reading(path, f"variable {name!r}"):
                arrays[name] = digests.stored(var)
        _check_signature(path, nc, arrays)
        unchecked = [name for name, var in nc.variables.items()
                     if var.ndim and not var.filters()["fletcher32"]]
    _warn_unchecked(path, unchecked)
    kw = {name: _state_array(path, name, arrays[name]) for name in STATE if name in arrays}
    _check_sample_fields(path, kw, attrs)
    try:
        state = State(time=float(attrs.pop("time")), pressure_prev=float(attrs.pop("pressure_prev")),
                      **kw)
        validate_state(state)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{path}: {e}") from None
    history = {name[len("compaction_"):]: np.asarray(a, dtype=np.float64)
               for name, a in arrays.items() if name.startswith("compaction_")}
    return Sample(state, attrs, history)


@contextlib.contextmanager
def _reading(path, what: str):
    """netCDF-C reports a failed checksum, like any damage to the HDF5 structure, as
    "NetCDF: HDF error" (RuntimeError while reading data, OSError with a negative errno at
    open): one line naming the file instead."""
    try:
        yield
    except (RuntimeError, AttributeError) as e:  # AttributeError: an attribute's header
        if not str(e).startswith("NetCDF:"):
            raise
        raise DamagedFileError(f"{path}: damaged file: {what} cannot be read ({e}: a failed "
                               f"checksum or a broken HDF5 structure); rebuild it") from None
    except OSError as e:
        if e.errno is None or e.errno >= 0:  # not found, no permission: not damage
            raise
        raise DamagedFileError(f"{path}: damaged file: {what} cannot be read ({e.strerror}: a "
                               f"broken HDF5 structure or not netCDF4); rebuild it") from None


def _warn_unchecked(path, names) -> None:
    if names:
        warnings.warn(UncheckedFileWarning(
            f"{path}: written without checksums (by a floedem before Fletcher-32 was added; "
            f"{len(names)} variables, e.g. {names[0]!r}), so damage to it would go unseen: "
            f"rebuild it (rerun the job or the floedem command that made it)"), stacklevel=3)


def _state_array(path, name: str, a: np.ndarray) -> np.ndarray:
    """The stored array as the state's type, refused if a cast would change its values."""
    dtype = np.dtype(_STATE_DTYPES.get(name, np.float64))
    if dtype.kind == "i":
        if a.dtype.kind not in "iu":
            raise ValueError(f"{path}: variable {name!r} must be stored as integers, got {a.dtype}")
        info = np.iinfo(dtype)
        bad = (a < info.min) | (a > info.max)
        if np.any(bad):
            k = tuple(np.argwhere(bad)[0])
            raise ValueError(f"{path}: variable {name!r} holds {a[k]!r} at index {k}, beyond "
                             f"the {dtype} it is read as")
    elif a.dtype.kind not in "fiu":
        raise ValueError(f"{path}: variable {name!r} must be stored as numbers, got {a.dtype}")
    return np.ascontiguousarray(a, dtype=dtype)


def _check_sample_fields(path, arrays: dict, attrs: dict) -> None:
    """The variables and attributes every sample has, and the attributes against the data."""
    for name in ("x", "v", "omega", "radius", "mass", "inertia", "cell"):
        if name not in arrays:
            raise ValueError(f"{path}: not a complete floedem sample: no variable {name!r}")
    for name in ("stage", "n_disks", "seed"):
        if name not in attrs:
            raise ValueError(f"{path}: not a complete floedem sample: no attribute {name!r}")
    stage, n, seed = (attrs[k] for k in ("stage", "n_disks", "seed"))
    if stage not in STAGES:
        raise ValueError(f"{path}: attribute stage must be one of {STAGES}, got {stage!r}")
    # the sample's friction enters with the relaxation: only a relaxed sample must say it
    if stage == "relax" and "mu" not in attrs:
        raise ValueError(f"{path}: not a complete floedem sample: no attribute 'mu'")
    mu = attrs.get("mu", 0.0)
    if not is_integer(n) or n != arrays["radius"].shape[0]:
        raise ValueError(f"{path}: attribute n_disks = {n!r} does not match the "
                         f"{arrays['radius'].shape[0]} disks stored")
    if not (is_integer(seed) and seed >= 0):
        raise ValueError(f"{path}: attribute seed must be a non-negative integer, got {seed!r}")
    if not (is_finite(mu) and mu >= 0):
        raise ValueError(f"{path}: attribute mu must be a finite number >= 0, got {mu!r}")
    block = [k for k in State.NEIGHBOUR_FIELDS if k in arrays]
    if block and len(block) < len(State.NEIGHBOUR_FIELDS):
        missing = [k for k in State.NEIGHBOUR_FIELDS if k not in arrays]
        raise ValueError(f"{path}: neighbour block incomplete: no variable {missing}")
    if bool(block) != (stage != "fill"):
        raise ValueError(f"{path}: a {stage} sample must " + ("not " if stage == "fill" else "")
                         + "hold the neighbour list and contact history (variables "
                         f"{list(State.NEIGHBOUR_FIELDS)})")


_STATE_DTYPES = {"pairs": np.int32, "shifts": np.int32, "fstate": np.int8}


# The global attributes that sign a file: its own, not the data's (not read into a dataset).
_SIGNATURE = (ATTRIBUTES_CHECKSUM, FORMAT_ATTR)


def _check_signature(path, nc, arrays=None) -> None:
    """Refuse a file that is not as floedem's writer made it: in the current format, a
    variable whose data do not match their digest (or that has none) or attributes that do not
    match their checksum (``arrays``: the variables already read, :func:`digests.stored`).
    A file of format 1 is read with an :class:`UncheckedFileWarning` (an edit to its data
    would go unseen), its attributes checked where signed (files written before that checksum
    have none: their variables' checksums are missing too, and :func:`_warn_unchecked` says
    so)."""
    version = digests.file_format(nc)
    if version > FORMAT:
        raise ValueError(f"{path}: written in file format {version} by a newer floedem (this "
                         f"one reads formats up to {FORMAT}); rebuild it or update floedem")
    if version == FORMAT:
        why = digests.unsigned_data(nc, arrays)
        if why is None and ATTRIBUTES_CHECKSUM not in nc.ncattrs():
            why = f"no {ATTRIBUTES_CHECKSUM}, though the file claims format {FORMAT}"
        if why is not None:
            raise DamagedFileError(f"{path}: edited file: {why}; rebuild it")
    else:
        warnings.warn(UncheckedFileWarning(
            f"{path}: written in file format {version}, before the data digests, so an edit "
            f"to its data would go unseen: rebuild it (rerun the job or the floedem command "
            f"that made it)"), stacklevel=3)
    if ATTRIBUTES_CHECKSUM not in nc.ncattrs():
        return
    if str(nc.getncattr(ATTRIBUTES_CHECKSUM)) != attributes_checksum(nc):
        raise DamagedFileError(f"{path}: damaged file: its attributes do not match their "
                               f"checksum ({ATTRIBUTES_CHECKSUM}); rebuild it")


def write_atomic(ds: "xr.Dataset", path, inputs=None) -> Path:
    """Write ``ds`` as netCDF4 to ``path`` via a temporary file in the same folder, every
    variable but the scalars with its Fletcher-32 checksum (HDF5 has none for scalars), the
    file signed (:func:`floedem.data.digests.sign`: every variable's data digest and the
    checksum of the attributes); ``inputs``: the files it was made from, recorded with their
    digests (:data:`INPUTS`, checked by :func:`check_inputs`). Integers as CF-1.8 allows them
    (:func:`_cf_integers`)."""
    import netCDF4

    ds = _cf_integers(ds.copy(deep=False))
    # netCDF has no boolean type: a flag of a parameter record (Experiment.step_check) as 0 or 1
    ds.attrs = {k: int(v) if isinstance(v, (bool, np.bool_)) else v for k, v in ds.attrs.items()
                if k not in _SIGNATURE}
    if inputs is not None:
        ds.attrs[INPUTS] = digests.input_digests(inputs)
    for name, var in ds.variables.items():
        var.attrs.pop(digests.DIGEST, None)
        if var.ndim:
            # a checksum is a filter, and filters need chunked storage
            var.encoding = {k: v for k, v in var.encoding.items() if k != "contiguous"}
            var.encoding["fletcher32"] = True
        if name in ds.dims and var.dtype.kind == "f":
            var.encoding["_FillValue"] = None  # CF: a coordinate variable has no fill value
    with _atomic(path) as tmp:
        ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4")
        with netCDF4.Dataset(tmp, "a") as nc:
            digests.sign(nc)
    return Path(path)


# The integer types of CF-1.8 (the Conventions the files declare): no 64-bit or unsigned ones.
_CF_INTEGERS = (np.int8, np.int16, np.int32)


def _cf_integers(ds: "xr.Dataset") -> "xr.Dataset":
    """``ds`` with every integer variable of a type CF-1.8 lacks (int64, unsigned) as int32,
    refused where a value is beyond int32."""
    for name, var in list(ds.variables.items()):
        if var.dtype.kind not in "iu" or var.dtype in _CF_INTEGERS:
            continue
        a = np.asarray(var.values)
        info = np.iinfo(np.int32)
        if a.size and (a.min() < info.min or a.max() > info.max):
            raise ValueError(f"refusing to write variable {name!r}: values beyond int32, the "
                             "widest integer of CF-1.8")
        new = var.astype(np.int32)
        new.encoding = {k: v for k, v in var.encoding.items() if k != "dtype"}
        ds = ds.assign_coords({name: new}) if name in ds.coords else ds.assign({name: new})
    return ds


def open_dataset(path) -> "xr.Dataset":
    """Load a floedem netCDF file fully into memory (the file is closed on return); a damaged
    or edited one (:func:`_check_signature`) is a :class:`DamagedFileError` naming it."""
    import netCDF4
    import xarray as xr

    # opened once, by netCDF4, and read by xarray through that handle (the path as xarray
    # would name it, ds.encoding["source"], the file's own name for the flags)
    source = os.path.abspath(os.path.expanduser(os.fspath(path)))
    with _reading(path, "its header"):
        nc = netCDF4.Dataset(source)
    try:
        with _reading(path, "its header or data"):
            _check_signature(path, nc)
            ds = xr.open_dataset(xr.backends.NetCDF4DataStore(nc)).load()
    finally:
        nc.close()
    ds.encoding["source"] = source
    for name in _SIGNATURE:
        ds.attrs.pop(name, None)
    for var in ds.variables.values():
        var.attrs.pop(digests.DIGEST, None)
    # A damaged chunk index reads as chunks never written, which HDF5 fills with the fill
    # value (NaN) without any checksum to fail; floedem writes no NaN where it does not say so.
    bad = [name for name, a in _finite_required(ds).items() if not np.all(np.isfinite(a))]
    if bad:
        raise DamagedFileError(f"{path}: damaged file: variable {bad[0]!r} reads non-finite "
                               "values where none were written; rebuild it")
    # (xarray keeps no encoding for index coordinates: judged by the other variables)
    _warn_unchecked(path, [name for name, var in ds.variables.items()
                           if var.ndim and var.encoding.get("fletcher32") is False])
    return ds


def _finite_required(ds: "xr.Dataset") -> dict:
    """name -> values of every floating-point variable of ``ds``, coordinates included, that
    must be finite: all but those declared ``missing="allowed"``. The rule of writing
    (:func:`assert_finite`) and of reading (:func:`open_dataset`)."""
    return {name: var.values for name, var in ds.variables.items()
            if var.dtype.kind == "f" and var.attrs.get("missing") != "allowed"}


def assert_finite(ds: "xr.Dataset") -> None:
    """No NaN or infinity is ever written to disk (NaN placeholders are declared per variable
    with the attribute ``missing="allowed"``)."""
    _check_finite(_finite_required(ds), "variable")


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


class ChangedInputError(ValueError):
    """A product whose inputs are no longer the files it was made from, or a CSV product
    changed after floedem wrote it."""


def record_inputs(outputs, inputs) -> None:
    """Beside every CSV of ``outputs`` (written), its digest and those of the files it was
    made from, ``inputs`` (:func:`floedem.data.digests.write_sidecar`; a netCDF product keeps
    them in itself: :func:`write_atomic`'s ``inputs``)."""
    for out in outputs:
        if str(out).endswith(".csv"):
            digests.write_sidecar(out, inputs, write_json_atomic)


def check_inputs(paths) -> None:
    """Refuse a product of ``paths`` that is not as it was made: a netCDF file whose recorded
    inputs (:data:`INPUTS`) changed since, a CSV changed after it was written or whose inputs
    did (its sidecar); one line naming the product and the file. A netCDF file without the
    record (an earlier floedem's, or not a product) passes: its own signature is checked when
    it is read."""
    for path in paths:
        why = None
        if str(path).endswith(".csv"):
            why = digests.unsigned_csv(path)
        elif str(path).endswith(".nc"):
            with _reading(path, "its header"):
                why = digests.changed_input(digests.header(path)[1])
        if why is not None:
            raise ChangedInputError(f"{path}: {why}; rebuild it")


def write_json_atomic(obj, path) -> Path:
    """Write ``obj`` as indented JSON via a temporary file in the same folder."""
    import json

    with _atomic(path) as tmp, open(tmp, "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")
    return Path(path)
