"""Sensitivity of the pure-shear deviatoric principal stress to the choices the model or the
paper leaves open, one change at a time from the default (``snakemake -j2 sensitivity``).

The case is Table 1's: pure shear (e_v = -e_c) at one mu and kv, every seed, both
orientations. The deviatoric principal stress sigma1' = (sigma_c - sigma_v)/2 and its
normal-force and tangential-force parts are compared with the default's, paired per seed
where the variant starts from the same fill (the same seed and N).

The choices:

- **stress arm**: eq. (8) with each disk's radius along the normal, so that a contact's arm
  is (r_i + r_j) n (the kernel), against the branch vector, the centre-to-centre vector,
  shorter by the overlap. Estimated without a kernel path, from snapshots of the contact
  network in the default runs (:func:`snapshot_stress`): the default value times the ratio of
  the two arms' stresses averaged over the snapshots.
- **moment of inertia**: solid disks, I = m r^2 / 2, scaled by a factor before the run
  (:func:`scaled_inertia`; 2 is a ring, I = m r^2). The time step (eq. 10) does not depend
  on I, but a contact's tangential oscillator does: its inverse mass 1/m_i + 1/m_j +
  r_i^2/I_i + r_j^2/I_j is 6/m for two equal solid disks, 10/m at I x 0.5 and 4/m at I x 2,
  so a smaller I brings the runs closer to the stability limit (kept: ``chatter_flagged``).
- **averaging window** (:data:`WINDOWS`): the same runs averaged over other intervals.
- **stop criterion**: ``preparation.stop_pressure`` times a factor, samples prepared anew.
- **N**: other numbers of disks, the same preparation otherwise.

Every variant keeps the flags of each of its runs (:func:`floedem.runs.flags.run_records`);
:func:`summarize` refuses a variant with a flagged run unless allowed, and then marks its
rows ``flagged`` (the window and stress-arm rows are the default's runs: flagged as they are).
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Callable, Mapping, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..data import io, variables
from ..runs import samples
from ..analysis import mean_se, paired, role_stresses, unpaired, yield_point
from ..runs.flags import Advice, run_records, variant_runs
from ..runs.experiment import Experiment, run_experiment, snapshot
from ..core import State
from ..core.numbers import is_finite, is_integer
from . import readings

logger = logging.getLogger(__name__)

ARMS = ("radius", "branch")
PARTS = ("normal", "tangential", "total")

# The averaging windows, as interval indices of a run of n intervals. "after_first" is the
# default yield point (floedem.analysis.yield_point); "second_half" is the last n // 2.
WINDOWS: dict[str, Callable[[int], np.ndarray]] = {
    "after_first": lambda n: np.arange(1, n) if n > 1 else np.arange(n),
    "all": lambda n: np.arange(n),
    "last": lambda n: np.array([n - 1]),
    "second_half": lambda n: np.arange(n - max(n // 2, 1), n),
}
DEFAULT_WINDOW = "after_first"

TABLE_COLUMNS = (
    "variant", "choice", "setting", "method", "paired", "n_disks", "n_seeds", "n_runs",
    "sigma1_dev_normal", "sigma1_dev_normal_se", "sigma1_dev_tangential",
    "sigma1_dev_tangential_se", "sigma1_dev_total", "sigma1_dev_total_se",
    "delta_normal", "delta_normal_se", "delta_tangential", "delta_tangential_se",
    "delta_total", "delta_total_se", "area_fraction", "coordination", "flagged",
    *readings.READING_COLUMNS,
)


@dataclass(frozen=True)
class Sensitivity:
    """The study's variants (config ``sensitivity:``); each list may be empty."""

    mu: float = 0.5
    kv: float = 100.0
    snapshots_per_interval: int = 4     # stress arm: snapshots in each interval after the first
    inertia_factor: tuple = (0.5, 2.0)  # I = factor m r^2 / 2
    window: tuple = ("all", "last", "second_half")
    stop_pressure_factor: tuple = (0.8, 1.2)  # times preparation.stop_pressure
    n_disks: tuple = (500, 2000)
    # readings of the model, each on the whole friction set (floedem.studies.readings)
    readings: tuple = ("no_rotation", "cap_previous", "eq10_step", "sphere_mass", "ut_no_space")
    # of the readings, those also run at their own calibration: reading -> its stop_pressure
    # scan (each reading's root lies elsewhere, so each has its own bracket); the config
    # writes it as a list of {reading, stop_pressure} entries
    recalibrate: Mapping = dataclasses.field(default_factory=dict)
    recalibration_threshold: float = 2.0  # standard errors of the mu change that need it

    @classmethod
    def from_config(cls, cfg: dict) -> "Sensitivity":
        known = {f.name for f in dataclasses.fields(cls)}
        for key in cfg:
            if key not in known:
                raise ValueError(f"sensitivity: unknown key {key!r} (known: {sorted(known)})")
        lists = {k: tuple(cfg[k]) for k in _LISTS if k in cfg}
        if "recalibrate" in cfg:
            lists["recalibrate"] = _recalibrations(cfg["recalibrate"])
        s = cls(**{**cfg, **lists})
        s.validate()
        return s

    def validate(self) -> None:
        if not (is_finite(self.mu) and self.mu >= 0):
            raise ValueError(f"sensitivity.mu must be a non-negative number, got {self.mu!r}")
        if not _positive(self.kv):
            raise ValueError(f"sensitivity.kv must be positive and finite, got {self.kv!r}")
        k = self.snapshots_per_interval
        if not is_integer(k) or k < 1:
            raise ValueError(f"sensitivity.snapshots_per_interval must be an integer >= 1, "
                             f"got {k!r}")
        for name in ("inertia_factor", "stop_pressure_factor"):
            for v in getattr(self, name):
                if not _positive(v):
                    raise ValueError(f"sensitivity.{name} must hold positive finite numbers, "
                                     f"got {v!r}")
        for w in self.window:
            if w not in WINDOWS or w == DEFAULT_WINDOW:
                raise ValueError(f"sensitivity.window: unknown window {w!r} (known: "
                                 f"{sorted(set(WINDOWS) - {DEFAULT_WINDOW})})")
        for n in self.n_disks:
            if not is_integer(n) or n < 2:
                raise ValueError(f"sensitivity.n_disks must hold integers >= 2, got {n!r}")
        readings.check_readings(self.readings)
        if not isinstance(self.recalibrate, Mapping):
            raise ValueError(f"sensitivity.recalibrate must map readings to their stop_pressure "
                             f"scans, got {self.recalibrate!r}")
        readings.check_readings(list(self.recalibrate), "sensitivity.recalibrate")
        for r, scan in self.recalibrate.items():
            if r not in self.readings:
                raise ValueError(f"sensitivity.recalibrate: {r!r} is not one of "
                                 f"sensitivity.readings {list(self.readings)}")
            if len(scan) < 2 or not all(_positive(v) for v in scan):
                raise ValueError(f"sensitivity.recalibrate.{r} must be a scan of at least two "
                                 f"positive finite stop_pressure values, got {scan!r}")
        if not _positive(self.recalibration_threshold):
            raise ValueError(f"sensitivity.recalibration_threshold must be positive and "
                             f"finite, got {self.recalibration_threshold!r}")

    def reading_variants(self) -> list[str]:
        """The readings' friction-set jobs, the default reading first
        (:func:`floedem.studies.readings.split_name`)."""
        return ([readings.DEFAULT, *self.readings]
                + [f"{r}_{readings.RECALIBRATED}" for r in self.recalibrate])

    def variants(self) -> list[str]:
        """The variants that need kernel runs (one job each), the default first; the window
        and stress-arm rows come from the default's runs."""
        names = ["default"]
        names += [f"inertia_factor={v:g}" for v in self.inertia_factor]
        names += [f"stop_pressure_factor={v:g}" for v in self.stop_pressure_factor]
        names += [f"n_disks={int(v)}" for v in self.n_disks]
        return names


