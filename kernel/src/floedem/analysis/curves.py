"""The yield curves of one set: assembled from its experiments (:func:`assemble`, the file
``results/yield_curves/<set>.nc``), read back (:func:`load_yield_curve`), and the points of
one curve (:func:`curve_points`, :func:`mirrored`).

Yield-curve files keep stresses in N m-1 with P* as an attribute; tables and figures divide
by P* (the paper's "P*/m^2"). Compression and convergence are positive (docs/model.md,
section 1).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Iterable, Optional, Sequence

import numpy as np
import xarray as xr

from ..core import VERSION
from ..runs.flags import Advice, check as check_flags, flagged_runs, is_flagged
from ..data.io import open_dataset
from ..data.variables import POINT
from .points import NoIntervalError, yield_point
from .stresses import check_orientation

CURVE_KEYS = ("mu", "kv", "time", "size", "n_disks")
_CURVE_KEY_LONG = {
    "mu": "friction coefficient mu",
    "kv": "viscous coefficient kv (N s m-1)",
    "time": "end time of the averaging interval (s)",
    "size": "control-area size (normal or doubled)",
    "n_disks": "number of disks in the cell",
}
_SIZE_ORDER = {"normal": 0, "doubled": 1}


def _as_dataset(d) -> xr.Dataset:
    return d if isinstance(d, xr.Dataset) else open_dataset(d)


def run_ratio(attrs: dict) -> float:
    """An experiment's strain-rate ratio e_v / e_c (its attributes), checked against its
    ``ratio`` attribute and rounded to 9 digits."""
    e_c, e_v = float(attrs["e_c"]), float(attrs["e_v"])
    ratio = float(attrs.get("ratio", e_v / e_c))
    if not math.isclose(ratio, e_v / e_c, rel_tol=1e-6, abs_tol=1e-9):
        raise ValueError(f"attribute ratio = {ratio} disagrees with e_v/e_c = {e_v / e_c}")
    return round(ratio, 9)


def _curve_value(attrs: dict, key: str):
    if key == "size":
        return str(attrs["size"])
    return float(attrs[key])


def curve_label(key: str, value) -> str:
    """The label of a curve: ``mu=0.5``, ``kv=2000``, ``t=0.02``, ``size=doubled``."""
    if key == "size":
        return f"size={value}"
    name = "t" if key == "time" else key
    return f"{name}={float(value):g}"


def _companions(exps: list, set_name: str, curve_key: str) -> list:
    """For keys that combine sets ("time": divergence runs with the kv = 2000 sweep; "size":
    doubled with normal samples), keep another set's experiments only where (mu, kv) match
    the experiments of ``set_name`` itself."""
    if curve_key not in ("time", "size"):
        return exps
    own = [d for d in exps if d.attrs.get("set") == set_name]
    if not own:
        return exps
    keys = {(float(d.attrs["mu"]), float(d.attrs["kv"])) for d in own}
    if len(keys) != 1:
        raise ValueError(f"set {set_name!r}: experiments with several (mu, kv): {sorted(keys)}")
    (mu, kv), = keys
    return [d for d in exps if d.attrs.get("set") == set_name
            or (math.isclose(float(d.attrs["mu"]), mu) and math.isclose(float(d.attrs["kv"]), kv))]


def nanstat(a: np.ndarray, fn: str, axis: int = -1, ddof: int = 0) -> np.ndarray:
    """numpy's nan<fn> (mean, std, min, max) along ``axis`` without warnings for all-NaN
    slices; std is NaN where at most ``ddof`` values are finite."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=RuntimeWarning)
        if fn == "std":
            n = np.sum(np.isfinite(a), axis=axis)
            s = np.nanstd(a, axis=axis, ddof=ddof)
            return np.where(n > ddof, s, np.nan)
        return getattr(np, f"nan{fn}")(a, axis=axis)


