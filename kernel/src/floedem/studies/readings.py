"""Readings of the model that the paper leaves open, each on the whole friction set: which
could explain the tangential share of Table 1 (issue 20, item 3; ``snakemake -j2
sensitivity``, with the choices of :mod:`floedem.studies.sensitivity`).

floedem's tangential part of the pure-shear sigma1' is 5 / 20 / 31% of the total at mu = 0.1 /
0.5 / 1.0, the paper's 4 / 12 / 15%. Each reading changes one thing from the model of
docs/model.md and runs the friction set (every mu of ``sets.friction`` at the study's kv, every
strain-rate ratio, seed and orientation), so that it gives the three Table 1 rows and the
fitted Hibler aspect ratios, from the default preparation's samples:

- ``no_rotation``: disks without rotation (:class:`floedem.core.Model` ``rotation``, an exact
  constraint in the kernel, not a large moment of inertia);
- ``cap_previous``: eq. (7) capped against the contact's normal force of the previous step
  (``coulomb_cap``);
- ``eq10_step``: the explicit scheme at the eq. (10) limit (safety factor 1) instead of the
  programme's kv = 100 setting;
- ``sphere_mass``: 3-D sphere masses, m proportional to r^3 with the 2-D disks' mean mass,
  I = 2/5 m r^2 (:func:`sphere_masses`; the step rule follows the lighter disks);
- ``ut_no_space``: U_t of eq. (3) without the strain rate of space (``tangential_space``),
  which contradicts eq. (3) as printed.

A reading whose mu = 0.5 total moves by more than ``threshold`` standard errors of its paired
change is also run recalibrated (:func:`recalibrate`): the preparation's one calibrated number,
``stop_pressure``, found again for that reading by the calibration's machinery
(:mod:`floedem.studies.calibration`: a scan, a fitted root, a confirming run), and the friction
set run from samples prepared there, so that its split is compared at the calibrated total.
Nothing is tuned to the paper beyond that one number, and no reading changes the default model.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time as _time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from ..analysis import assemble, mean_se, paired, unpaired, yield_fits
from ..core import EXPLICIT, Model, SolverSettings, State
from ..data import io, paper
from ..runs import samples
from ..runs.experiment import Experiment, run_experiment
from . import calibration

logger = logging.getLogger(__name__)

PARTS = ("normal", "tangential", "total")
_RAW = {"normal": "sigma_dev_normal_raw", "tangential": "sigma_dev_tangential_raw",
        "total": "sigma_dev_raw"}
RECALIBRATED = "recalibrated"  # the suffix of a recalibrated reading's name


@dataclass(frozen=True)
class Reading:
    """One reading: what it changes (the kernel's model readings, the experiment's timing, the
    disks' masses) and how the table names it."""

    choice: str
    setting: str
    model: Mapping = field(default_factory=dict)   # floedem.core.Model fields
    timing: Mapping = field(default_factory=dict)  # Experiment fields
    masses: str = "disk"                           # "disk" or "sphere"
    contradicts: str = ""                          # what it contradicts as printed

    def experiment(self, exp: Experiment) -> Experiment:
        """``exp`` read this way."""
        return dataclasses.replace(exp, model=Model(**self.model), **self.timing)

    def sample(self, sample: io.Sample) -> io.Sample:
        """The sample an experiment of this reading starts from (the masses changed)."""
        if self.masses == "disk":
            return sample
        return io.Sample(sphere_masses(sample.state), sample.attrs, sample.history)


DEFAULT = "default"
READINGS: dict[str, Reading] = {
    DEFAULT: Reading("the model", "docs/model.md: rotating solid disks, eq. (7) against the "
                     "step's own normal force, U_t of eq. (3), the programme's kv step"),
    "no_rotation": Reading("rotation", "disks without rotation (spins held at zero)",
                           model={"rotation": False}),
    "cap_previous": Reading("Coulomb cap", "eq. (7) against the previous step's normal force",
                            model={"coulomb_cap": "previous"}),
    "eq10_step": Reading("time step", "explicit scheme at the eq. (10) limit (safety factor 1)",
                         timing={"scheme": EXPLICIT, "safety_factor": 1.0,
                                 "solver": SolverSettings()}),
    "sphere_mass": Reading("masses", "3-D spheres: m ~ r^3 (the disks' mean mass), "
                           "I = 2/5 m r^2", masses="sphere"),
    "ut_no_space": Reading("U_t", "U_t without the strain rate of space",
                           model={"tangential_space": False}, contradicts="eq. (3)"),
}


def sphere_masses(state: State) -> State:
    """A copy of ``state`` with sphere masses: m_i = c r_i^3, c such that the mean mass is the
    disks' (so the same total mass), and I_i = 2/5 m_i r_i^2."""
    out = state.copy()
    r3 = out.radius ** 3
    out.mass = r3 * (float(np.sum(state.mass)) / float(np.sum(r3)))
    out.inertia = 0.4 * out.mass * out.radius ** 2
    return out


def check_readings(names: Sequence[str], where: str = "sensitivity.readings") -> None:
    for name in names:
        if name not in READINGS or name == DEFAULT:
            raise ValueError(f"{where}: unknown reading {name!r} (known: "
                             f"{sorted(set(READINGS) - {DEFAULT})})")


def split_name(variant: str) -> tuple[str, bool]:
    """``"no_rotation"`` -> ("no_rotation", False); ``"no_rotation_recalibrated"`` ->
    ("no_rotation", True)."""
    base, sep, _ = variant.rpartition("_" + RECALIBRATED)
    if sep and base in READINGS:
        return base, True
    if variant in READINGS:
        return variant, False
    raise ValueError(f"unknown reading variant {variant!r}")


# --------------------------------------------------------------------------------------
# runs
# --------------------------------------------------------------------------------------


def run_friction_set(samples_by: Mapping[tuple, io.Sample], experiments: Mapping[float, Experiment],
                     e_v: Sequence[float], orientations: Sequence[str], reading: str,
                     log: Callable[[str], None] = logger.info) -> xr.Dataset:
    """Every (mu, seed) sample of ``samples_by`` run at every ``e_v`` and orientation from
    ``experiments[mu]`` read as ``reading``; the friction set's yield curves
    (:func:`floedem.analysis.assemble`, flagged runs carried and marked: a reading may sit on a
    limit on purpose) with the run's cost: ``kernel_seconds`` (the kernel's own wall time,
    summed), ``cpu_seconds`` (this process's CPU time: what the load of other processes does
    not stretch), ``steps`` (summed) and ``wall_seconds``."""
    r = READINGS[reading]
    t0, c0 = _time.perf_counter(), _time.process_time()
    runs = []
    for (mu, seed), sample in samples_by.items():
        start, base = r.sample(sample), r.experiment(experiments[mu])
        for ev in e_v:
            for o in orientations:
                runs.append(run_experiment(start, dataclasses.replace(base, e_v=ev, orientation=o)))
        log(f"{reading}: mu {mu:g}, seed {seed}: {len(e_v) * len(orientations)} runs, "
            f"{_time.perf_counter() - t0:.1f} s so far")
    yc = assemble(runs, "friction", "mu", allow_flagged=True)
    yc.attrs.update(
        reading=reading, kernel_seconds=float(sum(ds.attrs["wall_time_s"] for ds in runs)),
        steps=int(sum(ds.attrs["steps"] for ds in runs)), wall_seconds=_time.perf_counter() - t0,
        cpu_seconds=_time.process_time() - c0,
        sample_area_fraction=float(np.mean([s.attrs["area_fraction"] for s in samples_by.values()])),
        sample_coordination=float(np.mean([s.attrs["coordination"] for s in samples_by.values()])),
        dt=float(np.mean([ds.attrs["dt"] for ds in runs])),
        **{k: v for k, v in runs[0].attrs.items() if k.startswith(("model_", "solver_"))
           or k in ("scheme", "safety_factor", "kv")})
    yc.attrs.update({k: v for k, v in next(iter(samples_by.values())).attrs.items()
                     if k.startswith("prep_")})
    yc.attrs.update(io.provenance())
    return yc


def prepare_friction_samples(prep: samples.Preparation, mus: Sequence[float],
                             seeds: Sequence[int]) -> dict:
    """The friction set's samples prepared in memory: one fill and compaction per seed (the
    frictionless compaction depends on the seed only), one relaxation per mu."""
    out = {}
    for seed in seeds:
        compacted = samples.prepare_stage("compact", prep, None, seed,
                                          samples.prepare_stage("fill", prep, None, seed))
        for mu in mus:
            out[float(mu), int(seed)] = samples.prepare_stage("relax", prep, mu, seed, compacted)
    return out


def recalibrate(prep_config: dict, reading: str, exp: Experiment, seeds: Sequence[int],
                scan: Sequence[float], settings: Mapping,
                log: Callable[[str], None] = logger.info) -> pd.DataFrame:
    """The calibration of ``stop_pressure`` (:mod:`floedem.studies.calibration`) redone for
    ``reading``: the pure-shear sigma1' of ``exp`` (mu, kv of the calibration) read that way
    over the ``scan``, the fitted root at ``settings["target"]`` (``fit_degree``,
    ``significant_digits``), and a confirming run at the chosen value; the calibration table's
    rows (``calibration_table``), with the reading and the cost (``wall_seconds``)."""
    r = READINGS[reading]
    t0 = _time.perf_counter()
    mu = float(exp.mu)
    shear = r.experiment(exp)

    def variant(value):
        prep = samples.Preparation.from_config({**prep_config, "stop_pressure": float(value)})
        ds = calibration.run_variant(prep, mu, seeds, shear, start=r.sample)
        log(f"{reading}: stop_pressure {value:g}: {float(ds['dev_pure_shear'].mean()):.4f} P*/m^2 "
            f"({_time.perf_counter() - t0:.0f} s so far)")
        return ds

    names = [calibration.variant_name("stop_pressure", v) for v in scan]
    runs = {name: variant(v) for name, v in zip(names, scan)}
    summary = calibration.summarize(runs, settings["target"], settings["overlap_limit"],
                                    allow_flagged=True)
    fit = calibration.fit_root(summary.value, summary.dev_pure_shear, settings["target"],
                               settings["fit_degree"], settings["significant_digits"])
    chosen = calibration.variant_name("stop_pressure", fit["chosen"])
    if chosen not in runs:
        runs[chosen] = variant(fit["chosen"])
        summary = calibration.summarize(runs, settings["target"], settings["overlap_limit"],
                                        allow_flagged=True)
    table = calibration.calibration_table(summary, names, chosen, fit, settings["tolerance"],
                                          fit["chosen"])
    table.insert(0, "reading", reading)
    table["wall_seconds"] = _time.perf_counter() - t0
    return table


def chosen_stop_pressure(table: pd.DataFrame) -> float:
    """The recalibrated ``stop_pressure`` of a :func:`recalibrate` table."""
    return float(table[table.role == "confirmation"].stop_pressure.iloc[0])


# --------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------

READING_COLUMNS = ("mu", "reading", "recalibrated", "contradicts", "stop_pressure",
                   "tangential_share", "paper_tangential_share", "ellipse_aspect_ratio",
                   "ellipse_aspect_ratio_std", "delta_aspect_ratio", "kernel_seconds",
                   "cpu_seconds", "steps_per_run")


def per_seed(yc: xr.Dataset, ratio: float = -1.0) -> dict:
    """Per part: (curve, seed) values of sigma1' (P*/m^2) at ``ratio`` (pure shear), each seed's
    orientations averaged first; and the seeds (sorted)."""
    r = int(np.argmin(np.abs(yc["ratio"].values - ratio)))
    if not np.isclose(yc["ratio"].values[r], ratio):
        raise ValueError(f"no strain-rate ratio {ratio} in the yield curves")
    pstar = float(yc.attrs["pstar"])
    seed = yc["seed"].values
    seeds = sorted({int(s) for s in seed.ravel() if s >= 0})
    out = {}
    for p, name in _RAW.items():
        raw = yc[name].values[:, r, :] / pstar
        out[p] = np.array([[np.nanmean(raw[c][seed[c] == s]) for s in seeds]
                           for c in range(yc.sizes["curve"])])
    return out, seeds


def reading_table(curves: Mapping[str, xr.Dataset], calibrations: Mapping[str, pd.DataFrame],
                  n_boot: int = 200) -> pd.DataFrame:
    """One row per reading variant and mu: sigma1' and its parts in pure shear (mean over
    seeds, its standard error), the change against the default reading (paired per seed where
    the variant starts from the default's samples, else unpaired), the tangential share beside
    the paper's, the fitted Hibler aspect ratio (bootstrap std over runs) and its change, the
    cost (the kernel's seconds of the whole friction set, steps per run) and, for a
    recalibrated variant, its ``stop_pressure``. ``curves`` maps variant names
    (:func:`split_name`) to :func:`run_friction_set` datasets, ``calibrations`` a recalibrated
    reading to its :func:`recalibrate` table."""
    if DEFAULT not in curves:
        raise ValueError("readings: the default reading is missing")
    base, base_seeds = per_seed(curves[DEFAULT])
    fits = {name: yield_fits([yc], n_boot=n_boot).set_index("curve") for name, yc in curves.items()}
    rows = []
    for name, yc in curves.items():
        reading, recal = split_name(name)
        r = READINGS[reading]
        values, seeds = per_seed(yc)
        same = not recal and seeds == base_seeds
        flagged = yc["flagged"].values.any(axis=1)
        for c, label in enumerate(yc["curve"].values):
            mu = float(yc["mu"].values[c])
            cb = int(np.argmin(np.abs(curves[DEFAULT]["mu"].values - mu)))
            row = dict(variant=f"reading={name}", choice=r.choice,
                       setting=r.setting + (", recalibrated" if recal else ""),
                       method="kernel runs, friction set" + (
                           ", samples prepared at the reading's own calibration" if recal else
                           ", the default's samples"),
                       paired=same, n_disks=int(yc["n_disks"].values[c]), n_seeds=len(seeds),
                       n_runs=int(yc["n_runs"].values[c].max()), mu=mu, reading=reading,
                       recalibrated=recal, contradicts=r.contradicts,
                       stop_pressure=float(yc.attrs["prep_stop_pressure"]))
            for p in PARTS:
                own = mean_se(values[p][c], finite_only=False)
                delta = (paired(base[p][cb], values[p][c], finite_only=False) if same else
                         unpaired(mean_se(base[p][cb], finite_only=False), own))
                row[f"sigma1_dev_{p}"], row[f"sigma1_dev_{p}_se"] = own.value, own.se
                row[f"delta_{p}"], row[f"delta_{p}_se"] = delta.value, delta.se
            row["tangential_share"] = row["sigma1_dev_tangential"] / row["sigma1_dev_total"]
            try:
                pr = paper.table1_row(mu)
                row["paper_tangential_share"] = pr.tangential / pr.total
            except KeyError:
                row["paper_tangential_share"] = math.nan
            fit = fits[name].loc[str(label)]
            row["ellipse_aspect_ratio"] = float(fit.ellipse_aspect_ratio)
            row["ellipse_aspect_ratio_std"] = float(fit.ellipse_aspect_ratio_std)
            row["delta_aspect_ratio"] = row["ellipse_aspect_ratio"] - float(
                fits[DEFAULT].loc[str(curves[DEFAULT]["curve"].values[cb])].ellipse_aspect_ratio)
            row["area_fraction"] = float(yc.attrs["sample_area_fraction"])
            row["coordination"] = float(yc.attrs["sample_coordination"])
            row["kernel_seconds"] = float(yc.attrs["kernel_seconds"])
            row["cpu_seconds"] = float(yc.attrs.get("cpu_seconds", math.nan))
            row["steps_per_run"] = float(yc.attrs["steps"]) / int(yc.attrs["n_experiments"])
            row["flagged"] = bool(flagged[c])
            rows.append(row)
    return pd.DataFrame(rows)


def needing_recalibration(table: pd.DataFrame, mu: float, threshold: float) -> list:
    """The readings (at the default's samples) whose total at ``mu`` moves by more than
    ``threshold`` standard errors of its paired change."""
    at = table[(~table.recalibrated.astype(bool)) & np.isclose(table.mu, mu)
               & (table.reading != DEFAULT)]
    return [r.reading for r in at.itertuples()
            if abs(r.delta_total) > threshold * r.delta_total_se]


def check_recalibrated(table: pd.DataFrame, recalibrated: Sequence[str], mu: float,
                       threshold: float) -> None:
    """A ValueError naming every reading that moves the calibrated total by more than the
    threshold but is not recalibrated (config ``sensitivity.recalibrate``)."""
    missing = [r for r in needing_recalibration(table, mu, threshold) if r not in recalibrated]
    if missing:
        rows = table[np.isclose(table.mu, mu) & table.reading.isin(missing)
                     & ~table.recalibrated.astype(bool)]
        detail = ", ".join(f"{r.reading} {r.delta_total:+.3f} +- {r.delta_total_se:.3f}"
                           for r in rows.itertuples())
        raise ValueError(f"readings that move the mu = {mu:g} total by more than {threshold:g} "
                         f"standard errors ({detail} P*/m^2) are not recalibrated: add them to "
                         f"sensitivity.recalibrate")


def combined(table: pd.DataFrame, readings: Optional[pd.DataFrame], columns: Sequence[str],
             mu: float) -> pd.DataFrame:
    """The choices' table (one mu) and the readings' rows in one, with every column of both."""
    out = table.assign(mu=float(mu), reading="", recalibrated=False, contradicts="")
    if readings is not None and len(readings):
        out = pd.concat([out, readings], ignore_index=True)
    return out.reindex(columns=list(columns))