_LISTS = ("inertia_factor", "window", "stop_pressure_factor", "n_disks", "readings")
_NUMERIC = ("inertia_factor", "stop_pressure_factor", "n_disks")  # variants of their own runs


def _recalibrations(entries) -> dict:
    """The config's ``recalibrate`` list, entries ``{reading, stop_pressure}`` (a list, so that
    an overlay replaces it whole), as reading -> its scan; a mapping reading -> scan (the
    record's own form, ``dataclasses.asdict``) as it is."""
    if isinstance(entries, Mapping):
        return {str(k): tuple(v) for k, v in entries.items()}
    if not isinstance(entries, (list, tuple)) or not all(
            isinstance(e, Mapping) and set(e) == {"reading", "stop_pressure"}
            and isinstance(e["stop_pressure"], (list, tuple)) for e in entries):
        raise ValueError(f"sensitivity.recalibrate must be a list of {{reading, stop_pressure}} "
                         f"entries (stop_pressure: the reading's scan), got {entries!r}")
    out = {str(e["reading"]): tuple(e["stop_pressure"]) for e in entries}
    if len(out) != len(entries):
        raise ValueError(f"sensitivity.recalibrate names a reading twice: {entries!r}")
    return out


def _positive(v) -> bool:
    return is_finite(v) and v > 0


