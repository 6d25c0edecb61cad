"""One experiment (docs/model.md section 8, steps 2-4): a relaxed sample deformed at constant principal strain
rates, e_c on one axis and e_v on the other, with the viscous-plastic force on. Writes one
netCDF file of per-interval averages (layout: results/README.md)."""

from __future__ import annotations

import dataclasses
import time as _time
import warnings
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np
import xarray as xr

from ..data import io, variables
from .checks import (ChatterWarning, SlipWarning, chatter_message, chatter_statistic,
                     check_chatter, check_slip, slip_message)
from .flags import is_flagged
from ..core import (CONSTANTS, EXPLICIT, IMPLICIT, Model, Phase, Scheme, SolverSettings, State,
                    run_phase, tangent_implicit)
from ..core.numbers import is_finite
from ..core.phase import validate_threads
from .step_check import StepCheckWarning, check_step, half_step_check, step_check_message

ORIENTATIONS = ("x", "y")


@dataclass(frozen=True)
class Experiment:
    """Parameters of one experiment; rates in 1/s, convergence positive. The defaults of the
    fields it passes on to its :class:`~floedem.core.Phase` are the Phase's own."""

    mu: float = Phase.mu
    kv: float = Phase.kv
    e_c: float = 0.02
    e_v: float = -0.02
    orientation: str = "x"   # "x": e_c on the x axis; "y": e_c on y
    duration: float = 0.1
    interval: float = 0.02
    safety_factor: float = 0.2  # the measured default for kv = 100 (config experiments.timing)
    margin: float = Phase.margin  # neighbour-list skin over the mean diameter
    ks: float = CONSTANTS.ks
    pstar: float = CONSTANTS.pstar
    snapshot_times: tuple = ()
    # intervals (0 the first, -1 the last) at whose last step the contacts are stored
    # (record_* variables, :func:`records`): the same bits as without them
    record_intervals: tuple = ()
    set: str = ""
    size: str = "normal"
    # the time scheme and the implicit solver's settings (floedem.core.Phase)
    scheme: Scheme = Phase.scheme
    solver: SolverSettings = Phase.solver
    # readings of the contact model the paper leaves open (floedem.core.Model; the
    # model-sensitivity study's, floedem.studies.readings), the model itself by default
    model: Model = Phase.model
    # the half-step check (floedem.runs.step_check) of the final state: about 12% more steps
    # with five intervals, 4% with fifteen; it sets step_check_flagged
    step_check: bool = True
    # threads of the kernel (floedem.core.Phase.threads): the same bits on any count, so not a
    # parameter of the result (attributes() leaves it out; the file records it beside the
    # wall time)
    threads: int = Phase.threads

    def __post_init__(self):  # a mapping of the solver's fields (a config's block) becomes one
        object.__setattr__(self, "solver", SolverSettings.of(self.solver))
        object.__setattr__(self, "model", Model.of(self.model))

    def attributes(self) -> dict:
        """The fields as netCDF attributes: the solver's as ``solver_<field>``, without the
        snapshot times and the recorded intervals (a file's snapshots and records carry their
        own) and the threads (no parameter of
        the result)."""
        a = dataclasses.asdict(self)
        del a["snapshot_times"], a["record_intervals"], a["solver"], a["threads"], a["model"]
        return {**a, **self.solver.flat(), **self.model.flat()}

    def validate(self) -> None:
        validate_threads(self.threads)
        if not isinstance(self.step_check, (bool, np.bool_)):
            raise ValueError(f"step_check must be True or False, got {self.step_check!r}")
        if self.orientation not in ORIENTATIONS:
            raise ValueError(f"orientation must be 'x' or 'y', got {self.orientation!r}")
        for name in ("e_c", "e_v"):
            v = getattr(self, name)
            if not is_finite(v):
                raise ValueError(f"{name} must be a finite number, got {v!r}")
        if self.e_c == 0:
            raise ValueError("e_c (the constant principal strain rate) must not be zero")

    @property
    def strain_rate(self) -> tuple[float, float]:
        return (self.e_c, self.e_v) if self.orientation == "x" else (self.e_v, self.e_c)

    def phase(self) -> Phase:
        return Phase(
            law="viscous_plastic", duration=self.duration, interval=self.interval,
            strain_rate=self.strain_rate, mu=self.mu, kv=self.kv, ks=self.ks, pstar=self.pstar,
            safety_factor=self.safety_factor, margin=self.margin,
            snapshot_times=tuple(self.snapshot_times),
            record_intervals=tuple(self.record_intervals), scheme=self.scheme, solver=self.solver,
            threads=self.threads, model=self.model,
        )


