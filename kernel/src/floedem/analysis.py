"""Yield curves from the experiments, and the tests of the paper's claims (SPEC 5, 8, 9).

Every function here is pure (numpy / xarray in, numbers out) and works from the stored
results alone: one experiment is one netCDF file with per-interval averaged stress tensors
(``stress``, ``stress_normal``, ``stress_tangential`` on dims ``interval, i, j``); one set is
one yield-curve file ``results/yield_curves/<set>.nc`` made by :func:`assemble`.

Conventions
-----------
- Compression and convergence are positive (SPEC 1). Yield-curve files keep stresses in
  N m-1 with P* as an attribute; tables and figures divide by P* (the paper's "P*/m^2").
- Principal stresses come from the symmetric part of the averaged tensor (the tangential
  part is not symmetric). They are named by role (SPEC 5): ``sigma_c`` acts along the axis of
  the constant strain rate e_c, ``sigma_v`` along the axis of the variable rate e_v.
  ``orientation`` "x" puts e_c on x, "y" on y.
- The deviatoric principal stress is ``sigma_dev = (sigma_c - sigma_v) / 2``; its normal and
  tangential parts project the symmetric part of each partial tensor on the principal axes of
  the total tensor, so ``sigma_dev_normal + sigma_dev_tangential == sigma_dev`` exactly.
- Yield-curve point of one experiment (SPEC 8, a choice): by default the tensor averaged over
  the interval averages after the first (a start-up transient); with ``at_time`` the one
  interval that ends at that time (divergence). The last interval alone is kept beside it.

Documented measurement choices
------------------------------
- Hibler ellipse fit (:func:`fit_hibler_ellipse`): **geometric** residual, the signed
  orthogonal distance from each point to the ellipse in the (sigma1, sigma2) plane,
  minimised over P and e by Levenberg-Marquardt, started from the linear (algebraic) fit.
  Fitting the mirrored curve equals fitting the points with |sigma1 - sigma2| because the
  ellipse is symmetric about sigma1 = sigma2. The uncertainty of e is a bootstrap over runs
  (:func:`analyse_curve`); a linearised estimate from the residuals is also returned.
- Rothrock-type curves (Zhang & Rothrock 2005) are compared by the rms **orthogonal
  distance** in the (sigma1, sigma2) plane from each measured point to the curve (both
  branches, drawn densely), P taken from the measured isotropic point (no fitted
  parameter) and, on equal terms with the ellipse, with P fitted by least squares on the
  same distance (:func:`fit_zr_size`, one parameter). This is the same measure as the
  ellipse ``fit_rms``; Akaike's criterion (:func:`aic`) weighs each misfit against its
  number of fitted parameters.
- Normal flow rule (:func:`normality_angles`): the outward normal of the measured curve is
  estimated from **neighbouring points**: the mirrored curve is ordered by strain-rate ratio,
  parametrised by chord length, and differentiated with the second-order three-point
  formula for uneven spacing (one-sided at the two ends). Its truncation error is
  measured, not assumed: :func:`analyse_curve` applies the same estimate to the fitted
  ellipse sampled where the flow rule holds exactly at the measured ratios
  (``normality_floor``; about 3 degrees at e = 2 for the paper's ratios 1 ... -1, largest
  at the uneven steps and the ends). ``method="ellipse"`` uses the normal of the fitted
  ellipse at the closest point instead (exact for an ellipse, biased for other shapes).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from .flags import Advice, check as check_flags, flagged_runs, is_flagged
from .io import write_csv_atomic

# --------------------------------------------------------------------------------------
# principal stresses
# --------------------------------------------------------------------------------------


def symmetric_part(tensor) -> np.ndarray:
    """(T + T^T) / 2 of a stack of 2x2 tensors (..., 2, 2)."""
    t = np.asarray(tensor, dtype=float)
    return 0.5 * (t + np.swapaxes(t, -1, -2))


def principal_stresses(tensor):
    """Principal stresses of the symmetric part of 2x2 tensors (..., 2, 2).

    Returns ``(s1, s2, theta)``: s1 >= s2, and theta in degrees, in (-90, 90], the angle of
    s1's direction from the x axis (counter-clockwise positive).
    """
    s = symmetric_part(tensor)
    sxx, syy, sxy = s[..., 0, 0], s[..., 1, 1], s[..., 0, 1]
    mean = 0.5 * (sxx + syy)
    half = 0.5 * (sxx - syy)
    radius = np.hypot(half, sxy)
    theta = 0.5 * np.degrees(np.arctan2(sxy, half))
    return mean + radius, mean - radius, theta


def principal_axes(tensor):
    """Principal stresses named by the coordinate axis nearer to their direction.

    Returns ``(sigma_x, sigma_y, angle)``: the principal stress whose direction is closer to
    x, the one closer to y, and the rotation of the principal axes from the x/y axes in
    degrees, in [-45, 45] (counter-clockwise positive).
    """
    s1, s2, theta = principal_stresses(tensor)
    major_on_x = np.abs(theta) <= 45.0
    sigma_x = np.where(major_on_x, s1, s2)
    sigma_y = np.where(major_on_x, s2, s1)
    angle = np.where(major_on_x, theta, theta - 90.0 * np.sign(theta))
    return sigma_x, sigma_y, angle


def project_on_axes(tensor, angle):
    """Normal stresses d^T S d of the symmetric part S on the axes rotated by ``angle``
    (degrees) from x/y: d_x = (cos a, sin a), d_y = (-sin a, cos a)."""
    s = symmetric_part(tensor)
    a = np.radians(np.asarray(angle, dtype=float))
    c, sn = np.cos(a), np.sin(a)
    sxx, syy, sxy = s[..., 0, 0], s[..., 1, 1], s[..., 0, 1]
    on_x = c * c * sxx + 2 * c * sn * sxy + sn * sn * syy
    on_y = sn * sn * sxx - 2 * c * sn * sxy + c * c * syy
    return on_x, on_y


def _check_orientation(orientation) -> str:
    o = str(orientation)
    if o not in ("x", "y"):
        raise ValueError(f"orientation must be 'x' or 'y', got {orientation!r}")
    return o


def role_stresses(stress, orientation, stress_normal=None, stress_tangential=None) -> dict:
    """Principal stresses by role (SPEC 5) of tensors (..., 2, 2).

    Returns a dict of arrays: ``sigma_c``, ``sigma_v``, ``angle`` (degrees, principal axes
    from x/y) and ``sigma_dev`` = (sigma_c - sigma_v)/2; with the partial tensors also
    ``sigma_c_normal``, ``sigma_v_normal``, ``sigma_dev_normal`` and the same for
    ``tangential``, on the principal axes of the total tensor (so the parts add up).
    """
    o = _check_orientation(orientation)
    sigma_x, sigma_y, angle = principal_axes(stress)
    out = {"angle": angle}

    def by_role(on_x, on_y):
        return (on_x, on_y) if o == "x" else (on_y, on_x)

    out["sigma_c"], out["sigma_v"] = by_role(sigma_x, sigma_y)
    out["sigma_dev"] = 0.5 * (out["sigma_c"] - out["sigma_v"])
    for name, part in (("normal", stress_normal), ("tangential", stress_tangential)):
        if part is None:
            continue
        c, v = by_role(*project_on_axes(part, angle))
        out[f"sigma_c_{name}"], out[f"sigma_v_{name}"] = c, v
        out[f"sigma_dev_{name}"] = 0.5 * (c - v)
    return out


def experiment_principal(ds: xr.Dataset) -> xr.Dataset:
    """Per-interval principal stresses by role of one experiment (dims ``interval``)."""
    r = role_stresses(_tensor(ds, "stress"), ds.attrs["orientation"],
                      _tensor(ds, "stress_normal"), _tensor(ds, "stress_tangential"))
    out = xr.Dataset({k: (("interval",), np.asarray(v)) for k, v in r.items()},
                     coords={"time": ("interval", ds["time"].values)})
    for k in out.data_vars:
        out[k].attrs.update(_point_meta(k))
    return out


def _tensor(ds: xr.Dataset, name: str) -> np.ndarray:
    return ds[name].transpose(..., "i", "j").values


# --------------------------------------------------------------------------------------
# the yield-curve point of one experiment
# --------------------------------------------------------------------------------------


class NoIntervalError(ValueError):
    """No averaging interval of the experiment ends at the requested time."""


def interval_at(ds: xr.Dataset, at_time: float, time_tolerance: Optional[float] = None) -> int:
    """Index of the interval that ends at ``at_time`` (within ``time_tolerance``; default a
    quarter of the averaging interval)."""
    t = np.asarray(ds["time"].values, dtype=float)
    if time_tolerance is None:
        if "interval" in ds.attrs:
            time_tolerance = 0.25 * float(ds.attrs["interval"])
        elif t.size > 1:
            time_tolerance = 0.25 * float(np.min(np.diff(t)))
        else:
            time_tolerance = 1e-9 * max(abs(at_time), 1.0)
    k = int(np.argmin(np.abs(t - at_time)))
    if abs(t[k] - at_time) > time_tolerance:
        raise NoIntervalError(f"no interval ends at t = {at_time:g} s within {time_tolerance:g} s "
                              f"(nearest ends at {t[k]:g} s)")
    return k


def yield_point(ds: xr.Dataset, at_time: Optional[float] = None,
                time_tolerance: Optional[float] = None) -> dict:
    """The yield-curve point of one experiment (SPEC 8).

    Default: the tensors averaged over the interval averages after the first (all of them if
    there is only one), principal stresses from that averaged tensor (SPEC 5). With
    ``at_time``: the interval that ends at that time (see :func:`interval_at`).

    Returns scalars: ``sigma_c, sigma_v, angle, sigma_dev`` and their ``_normal`` /
    ``_tangential`` parts, ``failing_fraction, coordination`` (means over the same
    intervals), ``sigma_c_last, sigma_v_last, sigma_dev_last`` (the last interval alone),
    ``t_start, t_end`` (window) and ``n_intervals``.
    """
    n = ds.sizes["interval"]
    t = ds["time"].values
    if at_time is None:
        sel = np.arange(1, n) if n > 1 else np.arange(n)
    else:
        sel = np.array([interval_at(ds, at_time, time_tolerance)])
    mean = {name: _tensor(ds, name)[sel].mean(axis=0)
            for name in ("stress", "stress_normal", "stress_tangential")}
    out = {k: float(v) for k, v in role_stresses(mean["stress"], ds.attrs["orientation"],
                                                 mean["stress_normal"],
                                                 mean["stress_tangential"]).items()}
    last = role_stresses(_tensor(ds, "stress")[-1], ds.attrs["orientation"])
    out["sigma_c_last"] = float(last["sigma_c"])
    out["sigma_v_last"] = float(last["sigma_v"])
    out["sigma_dev_last"] = float(last["sigma_dev"])
    for name in ("failing_fraction", "coordination"):
        out[name] = float(ds[name].values[sel].mean()) if name in ds else math.nan
    # the window starts where the interval before the first selected one ends
    dt_int = float(ds.attrs.get("interval", t[0]))
    out["t_start"] = float(t[sel[0]] - dt_int)
    out["t_end"] = float(t[sel[-1]])
    out["n_intervals"] = int(sel.size)
    return out


# --------------------------------------------------------------------------------------
# assembly of the yield curves of one set
# --------------------------------------------------------------------------------------

CURVE_KEYS = ("mu", "kv", "time", "size")
_CURVE_KEY_LONG = {
    "mu": "friction coefficient mu",
    "kv": "viscous coefficient kv (N s m-1)",
    "time": "end time of the averaging interval (s)",
    "size": "control-area size (normal or doubled)",
}
_SIZE_ORDER = {"normal": 0, "doubled": 1}

# name -> (units, long_name); units "stress" become N m-1
_POINT_META = {
    "sigma_c": ("N m-1", "principal stress on the constant-strain-rate axis"),
    "sigma_v": ("N m-1", "principal stress on the variable-strain-rate axis"),
    "sigma_dev": ("N m-1", "deviatoric principal stress (sigma_c - sigma_v)/2"),
    "sigma_c_normal": ("N m-1", "normal-force part of sigma_c"),
    "sigma_v_normal": ("N m-1", "normal-force part of sigma_v"),
    "sigma_dev_normal": ("N m-1", "normal-force part of the deviatoric principal stress"),
    "sigma_c_tangential": ("N m-1", "tangential-force part of sigma_c"),
    "sigma_v_tangential": ("N m-1", "tangential-force part of sigma_v"),
    "sigma_dev_tangential": ("N m-1", "tangential-force part of the deviatoric principal stress"),
    "angle": ("degree", "rotation of the principal stress axes from the x/y axes"),
    "failing_fraction": ("1", "fraction of contacts at the plastic limit P*"),
    "coordination": ("1", "coordination number 2 contacts / N"),
    "sigma_c_last": ("N m-1", "sigma_c of the last averaging interval alone"),
    "sigma_v_last": ("N m-1", "sigma_v of the last averaging interval alone"),
    "sigma_dev_last": ("N m-1", "deviatoric principal stress of the last interval alone"),
    "e_c": ("s-1", "constant principal strain rate (convergence positive)"),
    "e_v": ("s-1", "variable principal strain rate (convergence positive)"),
}


def _point_meta(name: str) -> dict:
    units, long_name = _POINT_META[name]
    return {"units": units, "long_name": long_name}


def _as_dataset(d) -> xr.Dataset:
    if isinstance(d, xr.Dataset):
        return d
    with xr.open_dataset(d) as ds:
        return ds.load()


def _ratio(attrs: dict) -> float:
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


def _nanstat(a: np.ndarray, fn: str, axis: int = -1, ddof: int = 0) -> np.ndarray:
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
    """Yield curves of one set (SPEC 8), for ``results/yield_curves/<set>.nc``.

    ``datasets``: experiment datasets (or paths to their netCDF files). ``curve_key``: what
    makes one curve: "mu" (friction set), "kv" (damping set), "size" (size check: normal and
    doubled samples) or "time" (divergence: one curve per entry of ``times``, each from the
    interval that ends at that time, see :func:`interval_at`; experiments that do not reach a
    time are left out of that curve). For "time" and "size" the experiments of other sets
    are kept only where their (mu, kv) match those of ``set_name`` (so the whole damping set
    may be passed with the divergence runs).

    A run is one (sample seed, orientation) within a curve. Means, spreads and ranges are
    over the runs of a (curve, ratio), sigma_c with sigma_c and sigma_v with sigma_v; std
    uses ddof = 1 (NaN for a single run). Raw per-run values are kept as ``<name>_raw``
    (NaN where a run is absent).

    Flagged experiments (:mod:`floedem.flags`: time step past its limit) are refused, in one
    :class:`~floedem.flags.FlaggedRunsError` that lists them and names the fix (``advice``:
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
        ratio = _ratio(a)
        run_key = (int(a["seed"]), _check_orientation(a["orientation"]))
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

    raw = {name: np.full(shape, np.nan) for name in _POINT_META}
    seed = np.full((len(values), n_run), -1, dtype=np.int64)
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
        for name in _POINT_META:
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
        "run": ("run", np.arange(n_run),
                {"units": "1", "long_name": "run (sample seed x orientation) within a curve"}),
        "curve_value": ("curve", np.array(values, dtype=object if curve_key == "size" else float),
                        {"units": {"mu": "1", "kv": "N s m-1", "time": "s", "size": "1"}[curve_key],
                         "long_name": _CURVE_KEY_LONG[curve_key]}),
    })

    def put(name, dims, data, units, long_name):
        attrs = {"units": units, "long_name": long_name}
        if np.issubdtype(np.asarray(data).dtype, np.floating):
            attrs["missing"] = "allowed"
        out[name] = xr.Variable(dims, data, attrs)

    n_runs = np.sum(np.isfinite(raw["sigma_c"]), axis=-1)
    for name in _POINT_META:
        units, long_name = _POINT_META[name]
        put(name, dims2, _nanstat(raw[name], "mean"), units, f"{long_name}, mean over runs")
        put(f"{name}_raw", dims3, raw[name], units, f"{long_name}, per run")
    for name in ("sigma_c", "sigma_v", "sigma_dev", "sigma_dev_normal", "sigma_dev_tangential",
                 "failing_fraction", "coordination", "angle"):
        units, long_name = _POINT_META[name]
        put(f"{name}_std", dims2, _nanstat(raw[name], "std", ddof=1), units,
            f"{long_name}, standard deviation over runs (ddof=1)")
    for name in ("sigma_c", "sigma_v"):
        units, long_name = _POINT_META[name]
        put(f"{name}_min", dims2, _nanstat(raw[name], "min"), units,
            f"{long_name}, minimum over runs")
        put(f"{name}_max", dims2, _nanstat(raw[name], "max"), units,
            f"{long_name}, maximum over runs")
        put(f"{name}_minus_last", dims2, _nanstat(raw[name] - raw[f"{name}_last"], "mean"), units,
            f"{long_name}: yield point minus the last interval alone, mean over runs")
    put("n_runs", dims2, n_runs.astype(np.int64), "1", "number of runs averaged")
    put("flagged_raw", dims3, flagged, "1", "the run is flagged: its time step is past its limit "
        "(chatter_flagged or above_stable_limit, floedem.flags)")
    put("flagged", dims2, flagged.any(axis=-1), "1", "a run averaged into the point is flagged: "
        "its time step is past its limit (chatter_flagged or above_stable_limit, floedem.flags)")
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
    from . import __version__
    out.attrs["floedem_version"] = __version__
    return out