def parse_variant(name: str) -> tuple[str, Optional[float]]:
    """``"inertia_factor=2"`` -> ``("inertia_factor", 2.0)``, ``"default"`` -> ``("default",
    None)``."""
    if name == "default":
        return "default", None
    key, sep, value = name.partition("=")
    if not sep or key not in _NUMERIC:
        raise ValueError(f"sensitivity: unknown variant {name!r}")
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"sensitivity: variant {name!r} has no numeric value") from None
    return key, v


# --------------------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------------------


def scaled_inertia(state: State, factor: float) -> State:
    """A copy of ``state`` with every moment of inertia times ``factor`` (the kernel takes I
    from the state; positions, velocities and spins are unchanged)."""
    if not _positive(factor):
        raise ValueError(f"inertia factor must be positive and finite, got {factor!r}")
    out = state.copy()
    out.inertia = out.inertia * float(factor)
    return out


def snapshot_times(exp: Experiment, per_interval: int) -> tuple:
    """``per_interval`` evenly spaced times in every interval after the first (the default
    window), at the centres of equal sub-intervals."""
    n = int(round(exp.duration / exp.interval))
    return tuple((m + (q + 0.5) / per_interval) * exp.interval
                 for m in WINDOWS[DEFAULT_WINDOW](n) for q in range(per_interval))


def snapshot_stress(snap: xr.Dataset, arm: str = "radius") -> tuple[np.ndarray, np.ndarray]:
    """Eq. (8) of one contact-network snapshot (:func:`floedem.runs.experiment.snapshot`):
    ``(normal, tangential)`` 2x2 tensors in N m-1, compression positive.

    Each contact contributes arm * n_i F_j / A, F = fn n + ft t the force on j (t = (-n_y,
    n_x)), n the unit normal from i to j and A the cell area. ``arm`` "radius": r_i + r_j (the
    kernel's sum over both disks of r_p n); "branch": the centre-to-centre distance |x_j - x_i|
    (minimum image), shorter by the overlap.
    """
    if arm not in ARMS:
        raise ValueError(f"arm must be one of {ARMS}, got {arm!r}")
    pairs = snap["pairs"].values
    i, j = pairs[:, 0], pairs[:, 1]
    n = snap["normal"].values
    fn, ft = snap["fn"].values, snap["ft"].values
    cell = snap["cell"].values
    radius = snap["radius"].values
    if arm == "radius":
        length = radius[i] + radius[j]
    else:
        x = snap["x"].values
        s = x[j] - x[i]
        s -= cell * np.round(s / cell)
        length = np.hypot(s[:, 0], s[:, 1])
        if length.size and not np.allclose(s / length[:, None], n, rtol=0, atol=1e-9):
            raise ValueError("snapshot: contact normals do not match the minimum-image "
                             "centre-to-centre vectors")
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    area = float(cell[0] * cell[1])
    normal = np.einsum("c,ci,cj->ij", length * fn, n, n) / area
    tangential = np.einsum("c,ci,cj->ij", length * ft, n, t) / area
    return normal, tangential


