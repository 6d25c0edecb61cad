"""The digests that sign a floedem file, and the record of the files a product was made from.

A netCDF file of the current format (its global attribute :data:`FORMAT_ATTR` =
:data:`FORMAT`) carries, on every variable, the SHA-256 of its data as stored (:data:`DIGEST`,
:func:`data_digest`: the bytes in C order, little-endian, with the dtype, shape and dimension
names), and one SHA-256 over every attribute of the file, these digests included
(:data:`ATTRIBUTES_CHECKSUM`, :func:`attributes_checksum`): together the file's signature,
:func:`sign`. HDF5's Fletcher-32 refuses damaged bytes; the signature refuses a file changed by
anything but floedem's writer (an edit with netCDF4 or xarray recomputes Fletcher-32, not the
signature). It is not a seal: an edit that recomputes the signature passes.

A product records the digest of each file it was made from (:func:`input_digests`: the
signature of a netCDF file, the SHA-256 of any other file's bytes), in its attribute
:data:`INPUTS` or, for a CSV, in the sidecar :func:`sidecar` beside it, with the CSV's own
digest; :func:`changed_input` finds an input that is no longer the one recorded.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Iterable, Optional

import numpy as np

# The file format: 2 adds the data digests to the attributes checksum of format 1 (files
# without FORMAT_ATTR: Fletcher-32 on the variables, the attributes signed).
FORMAT_ATTR = "floedem_format"
FORMAT = 2

# The global attribute that holds the checksum of every other attribute of a file, global
# and per variable, as netCDF stores them (HDF5's Fletcher-32 covers the variables' data, not
# the attributes: an experiment's kv, rates and seed, a variable's units or fill value), and
# so of the data digests.
ATTRIBUTES_CHECKSUM = "attributes_checksum"
# The attribute of every variable that holds the digest of its data.
DIGEST = "digest"
# The global attribute of a product that lists the files it was made from with their digests.
INPUTS = "input_digests"

_HEX = 32  # the hex digits kept of a SHA-256


def attributes_checksum(nc) -> str:
    """The checksum of every attribute of the open netCDF4 file ``nc`` (all but
    :data:`ATTRIBUTES_CHECKSUM`): numbers by their float64 bytes, text as text."""
    h = hashlib.sha256()
    items = [("", k, nc.getncattr(k)) for k in nc.ncattrs() if k != ATTRIBUTES_CHECKSUM]
    items += [(name, k, var.getncattr(k)) for name, var in nc.variables.items()
              for k in var.ncattrs()]
    for owner, key, value in sorted(items, key=lambda t: (t[0], t[1])):
        a = np.atleast_1d(np.asarray(value))
        if a.dtype.kind in "biuf":
            raw = np.ascontiguousarray(a, dtype=np.float64).tobytes()
        else:
            raw = _text(a)
        h.update(f"{owner}/{key}\x1e".encode() + raw + b"\x1d")
    return h.hexdigest()[:_HEX]


def _text(a: np.ndarray) -> bytes:
    return "\x1f".join(x.decode() if isinstance(x, bytes) else str(x) for x in a.ravel()).encode()


def stored(var) -> np.ndarray:
    """The data of the netCDF4 variable ``var`` as stored: no mask, scale or character join."""
    var.set_auto_maskandscale(False)
    var.set_auto_chartostring(False)
    return np.asarray(var[...])


def data_digest(a: np.ndarray, dims: tuple) -> str:
    """The digest of one variable's data ``a`` (as :func:`stored` reads it) on ``dims``: its
    dtype (little-endian), shape and dimension names, then its bytes in C order, little-endian
    (text: its strings)."""
    if a.dtype.kind in "biufc":
        le = a.dtype.newbyteorder("<")
        kind, raw = le.str, np.ascontiguousarray(a, dtype=le).tobytes()
    else:
        kind, raw = "str", _text(a)
    h = hashlib.sha256(f"{kind}\x1e{a.shape}\x1e{','.join(dims)}\x1e".encode())
    h.update(raw)
    return h.hexdigest()[:_HEX]


def sign(nc) -> None:
    """Sign the netCDF4 file ``nc``, open for writing: the format, every variable's data
    digest, then the checksum of all the attributes."""
    nc.setncattr(FORMAT_ATTR, FORMAT)
    for var in nc.variables.values():
        var.setncattr(DIGEST, data_digest(stored(var), var.dimensions))
    nc.setncattr(ATTRIBUTES_CHECKSUM, attributes_checksum(nc))


def unsigned_data(nc, arrays: Optional[dict] = None) -> Optional[str]:
    """Why the data of the open file ``nc`` of the current format do not match their
    digests, naming the variable (None if they match); ``arrays``: the variables already read
    with :func:`stored`."""
    for name, var in nc.variables.items():
        if DIGEST not in var.ncattrs():
            return (f"variable {name!r} has no digest, though the file claims format {FORMAT} "
                    "(written by something other than floedem's writer)")
        a = arrays[name] if arrays is not None and name in arrays else stored(var)
        if str(var.getncattr(DIGEST)) != data_digest(a, var.dimensions):
            return (f"variable {name!r} does not match its digest (changed after floedem "
                    "wrote it)")
    return None


def file_format(nc) -> int:
    """The format the open file ``nc`` claims (1: written before the format was recorded)."""
    return int(nc.getncattr(FORMAT_ATTR)) if FORMAT_ATTR in nc.ncattrs() else 1


# (path, mtime, size, inode) -> a netCDF file's (signature, inputs record): a product's check
# reads each file's header once however many products list it
_HEADERS: dict = {}


def header(path) -> tuple:
    """The signature of the netCDF file at ``path`` (None if it has none) and the record of
    its inputs (:data:`INPUTS`, "" if none), from its header."""
    import netCDF4

    st = os.stat(path)
    key = (os.path.abspath(path), st.st_mtime_ns, st.st_size, st.st_ino)
    if key not in _HEADERS:
        with netCDF4.Dataset(path) as nc:
            names = nc.ncattrs()
            _HEADERS[key] = tuple(str(nc.getncattr(k)) if k in names else default
                                  for k, default in ((ATTRIBUTES_CHECKSUM, None), (INPUTS, "")))
    return _HEADERS[key]


def file_digest(path) -> str:
    """The digest of a file: a netCDF file's signature (:data:`ATTRIBUTES_CHECKSUM`, which covers
    its data and attributes), else the SHA-256 of its bytes."""
    signature = header(path)[0] if Path(path).suffix == ".nc" else None
    return signature or bytes_digest(path)


def bytes_digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:_HEX]


def input_digests(paths: Iterable) -> str:
    """The record of the files a product was made from: one line ``<digest> <path>`` each, the
    path as given (relative to the workflow's folder)."""
    return "\n".join(f"{file_digest(p)} {p}" for p in sorted({str(p) for p in paths}))


def changed_input(record: str) -> Optional[str]:
    """Why an input of the record (:func:`input_digests`) is not the file the product was made
    from, naming it (None if every one is). An input no longer there passes: Snakemake does
    not need a product's inputs once it is made (a copied or cleaned-up run)."""
    for line in str(record).splitlines():
        digest, _, path = line.partition(" ")
        if Path(path).exists() and file_digest(path) != digest:
            return f"made from {path}, which changed since (not the digest recorded)"
    return None


def sidecar(csv) -> Path:
    """The file beside a CSV product that holds its digest and its inputs'."""
    csv = Path(csv)
    return csv.with_name(f"{csv.stem}.digests.json")


def write_sidecar(csv, inputs: Iterable, write_json) -> Path:
    """Record the digest of the CSV written at ``csv`` and those of its ``inputs`` (with
    ``write_json``, an atomic writer)."""
    inputs = list(inputs)
    return write_json({"file": Path(csv).name, "digest": bytes_digest(csv),
                       INPUTS: input_digests(inputs).splitlines()}, sidecar(csv))


def unsigned_csv(csv) -> Optional[str]:
    """Why the CSV product at ``csv`` is not as floedem wrote it from its inputs (None if it
    is): no sidecar, bytes changed, or an input changed since."""
    side = sidecar(csv)
    if not side.exists():
        return f"no record of its digest ({side.name} is not there)"
    record = json.loads(side.read_text())
    if record.get("digest") != bytes_digest(csv):
        return f"does not match its digest in {side.name} (changed after floedem wrote it)"
    return changed_input("\n".join(record.get(INPUTS, [])))
