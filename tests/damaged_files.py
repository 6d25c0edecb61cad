"""Damaged and foreign files for the tests of the readers: a file rewritten with one variable
or attribute changed, bytes flipped in place, and the comparison of a sample bit for bit."""

import os

import numpy as np

from floedem.data import digests, io, variables


def state_arrays(sample):
    s = sample.state
    out = {k: getattr(s, k) for k in variables.STATE if getattr(s, k) is not None}
    out.update({f"compaction_{k}": v for k, v in sample.history.items()})
    out.update(time=np.float64(s.time), pressure_prev=np.float64(s.pressure_prev))
    return out


def same_sample(a, b) -> bool:
    """Every array bit for bit (dtype included) and every attribute equal."""
    a_arr, b_arr = state_arrays(a), state_arrays(b)
    return (a_arr.keys() == b_arr.keys()
            and all(a_arr[k].dtype == b_arr[k].dtype and a_arr[k].tobytes() == b_arr[k].tobytes()
                    for k in a_arr)
            and a.attrs.keys() == b.attrs.keys()
            and all(np.array_equal(a.attrs[k], b.attrs[k]) for k in a.attrs))


def rewrite(path, name, values=None, dtype=None, drop=False, attrs=None, checksums=True,
            out=None):
    """Copy the file at ``path`` onto itself (or to ``out``) with one variable changed, retyped
    or dropped, or with attributes changed (None deletes one): what a damaged or foreign file
    holds."""
    import netCDF4

    tmp = path.with_suffix(".tmp")
    with netCDF4.Dataset(path) as src, netCDF4.Dataset(tmp, "w") as dst:
        src.set_auto_mask(False)
        for d, dim in src.dimensions.items():
            dst.createDimension(d, len(dim))
        for k, v in src.variables.items():
            if k == name and drop:
                continue
            a = v[...] if k != name or values is None else values
            t = dtype if k == name and dtype is not None else v.datatype
            w = dst.createVariable(k, t, v.dimensions, fletcher32=checksums and bool(v.ndim))
            w.setncatts({n: v.getncattr(n) for n in v.ncattrs() if n != digests.DIGEST})
            w[...] = a
        new = {n: src.getncattr(n) for n in src.ncattrs()}
        for k, value in (attrs or {}).items():
            if value is None:
                new.pop(k)
            else:
                new[k] = value
        # a writer of consistent files (checksums on) signs them; an old one did not
        for signature in (io.ATTRIBUTES_CHECKSUM, digests.FORMAT_ATTR):
            new.pop(signature, None)
        dst.setncatts(new)
        if checksums:
            digests.sign(dst)
    os.replace(tmp, out or path)
    return out or path


def flip(data: bytes, pos: int, pattern: str, width: int = 20) -> bytes:
    b = bytearray(data)
    for k in range(pos, min(pos + width, len(b))):
        b[k] = {"xor ff": b[k] ^ 0xFF, "set ff": 0xFF, "xor 5a": b[k] ^ 0x5A}[pattern]
    return bytes(b)