def run_variant(samples_by_seed: Mapping[int, io.Sample], exp: Experiment,
                orientations: Sequence[str] = ("x", "y"), inertia_factor: float = 1.0,
                snapshots_per_interval: int = 0) -> xr.Dataset:
    """Run ``exp`` (its orientation replaced) from every sample and orientation, with the
    moments of inertia times ``inertia_factor``, and keep the interval tensors; with
    ``snapshots_per_interval`` also the snapshot stresses of both arms
    (:func:`snapshot_stress`) at :func:`snapshot_times`."""
    seeds = list(samples_by_seed)
    times = snapshot_times(exp, snapshots_per_interval) if snapshots_per_interval else ()
    runs, sample_rows = {}, []
    for seed in seeds:
        sample = samples_by_seed[seed]
        if int(sample.attrs["seed"]) != int(seed):
            raise ValueError(f"sample for seed {seed} has seed {sample.attrs['seed']}")
        start = io.Sample(scaled_inertia(sample.state, inertia_factor), sample.attrs,
                          sample.history)
        a = sample.attrs
        sample_rows.append((float(a["area_fraction"]), float(a["coordination"]),
                            float(a["overlap_mean"])))
        for o in orientations:
            ds = run_experiment(start, dataclasses.replace(exp, orientation=o,
                                                           snapshot_times=times))
            runs[seed, o] = ds
            dev = yield_point(ds)["sigma_dev"] / exp.pstar
            logger.info("seed %s, orientation %s: sigma1' %.4f P*/m^2, %s steps, kernel %.2f s",
                        seed, o, dev, ds.attrs["steps"], ds.attrs["wall_time_s"])
    first = runs[seeds[0], orientations[0]]
    dims = ("seed", "orientation")
    out = xr.Dataset(coords={"seed": seeds, "orientation": list(orientations),
                             "i": ["x", "y"], "j": ["x", "y"]})
    out["time"] = first["time"]
    for name in ("stress", "stress_normal", "stress_tangential", "failing_fraction",
                 "coordination"):
        out[name] = xr.concat([xr.concat([runs[s, o][name] for o in orientations],
                                         "orientation") for s in seeds],
                              "seed").transpose(*dims, ...)
        out[name].attrs = dict(first[name].attrs)
    for name, var in variables.SENSITIVITY_RUN.items():
        value = [[runs[s, o].attrs[name] for o in orientations] for s in seeds]
        out[name] = (var.dims, np.array(value), var.attrs)
    for k, (name, var) in enumerate(variables.SENSITIVITY_SAMPLE.items()):
        out[name] = (var.dims, np.array([r[k] for r in sample_rows]), var.attrs)
    if times:
        out = out.merge(_snapshot_stresses(runs, seeds, orientations, times))
    out = out.merge(run_records([runs[s, o] for s in seeds for o in orientations]))
    out.attrs.update({k: v for k, v in exp.attributes().items()
                      if k not in ("orientation", "set", "size")})
    out.attrs.update(inertia_factor=float(inertia_factor), n_disks=int(first.attrs["n_disks"]),
                     sample_mu=float(first.attrs["sample_mu"]),
                     snapshots_per_interval=int(snapshots_per_interval))
    out.attrs.update({k: v for k, v in samples_by_seed[seeds[0]].attrs.items()
                      if k.startswith("prep_")})
    out.attrs.update(io.provenance())
    io.assert_finite(out)
    return out


def _snapshot_stresses(runs, seeds, orientations, times) -> xr.Dataset:
    shape = (len(seeds), len(orientations), len(ARMS), len(times), 2, 2)
    parts = {p: np.empty(shape) for p in ("normal", "tangential")}
    actual = np.empty(shape[:2] + (len(times),))
    for a, s in enumerate(seeds):
        for b, o in enumerate(orientations):
            ds = runs[s, o]
            for k in range(len(times)):
                snap = snapshot(ds, k)
                actual[a, b, k] = snap.attrs["time"]
                for c, arm in enumerate(ARMS):
                    parts["normal"][a, b, c, k], parts["tangential"][a, b, c, k] = \
                        snapshot_stress(snap, arm)
    dims = ("seed", "orientation", "arm", "snapshot", "i", "j")
    interval = float(runs[seeds[0], orientations[0]].attrs["interval"])
    out = xr.Dataset(coords={"arm": list(ARMS), "snapshot": np.arange(len(times))})
    out["snapshot_requested_time"] = (("snapshot",), np.array(times),
                                      {"units": "s", "long_name": "requested snapshot time"})
    out["snapshot_interval"] = (("snapshot",), np.floor(np.array(times) / interval).astype(int),
                                {"units": "1", "long_name": "index of the averaging interval "
                                                           "holding the snapshot"})
    out["snapshot_time"] = (dims[:2] + ("snapshot",), actual,
                            {"units": "s", "long_name": "time of the snapshot's step"})
    for p, a in parts.items():
        out[f"snapshot_stress_{p}"] = (dims, a, {
            "units": "N m-1", "long_name": f"instantaneous stress tensor of eq. (8) at the "
                                           f"snapshot, {p}-force part, per stress arm"})
    return out


# --------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------