def assemble(datasets: Iterable, set_name: str, curve_key: str,
             times: Optional[Sequence[float]] = None,
             time_tolerance: Optional[float] = None, allow_flagged: bool = False,
             advice: Optional[Advice] = None) -> xr.Dataset:
    """Yield curves of one set, for ``results/yield_curves/<set>.nc``.

    ``datasets``: experiment datasets (or paths to their netCDF files). ``curve_key``: what
    makes one curve: "mu" (friction set), "kv" (damping set), "size" (size check: normal and
    doubled samples), "n_disks" (size convergence: one curve per cell size) or "time" (divergence: one curve per entry of ``times``, each from the
    interval that ends at that time, see :func:`interval_at`; experiments that do not reach a
    time are left out of that curve). For "time" and "size" the experiments of other sets
    are kept only where their (mu, kv) match those of ``set_name`` (so the whole damping set
    may be passed with the divergence runs).

    A run is one (sample seed, orientation) within a curve. Means, spreads and ranges are
    over the runs of a (curve, ratio), sigma_c with sigma_c and sigma_v with sigma_v; std
    uses ddof = 1 (NaN for a single run). Raw per-run values are kept as ``<name>_raw``
    (NaN where a run is absent).

    Flagged experiments (:mod:`floedem.runs.flags`: time step past its limit) are refused, in one
    :class:`~floedem.runs.flags.FlaggedRunsError` that lists them and names the fix (``advice``:
    the config's timing and the measured limits); with ``allow_flagged`` they are carried, and
    ``flagged_raw`` (curve, ratio, run) and ``flagged`` (curve, ratio: any of its runs) mark
    them.
    """
    if curve_key not in CURVE_KEYS:
        raise ValueError(f"curve_key must be one of {CURVE_KEYS}, got {curve_key!r}")
    if curve_key == "time":
        if not times:
            raise ValueError("curve_key='time' needs the times of the curves")
        times = [float(t) for t in times]
    elif times is not None:
        raise ValueError("times is only used with curve_key='time'")
    exps = [_as_dataset(d) for d in datasets]
    if not exps:
        raise ValueError(f"set {set_name!r}: no experiments")
    exps = _companions(exps, set_name, curve_key)
    check_flags((r for ds in exps for r in flagged_runs([ds])), allow_flagged,
                f"set {set_name!r}", advice)

    records = []
    for ds in exps:
        a = ds.attrs
        ratio = run_ratio(a)
        run_key = (int(a["seed"]), check_orientation(a["orientation"]))
        if curve_key == "time":
            for t in times:
                try:
                    p = yield_point(ds, at_time=t, time_tolerance=time_tolerance)
                except NoIntervalError:
                    continue
                records.append((t, ratio, run_key, p, a))
        else:
            records.append((_curve_value(a, curve_key), ratio, run_key,
                            yield_point(ds), a))
    if curve_key == "time":
        missing = [t for t in times if not any(r[0] == t for r in records)]
        if missing:
            raise ValueError(f"no experiment has an interval ending at t = {missing}")

    values = sorted({r[0] for r in records},
                    key=(lambda v: (_SIZE_ORDER.get(v, 9), v)) if curve_key == "size" else None)
    ratios = sorted({r[1] for r in records})
    runs = {v: sorted({r[2] for r in records if r[0] == v}) for v in values}
    n_run = max(len(r) for r in runs.values())
    shape = (len(values), len(ratios), n_run)

    # parameters other than the curve key must be unique within a curve
    params = {"mu": "mu", "kv": "kv", "size": "size", "n_disks": "n_disks",
              "mean_diameter": "mean_diameter", "pstar": "pstar"}
    curve_params = {k: [] for k in params}
    for v in values:
        rec = [r for r in records if r[0] == v]
        for k in params:
            got = {(str(r[4][k]) if k == "size" else float(r[4][k])) for r in rec if k in r[4]}
            if k not in ("size", "n_disks") and len(got) > 1 and \
                    not np.allclose(sorted(got), min(got), rtol=1e-9):
                raise ValueError(f"curve {curve_label(curve_key, v)}: several values of "
                                 f"{k}: {sorted(got)}")
            if k == "size" and len(got) > 1:
                raise ValueError(f"curve {curve_label(curve_key, v)}: several sizes {sorted(got)}")
            curve_params[k].append(sorted(got)[0] if got else (np.nan if k != "size" else ""))
    pstars = set(curve_params["pstar"])
    if len(pstars) != 1:
        raise ValueError(f"set {set_name!r}: several values of pstar: {sorted(pstars)}")
    pstar = pstars.pop()

    raw = {name: np.full(shape, np.nan) for name in POINT}
    seed = np.full((len(values), n_run), -1, dtype=np.int32)  # CF-1.8: no 64-bit integers
    orient = np.full((len(values), n_run), "", dtype=object)
    sample = np.full((len(values), n_run), "", dtype=object)
    flagged = np.zeros(shape, dtype=bool)
    for v, ratio, run_key, p, a in records:
        c, r = values.index(v), ratios.index(ratio)
        k = runs[v].index(run_key)
        if np.isfinite(raw["sigma_c"][c, r, k]):
            raise ValueError(f"two experiments for {curve_label(curve_key, v)}, ratio {ratio}, "
                             f"seed {run_key[0]}, orientation {run_key[1]}: pass one set at "
                             "a time")
        for name in POINT:
            raw[name][c, r, k] = float(a[name]) if name in ("e_c", "e_v") else p[name]
        seed[c, k], orient[c, k] = run_key
        sample[c, k] = str(a.get("sample_file", ""))
        flagged[c, r, k] = is_flagged(a)

    dims3, dims2 = ("curve", "ratio", "run"), ("curve", "ratio")
    out = xr.Dataset(coords={
        "curve": ("curve", [curve_label(curve_key, v) for v in values],
                  {"long_name": "yield curve label"}),
        "ratio": ("ratio", np.array(ratios, dtype=float),
                  {"units": "1", "long_name": "strain-rate ratio e_v/e_c"}),
        "run": ("run", np.arange(n_run, dtype=np.int32),
                {"units": "1", "long_name": "run (sample seed x orientation) within a curve"}),
        "curve_value": ("curve", np.array(values, dtype=object if curve_key == "size" else float),
                        {"units": {"mu": "1", "kv": "N s m-1", "time": "s", "size": "1",
                                   "n_disks": "1"}[curve_key],
                         "long_name": _CURVE_KEY_LONG[curve_key]}),
    })

    def put(name, dims, data, units, long_name):
        attrs = {"units": units, "long_name": long_name}
        if np.issubdtype(np.asarray(data).dtype, np.floating):
            attrs["missing"] = "allowed"
        out[name] = xr.Variable(dims, data, attrs)

    n_runs = np.sum(np.isfinite(raw["sigma_c"]), axis=-1)
    for name in POINT:
        _, units, long_name = POINT[name]
        put(name, dims2, nanstat(raw[name], "mean"), units, f"{long_name}, mean over runs")
        put(f"{name}_raw", dims3, raw[name], units, f"{long_name}, per run")
    for name in ("sigma_c", "sigma_v", "sigma_dev", "sigma_dev_normal", "sigma_dev_tangential",
                 "failing_fraction", "coordination", "angle"):
        _, units, long_name = POINT[name]
        put(f"{name}_std", dims2, nanstat(raw[name], "std", ddof=1), units,
            f"{long_name}, standard deviation over runs (ddof=1)")
    for name in ("sigma_c", "sigma_v"):
        _, units, long_name = POINT[name]
        put(f"{name}_min", dims2, nanstat(raw[name], "min"), units,
            f"{long_name}, minimum over runs")
        put(f"{name}_max", dims2, nanstat(raw[name], "max"), units,
            f"{long_name}, maximum over runs")
        put(f"{name}_minus_last", dims2, nanstat(raw[name] - raw[f"{name}_last"], "mean"), units,
            f"{long_name}: yield point minus the last interval alone, mean over runs")
    put("n_runs", dims2, n_runs.astype(np.int32), "1", "number of runs averaged")
    put("flagged_raw", dims3, flagged, "1", "the run is flagged: its time step is past its limit "
        "(chatter_flagged or above_stable_limit, floedem.runs.flags)")
    put("flagged", dims2, flagged.any(axis=-1), "1", "a run averaged into the point is flagged: "
        "its time step is past its limit (chatter_flagged or above_stable_limit, floedem.runs.flags)")
    kv = np.array(curve_params["kv"], dtype=float)
    d = np.array(curve_params["mean_diameter"], dtype=float)
    put("K", dims2, d[:, None] * out["e_c"].values * kv[:, None] / pstar, "1",
        "non-dimensional group K = <d> e_c kv / P*")
    put("mu", ("curve",), np.array(curve_params["mu"], dtype=float), "1", "friction coefficient")
    put("kv", ("curve",), kv, "N s m-1", "viscous coefficient of the normal force")
    put("mean_diameter", ("curve",), d, "m", "mean disk diameter <d>")
    put("n_disks", ("curve",), np.array(curve_params["n_disks"], dtype=float), "1",
        "number of disks")
    put("size", ("curve",), np.array(curve_params["size"], dtype=object), "1",
        "control-area size")
    put("seed", ("curve", "run"), seed, "1", "sample seed of the run (-1: no run)")
    put("orientation", ("curve", "run"), orient, "1",
        "axis of the constant strain rate of the run ('' : no run)")
    put("sample_file", ("curve", "run"), sample, "1", "sample file of the run")

    hashes = sorted({str(d.attrs.get("kernel_hash", "")) for d in exps} - {""})
    out.attrs.update({
        "title": f"yield curves of the {set_name} set",
        "set": set_name,
        "curve_key": curve_key,
        "curve_key_long_name": _CURVE_KEY_LONG[curve_key],
        "pstar": float(pstar),
        "pstar_units": "N",
        "point": ("interval ending at each time of the curve" if curve_key == "time"
                  else "tensor mean of the interval averages after the first interval"),
        "sign_convention": "compression and convergence positive",
        "n_experiments": len({id(r[4]) for r in records}),
        "flagged_experiments": len({id(r[4]) for r in records if is_flagged(r[4])}),
        "kernel_hash": ",".join(hashes),
    })
    if curve_key == "time":
        out.attrs["times"] = np.array(times, dtype=float)
        if time_tolerance is not None:
            out.attrs["time_tolerance"] = float(time_tolerance)
    out.attrs["floedem_version"] = VERSION
    return out