def run_experiment(sample: io.Sample, exp: Experiment,
                   progress: Optional[Callable[[str], None]] = None,
                   sample_file: str = "") -> xr.Dataset:
    """Run ``exp`` from the relaxed ``sample`` (:func:`floedem.data.io.read_sample`) and return the
    experiment's dataset.

    Flags (attributes, 0 or 1): ``chatter_flagged`` (:func:`floedem.runs.checks.check_chatter`,
    with a :class:`~floedem.runs.checks.ChatterWarning`: past the onset, where the failing
    fraction is wrong), ``step_check_flagged`` (the half-step check, :mod:`floedem.runs.step_check`,
    where its measured ``step_check_change`` exceeds its threshold in a run that chatters,
    with a :class:`~floedem.runs.step_check.StepCheckWarning`;
    0 when the check is off, ``step_check = 0``), ``above_stable_limit`` (safety factor above
    1), ``slip_flagged`` (the implicit scheme's, :func:`floedem.runs.checks.check_slip`), and
    ``flagged``, the one a product should read (:func:`floedem.runs.flags.is_flagged`): 1 where
    ``step_check_flagged``, ``above_stable_limit`` or ``slip_flagged`` is set, or, with the
    check off, ``chatter_flagged`` in their place."""
    return run_experiment_state(sample, exp, progress, sample_file)[0]