def load_yield_curve(path) -> xr.Dataset:
    """Load a yield-curve file made by :func:`assemble` into memory (the file is closed)."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        ds = ds.load()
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
    flagged: Optional[np.ndarray] = None   # a flagged run contributes (floedem.flags)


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


# --------------------------------------------------------------------------------------
# Hibler's ellipse
# --------------------------------------------------------------------------------------


def hibler_ellipse_point(P, e, ratio):
    """The point (sigma_c, sigma_v) of Hibler's ellipse
    (s1 + s2 - P)^2 + e^2 (s1 - s2)^2 = P^2 where the outward normal is parallel to the
    strain-rate vector (1, ratio), i.e. where the normal flow rule puts strain-rate ratio
    ``ratio``."""
    r = np.asarray(ratio, dtype=float)
    k = 2.0 * P / np.sqrt((1 + r) ** 2 + (1 - r) ** 2 / e ** 2)
    u = P + 0.5 * k * (1 + r)       # s1 + s2
    d = 0.5 * k * (1 - r) / e ** 2  # s1 - s2
    return 0.5 * (u + d), 0.5 * (u - d)


def ellipse_curve(P, e, n: int = 721):
    """Points (s1, s2) around the whole ellipse, for drawing."""
    t = np.linspace(0.0, 2 * np.pi, n)
    x = P / math.sqrt(2) * (1 + np.cos(t))          # along the diagonal
    y = P / (math.sqrt(2) * e) * np.sin(t)           # across it
    return (x + y) / math.sqrt(2), (x - y) / math.sqrt(2)


def _closest_axis_aligned(y0, y1, e0, e1):
    """Closest point (x0, x1) of the ellipse (x0/e0)^2 + (x1/e1)^2 = 1 (e0 >= e1) to points
    (y0, y1) in the first quadrant (D. Eberly, "Distance from a point to an ellipse")."""
    x0 = np.empty_like(y0)
    x1 = np.empty_like(y1)
    a = (y1 > 0) & (y0 > 0)
    b = (y1 > 0) & (y0 <= 0)
    c = y1 <= 0
    if np.any(a):
        z0, z1 = y0[a] / e0, y1[a] / e1
        g = z0 ** 2 + z1 ** 2 - 1
        r0 = (e0 / e1) ** 2
        n0 = r0 * z0
        # G(s) = (n0/(s+r0))^2 + (z1/(s+1))^2 - 1 is convex and decreasing for s > -1, and
        # G(z1 - 1) >= 0: Newton from there climbs to the root without overshooting
        # (Eberly bisects the same bracket, slower)
        s = z1 - 1.0
        hi = np.where(g < 0, 0.0, np.hypot(n0, z1) - 1.0)
        for _ in range(100):
            a0, a1 = n0 / (s + r0), z1 / (s + 1)
            G = a0 ** 2 + a1 ** 2 - 1
            dG = -2 * (a0 ** 2 / (s + r0) + a1 ** 2 / (s + 1))
            step = np.where(G > 0, -G / dG, 0.0)
            s = np.minimum(s + step, hi)
            if np.all(step <= 1e-15 * np.maximum(np.abs(s), 1.0)):
                break
        x0[a] = r0 * y0[a] / (s + r0)
        x1[a] = y1[a] / (s + 1)
    if np.any(b):
        x0[b] = 0.0
        x1[b] = e1
    if np.any(c):
        numer, denom = e0 * y0[c], e0 ** 2 - e1 ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            xde = np.where(numer < denom, numer / np.where(denom > 0, denom, 1.0), 1.0)
        x0[c] = e0 * xde
        x1[c] = e1 * np.sqrt(np.clip(1 - xde ** 2, 0.0, None))
    return x0, x1


def ellipse_closest(s1, s2, P, e):
    """Closest points of Hibler's ellipse to (s1, s2) and the signed orthogonal distance
    (positive outside). Returns ``(c1, c2, distance)``."""
    s1, s2 = np.atleast_1d(np.asarray(s1, float)), np.atleast_1d(np.asarray(s2, float))
    rt2 = math.sqrt(2.0)
    X = (s1 + s2) / rt2 - P / rt2            # along the diagonal, from the centre
    Y = (s1 - s2) / rt2                      # across the diagonal
    A, B = P / rt2, P / (rt2 * e)            # semi-axes
    if A >= B:
        cx, cy = _closest_axis_aligned(np.abs(X), np.abs(Y), A, B)
    else:
        cy, cx = _closest_axis_aligned(np.abs(Y), np.abs(X), B, A)
    cx, cy = np.copysign(cx, X), np.copysign(cy, Y)
    inside = (X / A) ** 2 + (Y / B) ** 2 < 1
    dist = np.hypot(X - cx, Y - cy) * np.where(inside, -1.0, 1.0)
    c1 = ((cx + A) + cy) / rt2
    c2 = ((cx + A) - cy) / rt2
    return c1, c2, dist


def ellipse_normal(s1, s2, P, e):
    """Unit outward normal of Hibler's ellipse at its point closest to (s1, s2)."""
    c1, c2, _ = ellipse_closest(s1, s2, P, e)
    u, d = c1 + c2 - P, c1 - c2
    g1, g2 = u + e ** 2 * d, u - e ** 2 * d   # gradient of the ellipse function / 2
    norm = np.hypot(g1, g2)
    return g1 / norm, g2 / norm