def _dev_parts(total, normal, tangential, orientations) -> dict:
    """sigma1' and its parts of tensors (seed, orientation, ..., 2, 2), each orientation's
    roles taken from its label, the parts on the principal axes of the total."""
    out = {p: np.empty(np.shape(total)[:-2]) for p in PARTS}
    for b, o in enumerate(orientations):
        r = role_stresses(total[:, b], str(o), normal[:, b], tangential[:, b])
        for p in PARTS:
            out[p][:, b] = r[_KEY[p]]
    return out


_KEY = {"normal": "sigma_dev_normal", "tangential": "sigma_dev_tangential", "total": "sigma_dev"}


def _as_runs(ds: xr.Dataset) -> xr.Dataset:
    """One experiment's dataset (floedem.runs.experiment) as a run_variant dataset of one run."""
    if "orientation" in ds.dims:
        return ds
    return ds.expand_dims({"seed": [int(ds.attrs.get("seed", 0))],
                           "orientation": [str(ds.attrs["orientation"])]})


def _tensors(ds: xr.Dataset, names, dims) -> list:
    return [ds[n].transpose(*dims, "i", "j").values for n in names]


def window_point(ds: xr.Dataset, window: str = DEFAULT_WINDOW) -> dict:
    """sigma1' and its parts (N m-1, arrays (seed, orientation)) of a :func:`run_variant`
    dataset, or of one experiment's (arrays (1, 1)), from the tensors averaged over the
    window's intervals (:data:`WINDOWS`)."""
    if window not in WINDOWS:
        raise ValueError(f"unknown window {window!r} (known: {sorted(WINDOWS)})")
    ds = _as_runs(ds)
    sel = WINDOWS[window](ds.sizes["interval"])
    mean = ds[["stress", "stress_normal", "stress_tangential"]].isel(interval=sel).mean("interval")
    return _dev_parts(*_tensors(mean, ("stress", "stress_normal", "stress_tangential"),
                                ("seed", "orientation")), ds["orientation"].values)


def _snapshot_parts(ds: xr.Dataset, arm: str, mean: bool) -> dict:
    """sigma1' parts of one arm's snapshot tensors: per snapshot (seed, orientation, snapshot)
    or, with ``mean``, of the tensors averaged over the snapshots (seed, orientation)."""
    sub = ds[["snapshot_stress_normal", "snapshot_stress_tangential"]].sel(arm=arm)
    dims = ("seed", "orientation") + (() if mean else ("snapshot",))
    if mean:
        sub = sub.mean("snapshot")
    n, t = _tensors(sub, ("snapshot_stress_normal", "snapshot_stress_tangential"), dims)
    return _dev_parts(n + t, n, t, ds["orientation"].values)


def arm_ratio(ds: xr.Dataset) -> dict:
    """Per run (seed, orientation) and part: the branch-vector over the radius-arm sigma1',
    each from the snapshot tensors averaged over the run's snapshots."""
    branch, radius = (_snapshot_parts(ds, arm, mean=True) for arm in ("branch", "radius"))
    return {p: branch[p] / radius[p] for p in PARTS}


def arm_ratio_spread(ds: xr.Dataset) -> dict:
    """Per part: the standard deviation over a run's snapshots of the per-snapshot ratio, over
    its mean, rms over runs (the standard error of the snapshot mean is about this over the
    square root of the number of snapshots, if they were independent)."""
    branch, radius = (_snapshot_parts(ds, arm, mean=False) for arm in ("branch", "radius"))
    out = {}
    for p in PARTS:
        r = branch[p] / radius[p]
        out[p] = float(np.sqrt(np.mean((np.std(r, axis=-1, ddof=1) / np.mean(r, axis=-1)) ** 2)))
    return out


def snapshot_agreement(ds: xr.Dataset) -> dict:
    """How close the radius-arm snapshots come to the kernel's interval averages, relative to
    each run's window value, per part: ``instant_vs_interval_<part>`` the rms over runs and
    snapshots of (snapshot - the average of its interval), ``mean_vs_window_<part>`` the rms
    over runs of (snapshot mean - window value)."""
    inst = _snapshot_parts(ds, "radius", mean=False)
    at = ds[["stress", "stress_normal", "stress_tangential"]].isel(
        interval=xr.DataArray(ds["snapshot_interval"].values, dims="snapshot"))
    interval = _dev_parts(*_tensors(at, ("stress", "stress_normal", "stress_tangential"),
                                    ("seed", "orientation", "snapshot")), ds["orientation"].values)
    mean = _snapshot_parts(ds, "radius", mean=True)
    window = window_point(ds)
    out = {}
    for p in PARTS:
        scale = np.abs(window[p])
        out[f"instant_vs_interval_{p}"] = float(np.sqrt(np.mean(
            ((inst[p] - interval[p]) / scale[..., None]) ** 2)))
        out[f"mean_vs_window_{p}"] = float(np.sqrt(np.mean(((mean[p] - window[p]) / scale) ** 2)))
    return out