def load_yield_curve(path) -> xr.Dataset:
    """Load a yield-curve file made by :func:`assemble` into memory (the file is closed),
    refused if damaged or edited (:func:`floedem.data.io.open_dataset`)."""
    ds = open_dataset(path)
    for key in ("set", "curve_key", "pstar"):
        if key not in ds.attrs:
            raise ValueError(f"{path}: not a yield-curve file (no attribute {key!r})")
    if "flagged" not in ds:
        raise ValueError(f"{path}: no variable 'flagged': made by an older floedem, before "
                         f"flagged runs were marked; rebuild it (snakemake -j2 {path})")
    for name in ("orientation", "size", "sample_file", "curve_value"):
        if name in ds and ds[name].dtype.kind in "SO":
            ds[name] = ds[name].astype(str).astype(object)
    return ds


def point_flags(yc: xr.Dataset) -> np.ndarray:
    """(curve, ratio) booleans: a flagged run contributes to the point (``flagged`` of
    :func:`assemble`; all false for a dataset made without the marks)."""
    if "flagged" not in yc:
        return np.zeros((yc.sizes["curve"], yc.sizes["ratio"]), dtype=bool)
    return np.asarray(yc["flagged"].transpose("curve", "ratio").values, dtype=bool)


def curve_flagged(yc: xr.Dataset, curve: str) -> bool:
    """True if a flagged run contributes to any point of ``curve``."""
    c = list(np.asarray(yc["curve"].values).astype(str)).index(str(curve))
    return bool(point_flags(yc)[c].any())