@dataclass(frozen=True)
class EllipseFit:
    """Least-squares Hibler ellipse. ``residuals`` are signed orthogonal distances (positive
    outside), in the units of the points; ``rms`` their root mean square; ``cov_unit`` the
    covariance of (P, e) per unit residual variance, (J^T J)^-1 at the solution, so
    ``sigma**2 * cov_unit`` is the linearised covariance for points with noise ``sigma``."""

    P: float
    e: float
    rms: float
    residuals: np.ndarray
    n_points: int
    cov_unit: np.ndarray
    converged: bool
    iterations: int

    @property
    def P_std(self) -> float:
        """Linearised standard error of P from the residual scatter."""
        return self._std(0)

    @property
    def e_std(self) -> float:
        """Linearised standard error of e from the residual scatter."""
        return self._std(1)

    def _std(self, k: int) -> float:
        dof = self.n_points - 2
        if dof <= 0:
            return math.nan
        s2 = float(np.sum(self.residuals ** 2)) / dof
        return math.sqrt(s2 * self.cov_unit[k, k])


def _algebraic_start(s1, s2):
    """Linear least squares of the expanded ellipse u^2 = 2P u - e^2 w (u = s1 + s2,
    w = (s1 - s2)^2): a starting point for the geometric fit."""
    u, w = s1 + s2, (s1 - s2) ** 2
    (a, b), *_ = np.linalg.lstsq(np.column_stack([u, -w]), u ** 2, rcond=None)
    P = a / 2 if a > 0 else max(float(np.max(u)) / 2, 1e-12)
    e = math.sqrt(b) if b > 0 else 1.0
    return P, e