def run_experiment_state(sample: io.Sample, exp: Experiment,
                         progress: Optional[Callable[[str], None]] = None,
                         sample_file: str = "") -> tuple[xr.Dataset, State]:
    """:func:`run_experiment`, and the final state (for further checks of the same run)."""
    exp.validate()
    if sample.attrs.get("stage") != "relax":
        raise ValueError(f"experiments start from a relaxed sample, got stage {sample.attrs.get('stage')!r}")
    state = sample.state.copy()
    state.time = 0.0  # the experiment clock starts at the relaxed sample
    phase = exp.phase()
    t0 = _time.perf_counter()

    def report(info):
        if progress:
            progress(f"interval {info['interval'] + 1}: t = {info['time']:.4f} s, "
                     f"mean stress {info['pressure'] / exp.pstar:.4g} P*/m^2, "
                     f"coordination {info['coordination']:.3f}")

    out, res = run_phase(state, phase, report)
    wall = _time.perf_counter() - t0
    iv = res.intervals
    names = {**variables.INTERVAL, **(variables.IMPLICIT if exp.scheme == IMPLICIT else {})}
    # the kernel's counts (overlaps, solver sweeps) are int64: int32, as CF-1.8 allows
    data = {name: xr.Variable(dims, iv[name].astype(np.int32) if iv[name].dtype == np.int64
                              else iv[name], {"units": u, "long_name": ln})
            for name, (dims, u, ln) in names.items()}
    ds = xr.Dataset(data, coords={"i": ["x", "y"], "j": ["x", "y"], "axis": ["x", "y"]})
    a = exp.attributes()
    a.update(
        ratio=exp.e_v / exp.e_c, strain_rate_x=exp.strain_rate[0], strain_rate_y=exp.strain_rate[1],
        seed=int(sample.attrs["seed"]), n_disks=int(sample.attrs["n_disks"]),
        sample_mu=float(sample.attrs["mu"]), sample_file=str(sample_file),
        mean_diameter=float(sample.attrs["prep_mean_diameter"]),  # <d>, docs/model.md section 7
        sample_mean_diameter=float(2 * np.mean(sample.state.radius)),
        sample_area_fraction=float(sample.attrs["area_fraction"]),
        dt=res.dt, dt_limit=res.dt_limit, steps=res.steps, interval_steps=res.interval_steps,
        neighbour_refreshes=res.refreshes, above_stable_limit=int(res.above_stable_limit),
        K=float(sample.attrs["prep_mean_diameter"]) * exp.e_c * exp.kv / exp.pstar,
        wall_time_s=wall, threads=exp.threads,
        solver_sweeps_mean=res.solver_sweeps_mean, solver_sweeps_max=res.solver_sweeps_max,
        solver_residual_max=res.solver_residual_max,
    )
    a["step_check"] = int(exp.step_check)
    ds.attrs.update(a)
    ds.attrs.update(io.provenance())
    if exp.scheme == EXPLICIT:
        # past the accuracy limit the scheme fails silently (docs/model.md, section 6)
        ds.attrs["chatter_flagged"] = int(check_chatter(ds))
        if ds.attrs["chatter_flagged"]:
            warnings.warn(chatter_message(ds), ChatterWarning, stacklevel=3)
    else:
        # The implicit normal force is stable at any step: a force that flips between 0 and P*
        # from one step to the next is no sign of instability there (it is still counted).
        # Its own flag: slip reversals, past the explicit tangential spring's limit; the
        # tangentially implicit variant has no such limit (no period-2 mode), so a reversal
        # there is a slip that turned, counted and not flagged.
        ds.attrs["chatter_flagged"] = 0
        ds.attrs["slip_flagged"] = 0 if tangent_implicit(phase) else int(check_slip(ds))
        if ds.attrs["slip_flagged"]:
            warnings.warn(slip_message(ds), SlipWarning, stacklevel=3)
    ds.attrs["step_check_flagged"] = 0
    if exp.step_check:
        check = half_step_check(out, phase, res.dt, res.dt_limit, res.interval_steps,
                                exp.orientation, mean_stress=point_mean_stress(ds))
        ds.attrs.update(check)
        ds.attrs["step_check_flagged"] = int(check_step(check["step_check_change"],
                                                        chatter_statistic(ds), scheme=exp.scheme))
        if ds.attrs["step_check_flagged"]:
            warnings.warn(step_check_message(ds.attrs), StepCheckWarning, stacklevel=3)
    ds.attrs["flagged"] = int(is_flagged(ds.attrs))
    for k, snap in enumerate(res.snapshots):
        ds = ds.merge(_snapshot_vars(snap, k))
    if res.records:
        ds = ds.merge(_record_vars(res.records))
    if res.snapshots:
        ds["radius"] = xr.Variable(("disk",), state.radius, {"units": "m", "long_name": "disk radius"})
    io.assert_finite(ds)
    return ds, out


def point_mean_stress(ds: xr.Dataset) -> float:
    """The mean stress (sigma_c + sigma_v) / 2 of the yield-curve point: half the trace of
    the stress averaged over the intervals after the first (all of them if only one); the
    scale of the half-step check."""
    s = np.asarray(ds["stress"].values, dtype=float)
    s = s[1:] if s.shape[0] > 1 else s
    return 0.5 * float(np.trace(s.mean(axis=0)))