# --------------------------------------------------------------------------------------
# points of one curve
# --------------------------------------------------------------------------------------


@dataclass
class CurvePoints:
    """The measured points of one yield curve, in the units chosen (default stress / P*).

    Points with no run are dropped; arrays are ordered by ratio, largest first (isotropic
    convergence first), which is the order along the curve."""

    curve: str
    ratio: np.ndarray
    sigma_c: np.ndarray
    sigma_v: np.ndarray
    sigma_c_std: np.ndarray
    sigma_v_std: np.ndarray
    e_c: np.ndarray
    e_v: np.ndarray
    n_runs: np.ndarray
    raw_c: np.ndarray = field(repr=False)  # (ratio, run)
    raw_v: np.ndarray = field(repr=False)
    scale: float = 1.0
    flagged: Optional[np.ndarray] = None   # a flagged run contributes (floedem.runs.flags)


def curve_points(yc: xr.Dataset, curve: str, normalise: bool = True) -> CurvePoints:
    """The points of ``curve`` in ``yc``; stresses divided by P* when ``normalise``."""
    c = yc.sel(curve=curve)
    scale = float(yc.attrs["pstar"]) if normalise else 1.0
    keep = np.asarray(c["n_runs"].values) > 0
    order = np.argsort(-c["ratio"].values[keep], kind="stable")

    def get(name):
        return np.asarray(c[name].values, dtype=float)[keep][order]

    runs = np.asarray(c["seed"].values) >= 0
    labels = list(np.asarray(yc["curve"].values).astype(str))
    flagged = point_flags(yc)[labels.index(str(curve))][keep][order]

    def raw(name):
        return np.asarray(c[name].values, dtype=float)[keep][order][:, runs] / scale

    return CurvePoints(curve=curve, ratio=get("ratio"),
                       sigma_c=get("sigma_c") / scale, sigma_v=get("sigma_v") / scale,
                       sigma_c_std=get("sigma_c_std") / scale,
                       sigma_v_std=get("sigma_v_std") / scale,
                       e_c=get("e_c"), e_v=get("e_v"), n_runs=get("n_runs").astype(int),
                       raw_c=raw("sigma_c_raw"), raw_v=raw("sigma_v_raw"), scale=scale,
                       flagged=flagged)