def fit_hibler_ellipse(s1, s2, max_iter: int = 200) -> EllipseFit:
    """Fit (s1 + s2 - P)^2 + e^2 (s1 - s2)^2 = P^2 to points (compression positive).

    Geometric least squares: the sum of squared orthogonal distances, over log P and log e
    (positive by construction) by Levenberg-Marquardt, started from the algebraic fit. The
    derivative of a signed distance d is dF/dtheta / |grad F| at the closest point, F the
    ellipse function. NaN points are dropped; needs at least two points.

    Give each measured point once: the mirrored curve has the same least-squares solution
    (the ellipse is symmetric about s1 = s2, so a mirror lies as far from it as its point)
    but would count every point twice in the residual-based standard errors."""
    s1, s2 = np.asarray(s1, float).ravel(), np.asarray(s2, float).ravel()
    ok = np.isfinite(s1) & np.isfinite(s2)
    s1, s2 = s1[ok], s2[ok]
    if s1.size < 2:
        raise ValueError(f"fit_hibler_ellipse needs at least 2 points, got {s1.size}")
    P0, e0 = _algebraic_start(s1, s2)

    def res(th):
        return ellipse_closest(s1, s2, math.exp(th[0]), math.exp(th[1]))[2]

    def jac(th):
        P, e = math.exp(th[0]), math.exp(th[1])
        c1, c2, _ = ellipse_closest(s1, s2, P, e)
        u, d = c1 + c2, c1 - c2
        grad = 2 * np.hypot((u - P) + e ** 2 * d, (u - P) - e ** 2 * d)
        # dF/dP = -2u, dF/de = 2 e d^2; times P, e for the log parameters
        return np.column_stack([-2 * u * P / grad, 2 * e * d ** 2 * e / grad])

    th = np.log([P0, e0])
    r = res(th)
    cost = float(r @ r)
    lam, converged, it = 1e-3, False, 0
    for it in range(1, max_iter + 1):
        J = jac(th)
        A, g = J.T @ J, J.T @ r
        while True:
            step = np.linalg.solve(A + lam * (np.diag(np.diag(A)) + 1e-12 * np.eye(2)), -g)
            new = th + step
            rn = res(new)
            cn = float(rn @ rn)
            if cn <= cost or lam > 1e12:
                break
            lam *= 4.0
        if cn > cost:
            converged = True  # no descent direction left: at the minimum to rounding
            break
        small = (cost - cn) <= 1e-15 * max(cost, 1e-300) or np.max(np.abs(step)) < 1e-12
        th, r, cost = new, rn, cn
        lam = max(lam / 3.0, 1e-12)
        if small:
            converged = True
            break
    P, e = math.exp(th[0]), math.exp(th[1])
    J = jac(th)
    # from log parameters to (P, e)
    D = np.diag([P, e])
    with np.errstate(all="ignore"):
        try:
            cov_log = np.linalg.inv(J.T @ J)
        except np.linalg.LinAlgError:
            cov_log = np.full((2, 2), np.nan)
    return EllipseFit(P=P, e=e, rms=float(np.sqrt(np.mean(r ** 2))), residuals=r,
                      n_points=int(s1.size), cov_unit=D @ cov_log @ D,
                      converged=converged, iterations=it)


# --------------------------------------------------------------------------------------
# Rothrock-type curves (Zhang & Rothrock 2005)
# --------------------------------------------------------------------------------------

ZR_KINDS = ("teardrop", "lens", "ellipse")


def zr_q(p, P, kind: str, e: Optional[float] = None):
    """q(p) of the comparison curves, p = (s1 + s2)/2, q = |s1 - s2|/2, for 0 <= p <= P
    (p is clipped to that range): teardrop p sqrt(1 - p/P), lens p (1 - p/P), ellipse
    (P/e) sqrt((p/P)(1 - p/P))."""
    x = np.clip(np.asarray(p, float) / P, 0.0, 1.0)
    if kind == "teardrop":
        return P * x * np.sqrt(1 - x)
    if kind == "lens":
        return P * x * (1 - x)
    if kind == "ellipse":
        if e is None:
            raise ValueError("the ellipse needs its aspect ratio e")
        return (P / e) * np.sqrt(x * (1 - x))
    raise ValueError(f"kind must be one of {ZR_KINDS}, got {kind!r}")


def zr_curve(P, kind: str, e: Optional[float] = None, n: int = 2001):
    """The whole closed curve (s1, s2), origin -> (P, P) -> origin, for drawing and for the
    distance measure (nodes dense near both tips)."""
    p = 0.5 * P * (1 - np.cos(np.linspace(0.0, np.pi, n)))
    q = zr_q(p, P, kind, e)
    s1 = np.concatenate([p - q, (p + q)[::-1][1:]])
    s2 = np.concatenate([p + q, (p - q)[::-1][1:]])
    return s1, s2