def _per_seed(values: np.ndarray) -> np.ndarray:
    """(seed, orientation) -> per seed: a seed's orientations averaged first."""
    return np.asarray(values).mean(axis=1)


def _describe(name: str, prep_stop: float, window_span: str) -> tuple[str, str, str]:
    """(choice, setting, method) of a table row."""
    key, _, raw = name.partition("=")
    value = float(raw) if key in _NUMERIC else raw
    if key == "default":
        return ("default", f"radius arm, I = m r^2/2, intervals after the first "
                           f"({window_span}), stop_pressure {prep_stop:g}",
                "kernel runs, workflow samples")
    if key == "stress_arm":
        return ("stress arm", "branch vector |x_j - x_i| instead of r_i + r_j",
                "snapshot estimate: default x branch/radius ratio of the snapshot stresses")
    if key == "inertia_factor":
        ring = " (a ring, m r^2)" if value == 2 else ""
        return ("moment of inertia", f"I x {value:g}{ring}", "kernel runs, the default's samples")
    if key == "window":
        return ("averaging window", f"{value.replace('_', ' ')} ({window_span})",
                "the default's runs, averaged again")
    if key == "stop_pressure_factor":
        return ("stop criterion",
                f"stop_pressure {value * prep_stop:.4g} ({value:g} x {prep_stop:g})",
                "kernel runs, samples prepared in memory from the default's fill")
    if key == "n_disks":
        return ("N", f"N = {int(value)}", "kernel runs, workflow samples")
    raise ValueError(f"sensitivity: unknown variant {name!r}")


def _span(ds: xr.Dataset, window: str) -> str:
    """The window's nominal time span, e.g. "0.02-0.1 s"."""
    sel = WINDOWS[window](ds.sizes["interval"])
    interval = float(ds.attrs["interval"])
    return f"{sel[0] * interval:g}-{(sel[-1] + 1) * interval:g} s"


def summarize(variants: Mapping[str, xr.Dataset],
              windows: Sequence[str] = ("all", "last", "second_half"),
              stress_arm: bool = True, allow_flagged: bool = False,
              advice: Optional[Advice] = None) -> tuple[pd.DataFrame, xr.Dataset]:
    """The table (one row per variant, sigma1' parts in P*/m^2, mean over seeds with its
    standard error, and the change against the default) and the per-run values (N m-1).

    ``variants`` maps the names of :meth:`Sensitivity.variants` to :func:`run_variant`
    datasets; the window rows and (with ``stress_arm``) the branch-vector row are derived from
    the default's. A row is paired (its change is the mean of per-seed differences) where the
    variant starts from the default's fill: every row but the N variants, whose change is the
    difference of the means with their standard errors added in quadrature.

    A variant with a flagged run is refused (:class:`~floedem.runs.flags.FlaggedRunsError`,
    ``advice`` names the fix) unless ``allow_flagged``; then its rows are ``flagged``.
    """
    if "default" not in variants:
        raise ValueError("sensitivity: the default variant is missing")
    marked = variant_runs(variants, allow_flagged, "sensitivity", advice)
    base = variants["default"]
    pstar = float(base.attrs["pstar"])
    seeds, orientations = base["seed"].values, base["orientation"].values
    values = {"default": window_point(base)}
    source = {"default": base}
    if stress_arm:
        if "snapshot_stress_normal" not in base:
            raise ValueError("sensitivity: the default runs have no snapshots for the stress arm")
        ratio = arm_ratio(base)
        est = {p: values["default"][p] * ratio[p] for p in ("normal", "tangential")}
        est["total"] = est["normal"] + est["tangential"]
        values["stress_arm=branch"], source["stress_arm=branch"] = est, base
    for w in windows:
        values[f"window={w}"], source[f"window={w}"] = window_point(base, w), base
    for name, ds in variants.items():
        if name == "default":
            continue
        if not (np.array_equal(ds["seed"].values, seeds)
                and np.array_equal(ds["orientation"].values, orientations)):
            raise ValueError(f"sensitivity: variant {name!r} has other seeds or orientations "
                             "than the default")
        values[name], source[name] = window_point(ds), ds
    base_seed = {p: _per_seed(values["default"][p]) / pstar for p in PARTS}
    rows = []
    for name, v in values.items():
        ds = source[name]
        key = name.partition("=")[0]
        span = _span(base, name.partition("=")[2] if key == "window" else DEFAULT_WINDOW)
        choice, setting, method = _describe(name, float(base.attrs["prep_stop_pressure"]), span)
        same_fill = key != "n_disks"
        row = dict(variant=name, choice=choice, setting=setting, method=method, paired=same_fill,
                   n_disks=int(ds.attrs["n_disks"]), n_seeds=int(ds.sizes["seed"]),
                   n_runs=int(ds.sizes["seed"] * ds.sizes["orientation"]))
        for p in PARTS:
            per_seed = _per_seed(v[p]) / pstar
            own = mean_se(per_seed, finite_only=False)
            delta = paired(base_seed[p], per_seed, finite_only=False) if same_fill else \
                unpaired(mean_se(base_seed[p], finite_only=False), own)
            row[f"sigma1_dev_{p}"], row[f"sigma1_dev_{p}_se"] = own.value, own.se
            row[f"delta_{p}"], row[f"delta_{p}_se"] = delta.value, delta.se
        row["area_fraction"] = float(ds["sample_area_fraction"].mean())
        row["coordination"] = float(ds["sample_coordination"].mean())
        row["flagged"] = marked[name if name in variants else "default"]
        rows.append(row)
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    return table, _per_run(values, table, base, variants, ratio if stress_arm else None)