def _snapshot_vars(snap: dict, k: int) -> xr.Dataset:
    """The contact network at one requested time (for Figure 1)."""
    dim = f"contact_{k}"
    return xr.Dataset({
        f"snapshot_{k}_x": xr.Variable(("disk", "axis"), snap["x"],
                                       {"units": "m", "long_name": "disk centre at the snapshot",
                                        "time": snap["time"]}),
        f"snapshot_{k}_cell": xr.Variable(("axis",), snap["cell"],
                                          {"units": "m", "long_name": "cell side lengths at the snapshot"}),
        f"snapshot_{k}_pairs": xr.Variable((dim, "pair_end"), snap["pairs"],
                                           {"units": "1", "long_name": "disks in contact (i, j)",
                                            "time": snap["time"]}),
        f"snapshot_{k}_point": xr.Variable((dim, "axis"), snap["point"],
                                           {"units": "m", "long_name": "contact point"}),
        f"snapshot_{k}_normal": xr.Variable((dim, "axis"), snap["normal"],
                                            {"units": "1", "long_name": "unit normal from i to j"}),
        f"snapshot_{k}_fn": xr.Variable((dim,), snap["fn"],
                                        {"units": "N", "long_name": "normal contact force"}),
        f"snapshot_{k}_ft": xr.Variable((dim,), snap["ft"],
                                        {"units": "N", "long_name": "tangential force on j along t"}),
    }, coords={"pair_end": ["i", "j"]})


def _record_vars(records: list) -> xr.Dataset:
    """The contacts at the recorded interval ends as a CF contiguous ragged array: per record
    its interval, time and count of contacts, the contacts of all records one after the other
    along ``record_contact`` (:data:`floedem.data.variables.RECORD`)."""
    R = variables.RECORD

    def var(name, values):
        return xr.Variable(R[name].dims, values, R[name].attrs)

    count = var("record_count", np.array([len(r["fn"]) for r in records], np.int32))
    count.attrs["sample_dimension"] = "record_contact"
    return xr.Dataset({
        "record_interval": var("record_interval", np.array([r["interval"] for r in records], np.int32)),
        "record_time": var("record_time", np.array([r["time"] for r in records], float)),
        "record_count": count,
        "record_pairs": var("record_pairs", np.concatenate([r["pairs"] for r in records]).astype(np.int32)),
        "record_normal": var("record_normal", np.concatenate([r["normal"] for r in records])),
        "record_fn": var("record_fn", np.concatenate([r["fn"] for r in records])),
    }, coords={"pair_end": ["i", "j"]})


def records(ds: xr.Dataset) -> list:
    """The contacts an experiment recorded (:data:`floedem.data.variables.RECORD`), one dict
    per recorded interval end, in the file's order: ``interval``, ``time`` and per contact
    ``pairs`` (m, 2), ``normal`` (m, 2), ``fn`` (m,); empty where the file has none."""
    if "record_count" not in ds:
        return []
    ends = np.cumsum(np.asarray(ds["record_count"].values, np.int64))
    starts = ends - np.asarray(ds["record_count"].values, np.int64)
    pairs, normal = np.asarray(ds["record_pairs"].values), np.asarray(ds["record_normal"].values)
    fn = np.asarray(ds["record_fn"].values)
    return [dict(interval=int(k), time=float(t), pairs=pairs[a:b], normal=normal[a:b], fn=fn[a:b])
            for k, t, a, b in zip(ds["record_interval"].values, ds["record_time"].values, starts, ends)]


def snapshot(ds: xr.Dataset, k: int = 0) -> xr.Dataset:
    """The k-th contact-network snapshot of an experiment as one dataset: x(disk, axis),
    radius(disk), cell(axis) and per contact pairs, point, normal, fn, ft (Figure 1)."""
    pre = f"snapshot_{k}_"
    if f"{pre}x" not in ds:
        raise ValueError(f"the experiment has no snapshot {k}")
    names = ("pairs", "point", "normal", "fn", "ft")
    out = xr.Dataset(
        {n: ds[pre + n].rename({f"contact_{k}": "contact"}) for n in names},
        coords={"axis": ["x", "y"], "pair_end": ["i", "j"]})
    out["x"] = ds[pre + "x"]
    out["cell"] = ds[pre + "cell"]
    out["radius"] = ds["radius"]
    out.attrs.update(ds.attrs)
    out.attrs["time"] = float(ds[pre + "x"].attrs["time"])
    return out