def polyline_distance(s1, s2, c1, c2):
    """Distance from each point (s1, s2) to the polyline through (c1, c2)."""
    px = np.atleast_1d(np.asarray(s1, float))[:, None]
    py = np.atleast_1d(np.asarray(s2, float))[:, None]
    ax, ay, bx, by = c1[:-1], c2[:-1], c1[1:], c2[1:]
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.where(L2 > 0, ((px - ax) * dx + (py - ay) * dy) / L2, 0.0), 0.0, 1.0)
    return np.min(np.hypot(px - (ax + t * dx), py - (ay + t * dy)), axis=1)


def isotropic_strength(s_c, s_v, ratio) -> float:
    """P from the measured curve: p = (sigma_c + sigma_v)/2 of the isotropic point
    (ratio 1); without one, the largest p of the points."""
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    iso = np.isclose(ratio, 1.0) & np.isfinite(s_c) & np.isfinite(s_v)
    p = 0.5 * (s_c + s_v)
    return float(np.mean(p[iso])) if np.any(iso) else float(np.nanmax(p))


def zr_misfit(s_c, s_v, P, kind: str, e: Optional[float] = None) -> float:
    """Rms orthogonal distance in the (sigma1, sigma2) plane from the points to a
    comparison curve (same units as the points)."""
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    c1, c2 = zr_curve(P, kind, e)
    d = polyline_distance(np.asarray(s_c)[ok], np.asarray(s_v)[ok], c1, c2)
    return float(np.sqrt(np.mean(d ** 2))) if d.size else math.nan


def zr_signed_distance(s_c, s_v, P, kind: str, e: Optional[float] = None) -> np.ndarray:
    """Orthogonal distance from each point to a comparison curve (:func:`zr_misfit`'s
    measure), negative inside the curve."""
    s_c, s_v = np.atleast_1d(np.asarray(s_c, float)), np.atleast_1d(np.asarray(s_v, float))
    c1, c2 = zr_curve(P, kind, e)
    d = polyline_distance(s_c, s_v, c1, c2)
    p, q = 0.5 * (s_c + s_v), 0.5 * np.abs(s_c - s_v)
    inside = (p > 0) & (p < P) & (q < zr_q(p, P, kind, e))
    return np.where(inside, -d, d)


@dataclass(frozen=True)
class ZRFit:
    """A Rothrock-type curve with its size P fitted by least squares on the orthogonal
    distance (:func:`fit_zr_size`); ``n_params`` = 1 (P), the shape being fixed."""

    kind: str
    P: float
    rms: float
    n_points: int
    converged: bool
    n_params: int = 1


def fit_zr_size(s_c, s_v, kind: str, P0: Optional[float] = None) -> ZRFit:
    """Fit the size P of the teardrop or the lens to points (compression positive): least
    squares on the signed orthogonal distance of :func:`zr_signed_distance` over log P
    (``scipy.optimize.least_squares``), started from ``P0`` (default the largest
    (s_c + s_v)/2 of the points). Either branch may hold a point, so give the points once
    (as for :func:`fit_hibler_ellipse`). NaN points are dropped; needs one point."""
    from scipy.optimize import least_squares

    if kind not in ("teardrop", "lens"):
        raise ValueError(f"fit_zr_size fits the teardrop or the lens, got {kind!r}")
    s_c, s_v = np.asarray(s_c, float).ravel(), np.asarray(s_v, float).ravel()
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    s_c, s_v = s_c[ok], s_v[ok]
    if s_c.size < 1:
        raise ValueError("fit_zr_size needs at least 1 point, got 0")
    if P0 is None:
        P0 = float(np.max(0.5 * (s_c + s_v)))
    if not P0 > 0:
        raise ValueError(f"fit_zr_size: the starting size P0 must be positive, got {P0}")
    sol = least_squares(lambda th: zr_signed_distance(s_c, s_v, math.exp(th[0]), kind),
                        [math.log(P0)], xtol=1e-12, ftol=1e-12, gtol=1e-12)
    r = sol.fun
    return ZRFit(kind=kind, P=math.exp(float(sol.x[0])), rms=float(np.sqrt(np.mean(r ** 2))),
                 n_points=int(s_c.size), converged=bool(sol.success))


def aic(rms: float, n_points: int, n_params: int, floor: float = 1e-12) -> float:
    """Akaike's information criterion of a least-squares curve fit with Gaussian residuals:
    n ln(rms^2) + 2 (k + 1), k the fitted curve parameters and 1 for the residual variance
    (the constant n (1 + ln 2 pi) dropped). ``rms`` is floored at ``floor`` so that an exact
    fit stays finite. Only differences between models fitted to the same points matter."""
    if n_points < 1 or not math.isfinite(rms):
        return math.nan
    return n_points * math.log(max(rms, floor) ** 2) + 2 * (n_params + 1)


# --------------------------------------------------------------------------------------
# the normal flow rule
# --------------------------------------------------------------------------------------


def outward_normals(s_c, s_v, ratio):
    """Outward unit normals of the measured curve at each point (sigma_c, sigma_v), from
    neighbouring points: the mirrored curve (see :func:`mirrored`) is parametrised by chord
    length and differentiated with the second-order three-point formula for uneven spacing
    (``numpy.gradient``, one-sided at the ends). Outward is fixed by the turning sense of
    the closed polygon. Needs three points on the mirrored curve; NaN points give NaN."""
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    n_c, n_v = np.full(s_c.shape, np.nan), np.full(s_c.shape, np.nan)
    ok = np.isfinite(s_c) & np.isfinite(s_v) & np.isfinite(ratio)
    s1, s2, idx = mirrored(s_c[ok], s_v[ok], ratio[ok])
    if s1.size < 3:
        return n_c, n_v
    seg = np.hypot(np.diff(s1), np.diff(s2))
    seg = np.maximum(seg, 1e-12 * max(float(np.max(seg)), 1e-300))
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t1, t2 = np.gradient(s1, s, edge_order=2), np.gradient(s2, s, edge_order=2)
    area = 0.5 * np.sum(s1 * np.roll(s2, -1) - np.roll(s1, -1) * s2)
    a1, a2 = (-t2, t1) if area < 0 else (t2, -t1)   # right of the tangent when clockwise
    norm = np.hypot(a1, a2)
    n_c[ok], n_v[ok] = (a1 / norm)[idx], (a2 / norm)[idx]
    return n_c, n_v


def normality_angles(s_c, s_v, e_c, e_v, ratio=None, method: str = "neighbours",
                     fit: Optional[EllipseFit] = None):
    """Signed angle in degrees, in (-180, 180], from the outward normal of the yield curve
    at each point (sigma_c, sigma_v) to the strain-rate vector (e_c, e_v) drawn on the same
    axes (counter-clockwise positive in the sigma_c-sigma_v plane); its absolute value is
    the deviation from the normal flow rule.

    ``method``: "neighbours" (default; see :func:`outward_normals`, needs ``ratio`` or the
    rates for the order along the curve) or "ellipse" (normal of the fitted Hibler ellipse
    ``fit`` at the closest point; fitted here if not given)."""
    s_c, s_v, e_c, e_v = np.broadcast_arrays(*(np.asarray(a, float) for a in (s_c, s_v, e_c, e_v)))
    if method == "neighbours":
        if ratio is None:
            ratio = e_v / e_c
        n_c, n_v = outward_normals(s_c, s_v, ratio)
    elif method == "ellipse":
        if fit is None:
            s1, s2, _ = mirrored(s_c, s_v, ratio if ratio is not None else e_v / e_c)
            fit = fit_hibler_ellipse(s1, s2)
        n_c, n_v = ellipse_normal(s_c, s_v, fit.P, fit.e)
    else:
        raise ValueError(f"method must be 'neighbours' or 'ellipse', got {method!r}")
    cross = n_c * e_v - n_v * e_c
    dot = n_c * e_c + n_v * e_v
    return np.degrees(np.arctan2(cross, dot))