def mirrored(s_c, s_v, ratio=None):
    """The whole curve: the points and their mirrors about sigma1 = sigma2, in order along
    the curve (mirrors of the most divergent point first). Ratios equal to 1 (isotropic
    convergence) are not duplicated. Returns ``(s1, s2, index_of_points)``."""
    s_c, s_v = np.asarray(s_c, float), np.asarray(s_v, float)
    if ratio is None:
        ratio = np.zeros_like(s_c)
    ratio = np.asarray(ratio, float)
    order = np.argsort(-ratio, kind="stable")
    s_c, s_v, ratio = s_c[order], s_v[order], ratio[order]
    mirror = ~np.isclose(ratio, 1.0)
    m_idx = np.nonzero(mirror)[0][::-1]
    s1 = np.concatenate([s_v[m_idx], s_c])
    s2 = np.concatenate([s_c[m_idx], s_v])
    idx = np.empty(order.size, dtype=int)
    idx[order] = m_idx.size + np.arange(order.size)
    return s1, s2, idx


def isotropic_strength(s_c, s_v, ratio) -> float:
    """P from the measured curve: p = (sigma_c + sigma_v)/2 of the isotropic point
    (ratio 1); without one, the largest p of the points."""
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    iso = np.isclose(ratio, 1.0) & np.isfinite(s_c) & np.isfinite(s_v)
    p = 0.5 * (s_c + s_v)
    return float(np.mean(p[iso])) if np.any(iso) else float(np.nanmax(p))