def _per_run(values, table, base, variants, ratio) -> xr.Dataset:
    out = xr.Dataset(coords={
        "variant": ("variant", list(values), {"long_name": "variant of the model"}),
        "seed": ("seed", base["seed"].values, {"units": "1", "long_name": "sample seed"}),
        "orientation": ("orientation", base["orientation"].values,
                        {"long_name": "orientation of the strain rates"})})
    for p in PARTS:
        var = variables.SENSITIVITY_VARIANT[f"sigma_dev_{p}"]
        out[f"sigma_dev_{p}"] = (var.dims, np.stack([values[n][p] for n in values]), var.attrs)
    out.coords["method"] = (("variant",), table["method"].values.astype(str),
                            {"long_name": "how the variant was measured"})
    out.coords["setting"] = (("variant",), table["setting"].values.astype(str),
                             {"long_name": "what the variant changes"})
    out["n_disks"] = (("variant",), table["n_disks"].values,
                      {"units": "1", "long_name": "number of disks"})
    out["flagged"] = (("variant",), table["flagged"].values.astype(bool),
                      {"units": "1", "long_name": "a run of the variant is flagged: its time step "
                                                  "is past its limit (floedem.runs.flags)"})
    if ratio is not None:
        for p in PARTS:
            out[f"arm_ratio_{p}"] = (("seed", "orientation"), ratio[p], {
                "units": "1", "long_name": f"branch-vector over radius-arm {p} sigma1' of the "
                                           "snapshot means"})
        out.attrs.update({f"snapshot_{k}": v for k, v in snapshot_agreement(base).items()})
        out.attrs.update({f"arm_ratio_snapshot_spread_{p}": v
                          for p, v in arm_ratio_spread(base).items()})
        out.attrs["snapshots_per_run"] = int(base.sizes["snapshot"])
    for k in ("mu", "kv", "e_c", "e_v", "duration", "interval", "safety_factor", "pstar"):
        out.attrs[k] = base.attrs[k]
    out.attrs["default_window"] = DEFAULT_WINDOW
    out.attrs["variant_kernel_hashes"] = ",".join(
        sorted({str(ds.attrs["kernel_hash"]) for ds in variants.values()}))
    out.attrs.update(io.provenance())
    return out


def write(table: pd.DataFrame, per_run: xr.Dataset, table_path, nc_path, inputs) -> None:
    """The table as CSV and the per-run values as netCDF, each written atomically, the
    netCDF with the files both were made from (``inputs``) and their digests (the CSV's
    sidecar holds them: :func:`floedem.data.io.record_inputs`)."""
    io.write_csv_atomic(table, table_path)
    io.write_atomic(per_run, nc_path, inputs=inputs)