# --------------------------------------------------------------------------------------
# the divergent curves
# --------------------------------------------------------------------------------------


def axis_intercepts(s_c, s_v, ratio, origin_tolerance: float = 0.05) -> dict:
    """Where a curve, followed from isotropic convergence towards divergence (ratio
    decreasing), meets the stress axes or the origin.

    ``sigma_c_at_sigma_v_zero``: sigma_c where sigma_v first reaches 0 (linear
    interpolation between neighbouring points; by the mirror symmetry the curve meets the
    sigma1 axis at (x, 0) and the sigma2 axis at (0, x)), with the ratio there;
    ``sigma_v_at_sigma_c_zero`` likewise. Without a crossing, ``extrapolated_*`` continues
    the last segment to sigma_v = 0. The end point, its distance from the origin and its
    stress ratio sigma_v / sigma_c are given. With ``tol`` = ``origin_tolerance`` x P
    (P: :func:`isotropic_strength`), ``crosses_axes`` is true when the curve meets an axis
    farther than ``tol`` from the origin, and ``meets_origin`` when its end point lies
    within ``tol`` of the origin **and** it crosses no axis on the way (a curve that crosses
    an axis far out and comes back to the origin does not end at the origin). A uniaxial
    (arching) end, sigma_v / sigma_c -> 0 with sigma_c finite, ends on the sigma_c axis, not
    at the origin. ``verdict`` says it in words.
    """
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    s_c, s_v, ratio = s_c[ok], s_v[ok], ratio[ok]
    order = np.argsort(-ratio, kind="stable")
    s_c, s_v, ratio = s_c[order], s_v[order], ratio[order]
    P = isotropic_strength(s_c, s_v, ratio)
    out = {"P": P}

    def crossing(f, g):
        for k in range(f.size - 1):
            if f[k] > 0 and f[k + 1] <= 0:
                w = f[k] / (f[k] - f[k + 1])
                return g[k] + w * (g[k + 1] - g[k]), ratio[k] + w * (ratio[k + 1] - ratio[k])
        if f.size and f[0] <= 0:
            return g[0], ratio[0]
        return math.nan, math.nan

    out["sigma_c_at_sigma_v_zero"], out["ratio_at_sigma_v_zero"] = crossing(s_v, s_c)
    out["sigma_v_at_sigma_c_zero"], out["ratio_at_sigma_c_zero"] = crossing(s_c, s_v)
    ext = math.nan
    if math.isnan(out["sigma_c_at_sigma_v_zero"]) and s_c.size >= 2 and s_v[-1] != s_v[-2]:
        # the line through the last two points, continued beyond the last one
        w = -s_v[-1] / (s_v[-1] - s_v[-2])
        if w > 0:
            ext = float(s_c[-1] + w * (s_c[-1] - s_c[-2]))
    out["extrapolated_sigma_c_at_sigma_v_zero"] = ext
    if s_c.size:
        out.update(end_ratio=float(ratio[-1]), end_sigma_c=float(s_c[-1]),
                   end_sigma_v=float(s_v[-1]),
                   end_distance_to_origin=float(np.hypot(s_c[-1], s_v[-1])))
    else:
        out.update(end_ratio=math.nan, end_sigma_c=math.nan, end_sigma_v=math.nan,
                   end_distance_to_origin=math.nan)
    end_stress_ratio = (out["end_sigma_v"] / out["end_sigma_c"]
                        if s_c.size and s_c[-1] != 0 else math.nan)
    x = out["sigma_c_at_sigma_v_zero"]
    y = out["sigma_v_at_sigma_c_zero"]
    tol = origin_tolerance * abs(P)
    far = [(v, out[f"ratio_at_{k}"]) for v, k in ((x, "sigma_v_zero"), (y, "sigma_c_zero"))
           if not math.isnan(v) and abs(v) > tol]
    meets_origin = not far and out["end_distance_to_origin"] <= tol
    out["meets_origin"] = bool(meets_origin)
    if meets_origin:
        verdict = "ends at the origin"
    elif far:
        verdict = f"meets the axes at {far[0][0]:.3g} (ratio {far[0][1]:.3g}), not the origin"
    elif abs(out["end_sigma_v"]) <= tol:
        verdict = (f"ends on the sigma_c axis at {out['end_sigma_c']:.3g} (uniaxial: "
                   f"sigma_v/sigma_c = {end_stress_ratio:.3g}), not the origin")
    else:
        verdict = (f"ends before the axes at ({out['end_sigma_c']:.3g}, {out['end_sigma_v']:.3g})"
                   + (f", extrapolated crossing at {ext:.3g}" if not math.isnan(ext) else ""))
    out["verdict"] = verdict
    out["crosses_axes"] = bool(far)
    out["end_stress_ratio"] = end_stress_ratio
    return out


def divergence_intercepts(yc: xr.Dataset, origin_tolerance: float = 0.05) -> pd.DataFrame:
    """:func:`axis_intercepts` of every curve of ``yc``, stresses in P*/m^2."""
    rows = []
    for curve in yc["curve"].values:
        cp = curve_points(yc, str(curve))
        rows.append({"set": yc.attrs["set"], "curve": str(curve),
                     **axis_intercepts(cp.sigma_c, cp.sigma_v, cp.ratio, origin_tolerance),
                     "flagged": curve_flagged(yc, str(curve))})
    return pd.DataFrame(rows)


def point_vs_last(yc: xr.Dataset) -> pd.DataFrame:
    """How much the yield-curve point differs from the last interval alone (SPEC 8), per
    (curve, ratio), in P*/m^2 and relative to the point; ``flagged``: a flagged run
    contributes to the point."""
    ps = float(yc.attrs["pstar"])
    marks = point_flags(yc)
    rows = []
    for c in range(yc.sizes["curve"]):
        for r in range(yc.sizes["ratio"]):
            x = yc.isel(curve=c, ratio=r)
            if int(x["n_runs"]) == 0:
                continue
            row = {"set": yc.attrs["set"], "curve": str(x["curve"].values),
                   "ratio": float(x["ratio"])}
            for s in ("sigma_c", "sigma_v"):
                point, diff = float(x[s]) / ps, float(x[f"{s}_minus_last"]) / ps
                row.update({s: point, f"{s}_last": float(x[f"{s}_last"]) / ps,
                            f"{s}_minus_last": diff,
                            f"{s}_relative_difference": diff / point if point else math.nan})
            row["flagged"] = bool(marks[c, r])
            rows.append(row)
    return pd.DataFrame(rows)


def write_point_vs_last(yc: xr.Dataset, path) -> Path:
    """CSV of :func:`point_vs_last`."""
    return write_csv_atomic(point_vs_last(yc), path)


def write_divergence_intercepts(yc: xr.Dataset, path) -> Path:
    """CSV of :func:`divergence_intercepts`."""
    return write_csv_atomic(divergence_intercepts(yc), path)


# --------------------------------------------------------------------------------------
# one curve, all comparisons
# --------------------------------------------------------------------------------------


@dataclass
class CurveAnalysis:
    """Every comparison of one curve, stresses in P*/m^2 (see :func:`analyse_curve`)."""

    set: str
    curve: str
    points: CurvePoints
    fit: Optional[EllipseFit]
    e_std: float                 # bootstrap over runs (NaN with fewer than two runs)
    e_boot: np.ndarray
    P_measured: float            # isotropic strength of the measured curve
    zr_rms: dict                 # kind -> rms orthogonal distance
    zr_fit: dict                 # kind -> ZRFit, the teardrop and the lens with fitted size
    normality: np.ndarray        # signed angles per point, degrees (order of points)
    normality_floor: np.ndarray  # the neighbour estimate on an exactly normal ellipse

    @property
    def max_normality(self) -> float:
        a = np.abs(self.normality)
        return float(np.nanmax(a)) if np.any(np.isfinite(a)) else math.nan

    @property
    def mean_normality(self) -> float:
        a = np.abs(self.normality)
        return float(np.nanmean(a)) if np.any(np.isfinite(a)) else math.nan


def bootstrap_aspect_ratio(raw_c: np.ndarray, raw_v: np.ndarray, ratio: np.ndarray,
                           n_boot: int = 200, seed: int = 0) -> np.ndarray:
    """Aspect ratios e of ellipses fitted to bootstrap replicates of a curve: the runs
    (sample x orientation, the columns of ``raw_c``/``raw_v``) are resampled with
    replacement, and each point is the mean over the runs drawn (a point with none of its
    runs drawn is left out of that replicate). Empty with fewer than two runs."""
    n_run = raw_c.shape[1]
    if n_run < 2 or n_boot <= 0:
        return np.array([])
    rng = np.random.default_rng(seed)
    es = []
    for _ in range(n_boot):
        k = rng.integers(0, n_run, n_run)
        c, v = _nanstat(raw_c[:, k], "mean"), _nanstat(raw_v[:, k], "mean")
        if np.sum(np.isfinite(c) & np.isfinite(v)) < 3:
            continue
        es.append(fit_hibler_ellipse(c, v).e)
    return np.array(es)


def normality_floor(fit: EllipseFit, ratio) -> np.ndarray:
    """The neighbour estimate of :func:`normality_angles` on the fitted ellipse, drawn where
    the flow rule holds exactly at the measured ratios: what the estimate reports for a
    normal curve (degrees, per ratio)."""
    ratio = np.asarray(ratio, float)
    fc, fv = hibler_ellipse_point(fit.P, fit.e, ratio)
    return normality_angles(fc, fv, np.ones_like(fc), ratio, ratio)


def analyse_curve(yc: xr.Dataset, curve: str, n_boot: int = 200, seed: int = 0,
                  method: str = "neighbours") -> CurveAnalysis:
    """Hibler-ellipse fit (with the bootstrap of e), Rothrock-type misfits and normal flow
    rule of one curve, stresses in P*/m^2. The bootstrap uses a fixed ``seed`` so figures
    and tables agree."""
    cp = curve_points(yc, curve)
    # the points once each: the same fit as the mirrored curve (see fit_hibler_ellipse)
    fit = fit_hibler_ellipse(cp.sigma_c, cp.sigma_v) if cp.ratio.size >= 3 else None
    boot = bootstrap_aspect_ratio(cp.raw_c, cp.raw_v, cp.ratio, n_boot, seed)
    e_std = float(np.std(boot, ddof=1)) if boot.size >= 2 else math.nan
    P = isotropic_strength(cp.sigma_c, cp.sigma_v, cp.ratio)
    zr = {k: zr_misfit(cp.sigma_c, cp.sigma_v, P, k) for k in ("teardrop", "lens")}
    zr["ellipse"] = zr_misfit(cp.sigma_c, cp.sigma_v, P, "ellipse", fit.e) if fit else math.nan
    zr_fit = {k: fit_zr_size(cp.sigma_c, cp.sigma_v, k, P0=P) for k in ("teardrop", "lens")} \
        if cp.ratio.size else {}
    if method == "ellipse" and fit is None:
        angles = np.full(cp.ratio.shape, np.nan)
    else:
        angles = normality_angles(cp.sigma_c, cp.sigma_v, cp.e_c, cp.e_v, cp.ratio,
                                  method=method, fit=fit)
    floor = np.full(cp.ratio.shape, np.nan)
    if fit is not None and method == "neighbours":
        floor = normality_floor(fit, cp.ratio)
    return CurveAnalysis(set=str(yc.attrs["set"]), curve=curve, points=cp, fit=fit,
                         e_std=e_std, e_boot=boot, P_measured=P, zr_rms=zr, zr_fit=zr_fit,
                         normality=angles, normality_floor=floor)


# --------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------

TABLE1_COLUMNS = ("mu", "sigma1_dev_normal", "sigma1_dev_tangential", "sigma1_dev_total",
                  "sigma1_dev_total_std", "n_runs", "flagged")
YIELD_FITS_COLUMNS = ("set", "curve", "ellipse_P", "ellipse_aspect_ratio",
                      "ellipse_aspect_ratio_std", "fit_rms", "teardrop_rms", "lens_rms",
                      "max_normality_deviation_deg", "mean_normality_deviation_deg",
                      "n_points", "fit_n_params", "teardrop_n_params", "lens_n_params",
                      "teardrop_fit_P", "teardrop_fit_rms", "teardrop_fit_n_params",
                      "lens_fit_P", "lens_fit_rms", "lens_fit_n_params",
                      "ellipse_aic", "teardrop_fit_aic", "lens_fit_aic", "flagged")


def table1(yc: xr.Dataset, e_c: float = 0.02, e_v: float = -0.02,
           kv: float = 100.0) -> pd.DataFrame:
    """Table 1 (SPEC 9): the deviatoric principal stress in pure shear (e_c, e_v) at ``kv``,
    one row per mu, split into normal- and tangential-force parts, in P*/m^2; std over
    samples and orientations (ddof=1); n_runs the number of runs averaged; flagged: a flagged
    run is among them."""
    ps = float(yc.attrs["pstar"])
    r = round(e_v / e_c, 9)
    hit = np.isclose(yc["ratio"].values, r)
    if not np.any(hit):
        raise ValueError(f"no strain-rate ratio {r} in set {yc.attrs['set']!r}")
    at = yc.isel(ratio=int(np.argmax(hit)))
    marks = point_flags(yc)[:, int(np.argmax(hit))]
    rows = []
    for c in range(yc.sizes["curve"]):
        row = at.isel(curve=c)
        if not np.isclose(float(row["kv"]), kv) or int(row["n_runs"]) == 0:
            continue
        if not np.isclose(float(row["e_c"]), e_c, rtol=1e-6):
            continue
        rows.append({"mu": float(row["mu"]),
                     "sigma1_dev_normal": float(row["sigma_dev_normal"]) / ps,
                     "sigma1_dev_tangential": float(row["sigma_dev_tangential"]) / ps,
                     "sigma1_dev_total": float(row["sigma_dev"]) / ps,
                     "sigma1_dev_total_std": float(row["sigma_dev_std"]) / ps,
                     "n_runs": int(row["n_runs"]), "flagged": bool(marks[c])})
    if not rows:
        raise ValueError(f"no curve at kv = {kv} and e_c = {e_c} in set {yc.attrs['set']!r}")
    return pd.DataFrame(rows, columns=list(TABLE1_COLUMNS)).sort_values("mu", ignore_index=True)


def write_table1(yc: xr.Dataset, path, **kw) -> Path:
    """Write :func:`table1` as CSV with exactly :data:`TABLE1_COLUMNS`."""
    return write_csv_atomic(table1(yc, **kw), path)


def yield_fits(yield_curves: Sequence[xr.Dataset], n_boot: int = 200, seed: int = 0,
               method: str = "neighbours") -> pd.DataFrame:
    """One row per curve of every set given (SPEC 9), stresses in P*/m^2:
    ``ellipse_P``, ``ellipse_aspect_ratio`` (fit), ``ellipse_aspect_ratio_std`` (bootstrap
    over runs), ``fit_rms`` (rms orthogonal distance to the fitted ellipse),
    ``teardrop_rms``, ``lens_rms`` (same measure, P from the measured isotropic point), the
    absolute deviation from the normal flow rule, max and mean over the points, and the
    comparison on equal terms of :func:`fit_comparison` (fitted teardrop and lens sizes,
    parameter counts, Akaike's criterion); ``flagged``: a flagged run contributes to the
    curve."""
    rows = []
    for yc in yield_curves:
        for curve in yc["curve"].values:
            a = analyse_curve(yc, str(curve), n_boot=n_boot, seed=seed, method=method)
            rows.append({"set": a.set, "curve": a.curve,
                         "ellipse_P": a.fit.P if a.fit else math.nan,
                         "ellipse_aspect_ratio": a.fit.e if a.fit else math.nan,
                         "ellipse_aspect_ratio_std": a.e_std,
                         "fit_rms": a.fit.rms if a.fit else math.nan,
                         "teardrop_rms": a.zr_rms["teardrop"], "lens_rms": a.zr_rms["lens"],
                         "max_normality_deviation_deg": a.max_normality,
                         "mean_normality_deviation_deg": a.mean_normality,
                         **fit_comparison(a), "flagged": curve_flagged(yc, str(curve))})
    return pd.DataFrame(rows, columns=list(YIELD_FITS_COLUMNS))


def fit_comparison(a: CurveAnalysis) -> dict:
    """The misfits of one curve on equal terms: the number of points, the fitted parameters
    beside each misfit (ellipse P and e: 2; teardrop and lens with P from the isotropic
    point: 0; with fitted P: 1) and Akaike's criterion (:func:`aic`) of the three fitted
    curves. Stresses in P*/m^2."""
    n = int(a.points.ratio.size)
    out = {"n_points": n, "fit_n_params": 2, "teardrop_n_params": 0, "lens_n_params": 0}
    for k in ("teardrop", "lens"):
        f = a.zr_fit.get(k)
        out.update({f"{k}_fit_P": f.P if f else math.nan, f"{k}_fit_rms": f.rms if f else math.nan,
                    f"{k}_fit_n_params": 1})
    floor = 1e-9 * max(abs(a.P_measured), 1.0)
    out["ellipse_aic"] = aic(a.fit.rms, n, 2, floor) if a.fit else math.nan
    for k in ("teardrop", "lens"):
        out[f"{k}_fit_aic"] = aic(out[f"{k}_fit_rms"], n, 1, floor)
    return out


def write_yield_fits(yield_curves: Sequence[xr.Dataset], path, **kw) -> Path:
    """Write :func:`yield_fits` as CSV with exactly :data:`YIELD_FITS_COLUMNS`."""
    return write_csv_atomic(yield_fits(yield_curves, **kw), path)


def per_sample(raw: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """(ratio, run) -> (ratio, sample): the mean over the orientations of each seed."""
    u = np.unique(seeds[seeds >= 0])
    return np.stack([_nanstat(raw[:, seeds == s], "mean") for s in u], axis=1) \
        if u.size else np.empty((raw.shape[0], 0))


def size_check(yc: xr.Dataset, normal: str = "size=normal",
               doubled: str = "size=doubled") -> pd.DataFrame:
    """The size check (SPEC 8): per strain-rate ratio, the normal-CA samples (each the mean
    of its two orientations) give mean, min, max and std (ddof=1) of sigma_c and sigma_v;
    the doubled CA gives its mean over runs; ``*_within_spread`` is min <= doubled <= max
    and ``within_spread`` holds for both stresses; ``flagged``: a flagged run of either cell
    at that ratio. Stresses in P*/m^2."""
    ps = float(yc.attrs["pstar"])
    rows = []
    n = yc.sel(curve=normal)
    d = yc.sel(curve=doubled)
    marks = point_flags(yc)
    labels = list(np.asarray(yc["curve"].values).astype(str))
    marked = marks[labels.index(normal)] | marks[labels.index(doubled)]
    seeds = n["seed"].values
    for r in range(yc.sizes["ratio"]):
        if int(n["n_runs"][r]) == 0 or int(d["n_runs"][r]) == 0:
            continue
        row = {"ratio": float(yc["ratio"][r]), "e_c": float(n["e_c"][r]), "e_v": float(n["e_v"][r])}
        within = True
        for s in ("sigma_c", "sigma_v"):
            per = per_sample(n[f"{s}_raw"].values[r:r + 1], seeds)[0] / ps
            per = per[np.isfinite(per)]
            dbl = float(d[s][r]) / ps
            lo, hi = float(per.min()), float(per.max())
            ok = bool(lo <= dbl <= hi)
            within &= ok
            row.update({f"{s}_normal_mean": float(per.mean()), f"{s}_normal_min": lo,
                        f"{s}_normal_max": hi,
                        f"{s}_normal_std": float(per.std(ddof=1)) if per.size > 1 else math.nan,
                        f"{s}_doubled": dbl, f"{s}_within_spread": ok})
        row.update({"within_spread": within, "n_normal_samples": int(per.size),
                    "n_doubled_runs": int(d["n_runs"][r]), "flagged": bool(marked[r])})
        rows.append(row)
    return pd.DataFrame(rows)


SIZE_CHECK_COLUMNS = ("ratio", "e_c", "e_v",
                      *(f"{s}_{k}" for s in ("sigma_c", "sigma_v")
                        for k in ("normal_mean", "normal_min", "normal_max", "normal_std",
                                  "doubled", "within_spread")),
                      "within_spread", "n_normal_samples", "n_doubled_runs", "flagged")


def write_size_check(yc: xr.Dataset, path, **kw) -> Path:
    """Write :func:`size_check` as CSV with :data:`SIZE_CHECK_COLUMNS`."""
    return write_csv_atomic(size_check(yc, **kw).reindex(columns=list(SIZE_CHECK_COLUMNS)), path)


def size_check_verdict(table: pd.DataFrame) -> str:
    """One line: at how many strain-rate ratios the doubled CA lies within the spread."""
    k, n = int(table["within_spread"].sum()), len(table)
    return (f"doubled CA within the normal-CA range at {k} of {n} ratios"
            + ("" if k == n else f" ({n - k} outside)"))
