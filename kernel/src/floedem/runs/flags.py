"""Flagged experiments: runs whose time step is past its limit (docs/model.md section 6), and
what every product does with them.

An experiment is *flagged* (:func:`is_flagged`, its ``flagged`` attribute) when one of the
flags that :func:`floedem.runs.experiment.run_experiment` sets on it is 1:

- ``step_check_flagged``: the half-step check (:mod:`floedem.runs.step_check`) changed its
  stresses by more than :data:`floedem.runs.step_check.STEP_CHECK_THRESHOLD`, in a run that
  chatters for the explicit scheme (:func:`floedem.runs.step_check.check_step`, per scheme): its
  step is past the accuracy limit, where the scheme fails silently (finite, plausible,
  wrong);
- ``above_stable_limit``: its safety factor exceeds 1, the oscillator limit of eq. (10)
  (explicit) or of ``floedem.implicit_time_step`` (implicit);
- ``chatter_flagged`` (explicit: its chatter statistic,
  :func:`floedem.runs.checks.chatter_statistic`, above :data:`floedem.runs.checks.CHATTER_THRESHOLD`)
  and ``slip_flagged`` (implicit: slip reversals above ``floedem.runs.checks.SLIP_THRESHOLD``; an
  absent flag is not set) flag only an experiment that ran without the half-step check
  (``step_check = 0``, and files written before it existed). Both are reported everywhere,
  since they say the failing fraction or the tangential forces are off, but where the check
  ran they cry wolf too often to stop a programme: in the run-time-against-error study the
  slip flag marks 32 of the 153 implicit runs under 0.5% error, at safety factors 0.7 to 1.5
  (docs/implicit.md, "The implicit scheme in the run-time-against-error study";
  docs/choices.md).

By default every product refuses flagged experiments: :func:`check` raises one
:class:`FlaggedRunsError` that lists them (file, kv, ratio, orientation, seed, each flag with
its value) and names the setting that fixes them (:class:`Advice`). With the config's opt-in
``experiments.allow_flagged: true`` they are carried instead, with a
:class:`FlaggedRunsWarning` in the job's log: every point or row that a flagged experiment
contributes to is marked (a ``flagged`` variable or column), and every figure draws
:data:`LABEL` over the flagged points. The run-time-against-error and stability study runs
past the limits on purpose: it marks its flagged runs and never refuses them.

Runs made in memory (the calibration and sensitivity variants) keep one record per
experiment along the dimension ``run`` (:func:`run_records`), read back by :func:`runs_of`.
:func:`flag_table` lists the flags of every experiment file of a programme
(``results/tables/experiment_flags.csv``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping, Optional, Sequence

import numpy as np

from ..data.digests import unsigned_csv
from ..data.io import open_dataset
from ..data.variables import FLAG_RUN
from .checks import CHATTER_THRESHOLD, chatter_statistic

FLAGS = ("step_check_flagged", "chatter_flagged", "above_stable_limit", "slip_flagged")
LABEL = "flagged (time step past its limit)"
ALLOW_KEY = "experiments.allow_flagged"
STABILITY_TABLE = "results/tables/stability.csv"
REBUILD = "`snakemake -j2 benchmarks` rebuilds it"



class FlaggedRunsError(ValueError):
    """Flagged experiments reached a product that refuses them (the message lists them and
    names the setting that fixes them); ``runs`` holds the :class:`FlaggedRun` records."""

    def __init__(self, message: str, runs: Sequence["FlaggedRun"]):
        super().__init__(message)
        self.runs = list(runs)


class UnverifiedStabilityWarning(UserWarning):
    """The stability table is not as floedem wrote it (no digests sidecar, or changed since):
    its limits are left out of the advice."""


class FlaggedRunsWarning(UserWarning):
    """Flagged experiments were carried into a product, marked (``experiments.allow_flagged``)."""


@dataclass(frozen=True)
class FlaggedRun:
    """One experiment and its flags; ``source`` names where it came from (its file)."""

    source: str
    kv: float
    ratio: float
    orientation: str
    seed: int
    safety_factor: float
    chatter: float
    step_check_flagged: int = 0
    chatter_flagged: int = 0
    above_stable_limit: int = 0
    slip_flagged: int = 0
    step_checked: int = 0

    @property
    def flagged(self) -> bool:
        return _flagged(self.step_checked, self.step_check_flagged, self.chatter_flagged,
                        self.above_stable_limit, self.slip_flagged)

    def describe(self) -> str:
        why = []
        if self.step_check_flagged:
            why.append("step_check_flagged = 1 (the stresses changed at half the step, "
                       "floedem.runs.step_check.STEP_CHECK_THRESHOLD)")
        if self.chatter_flagged and not self.step_checked:
            why.append(f"chatter_flagged = 1 (chatter fraction {self.chatter:.3g} > threshold "
                       f"{CHATTER_THRESHOLD:.3g})")
        if self.above_stable_limit:
            why.append(f"above_stable_limit = 1 (safety factor {self.safety_factor:g} > 1, "
                       "eq. (10))")
        if self.slip_flagged and not self.step_checked:
            why.append("slip_flagged = 1 (slip reversals above the implicit scheme's threshold, "
                       "floedem.runs.checks.SLIP_THRESHOLD)")
        return (f"{self.source}: kv = {self.kv:g}, ratio = {self.ratio:g}, orientation "
                f"{self.orientation}, seed {self.seed}: " + "; ".join(why))


def _flagged(step_checked, step_check_flagged, chatter_flagged, above_stable_limit,
             slip_flagged) -> bool:
    """The one rule, for both schemes: the half-step check where it ran (its rule per scheme,
    :func:`floedem.runs.step_check.check_step`), the chatter or slip flag where it did not (an
    explicit experiment has no slip flag, an implicit one no chatter flag); and the stable
    limit."""
    step = step_check_flagged if step_checked else (chatter_flagged or slip_flagged)
    return bool(step or above_stable_limit)


def is_flagged(attrs: Mapping) -> bool:
    """True if an experiment's attributes carry a flag that flags it (absent flags: not set;
    ``step_check`` says whether the half-step check ran)."""
    return _flagged(*(int(attrs.get(name, 0)) for name in ("step_check", *FLAGS)))


def _source(ds, source: Optional[str]) -> str:
    """Where ``ds`` came from: its file (xarray keeps it absolute), relative to the working
    directory where it lies under it, as the workflow names it."""
    if source is not None:
        return str(source)
    file = ds.encoding.get("source")
    if not file:
        return "(in memory)"
    path = Path(file)
    return str(path.relative_to(Path.cwd())) if path.is_relative_to(Path.cwd()) else str(path)


def runs_of(ds, source: Optional[str] = None) -> list:
    """Every experiment of ``ds`` as a :class:`FlaggedRun`: one per record for a dataset with
    :func:`run_records` (dimension ``run``), one for an experiment's dataset (attribute
    ``orientation``), none for a dataset with neither (it recorded no runs)."""
    src = _source(ds, source)
    if "run_chatter_flagged" in ds:
        v = {name: ds[f"run_{name}"].values for name in FLAG_RUN if f"run_{name}" in ds}
        return [FlaggedRun(src, float(v["kv"][k]), float(v["ratio"][k]),
                           str(v["orientation"][k]), int(v["seed"][k]),
                           float(v["safety_factor"][k]), float(v["chatter"][k]),
                           *(int(v[name][k]) if name in v else 0
                             for name in (*FLAGS, "step_checked")))
                for k in range(ds.sizes["run"])]
    a = ds.attrs
    if "orientation" not in a:
        return []
    chatter = chatter_statistic(ds) if "chatter_fraction" in ds else math.nan
    return [FlaggedRun(src, float(a["kv"]), round(float(a["e_v"]) / float(a["e_c"]), 9),
                       str(a["orientation"]), int(a["seed"]), float(a["safety_factor"]),
                       chatter, *(int(a.get(name, 0)) for name in FLAGS),
                       step_checked=int(a.get("step_check", 0)))]


def flagged_runs(datasets: Iterable, sources: Optional[Sequence[str]] = None) -> list:
    """The flagged :class:`FlaggedRun` of every dataset given (experiments or run records)."""
    datasets = list(datasets)
    sources = list(sources) if sources is not None else [None] * len(datasets)
    return [r for ds, s in zip(datasets, sources) for r in runs_of(ds, s) if r.flagged]


TABLE_COLUMNS = ("file", "mu", "kv", "e_v", "ratio", "orientation", "seed", "n_disks",
                 "duration", "interval", "safety_factor", "chatter", *FLAGS, "flagged")


def flag_table(paths: Iterable) -> "pd.DataFrame":  # noqa: F821
    """One row per experiment file (:data:`TABLE_COLUMNS`): where it is, what it ran and at
    which timing, its chatter statistic and its flags."""
    import pandas as pd

    rows = []
    for path in paths:
        ds = open_dataset(path)
        run, = runs_of(ds, str(path))
        a = ds.attrs
        rows.append(dict(file=str(path), mu=float(a["mu"]), kv=run.kv, e_v=float(a["e_v"]),
                         ratio=run.ratio, orientation=run.orientation, seed=run.seed,
                         n_disks=int(a["n_disks"]), duration=float(a["duration"]),
                         interval=float(a["interval"]), safety_factor=run.safety_factor,
                         chatter=run.chatter, **{name: getattr(run, name) for name in FLAGS},
                         flagged=run.flagged))
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def run_records(experiments: Sequence) -> "xr.Dataset":  # noqa: F821
    """One record per experiment dataset (dimension ``run``, variables ``run_<name>`` of
    :data:`floedem.data.variables.FLAG_RUN`) for a product that keeps no experiment files."""
    import xarray as xr

    runs = [r for ds in experiments for r in runs_of(ds, "")]
    data = {}
    for name, var in FLAG_RUN.items():
        values = [getattr(r, name) for r in runs]
        data[f"run_{name}"] = xr.Variable(var.dims, np.array(values, dtype=str if name ==
                                                             "orientation" else None), var.attrs)
    data["run_chatter"].attrs["missing"] = "allowed"
    return xr.Dataset(data)


@dataclass(frozen=True)
class Advice:
    """What fixes a flagged experiment: the safety factor of its kv's entry of
    ``experiments.timing``, lowered under the limits that the stability study measured
    (``results/tables/stability.csv``: ``sf_recommended``, ``sf_accuracy``) where known, else
    under the limit its flags know (1, eq. (10), for ``above_stable_limit``)."""

    timing: tuple = ()                                 # (kv, safety_factor) per entry, in order
    limits: dict = field(default_factory=dict)         # kv -> (sf_accuracy, sf_recommended)
    stability: str = ""                                # the file the limits come from
    indices: tuple = ()                                # each entry's place in the config's list
    unused: str = ""                                   # why a stability table there was not used

    @classmethod
    def from_config(cls, timing: Optional[Sequence[Mapping]] = None,
                    stability=None) -> "Advice":
        """From ``experiments.timing`` and the stability table (where it exists and is as
        floedem wrote it: its digests sidecar, :func:`floedem.data.digests.unsigned_csv`). A
        table that is not (edited, or of a floedem before the digests) is not used: the
        advice says so and why, with a :class:`UnverifiedStabilityWarning`; the advice is
        only words in an error, so it never stops a job."""
        entries = tuple((float(e["kv"]), float(e["safety_factor"])) for e in timing or ())
        indices = tuple(int(e.get("index", k)) for k, e in enumerate(timing or ()))
        limits = {}
        if stability is not None and Path(stability).is_file():
            why = unsigned_csv(stability)
            if why is not None:
                unused = f"{stability} {why}, so its measured limits are not used"
                warnings.warn(f"{unused}: rebuild it ({REBUILD})", UnverifiedStabilityWarning,
                              stacklevel=2)
                return cls(entries, {}, "", indices, unused)
            import pandas as pd

            table = pd.read_csv(stability)
            for row in table.itertuples():
                limits[float(row.kv)] = (float(row.sf_accuracy), float(row.sf_recommended))
        return cls(entries, limits, str(stability) if limits else "", indices)

    def fix(self, kv: float, safety_factor: float, above: bool) -> str:
        """The change that fixes the runs at ``kv`` (run at ``safety_factor``; ``above``: one
        of them is past eq. (10)'s limit)."""
        index = next((k for k, (v, _) in enumerate(self.timing) if math.isclose(v, kv)), None)
        if index is None:
            setting, now = f"the safety_factor of the experiments.timing entry with kv: {kv:g}", \
                safety_factor
        else:
            place = self.indices[index] if self.indices else index
            setting, now = f"experiments.timing[{place}].safety_factor", self.timing[index][1]
        head = f"lower {setting} (kv = {kv:g}, now {now:g})"
        accuracy, recommended = next((lim for v, lim in self.limits.items()
                                      if math.isclose(v, kv)), (math.nan, math.nan))
        measured = f"measured in {self.stability}"
        if math.isfinite(recommended) and recommended < now:
            return (f"{head} to the recommended {recommended:g} (under the accuracy limit "
                    f"{accuracy:g}, {measured})")
        if math.isfinite(accuracy) and accuracy < now:
            return f"{head} under its accuracy limit {accuracy:g} ({measured})"
        if above:
            return (f"{head} under 1, the oscillator limit of eq. (10) (the accuracy limit "
                    f"lies lower: `snakemake -j2 benchmarks` measures it, {STABILITY_TABLE})")
        if math.isfinite(accuracy) or math.isfinite(recommended):
            return (f"{head} below {now:g}: these runs chatter under the measured limits "
                    f"(recommended {recommended:g}, accuracy limit {accuracy:g}, {measured})")
        known = f"({self.unused}; {REBUILD})" if self.unused else \
            f"(`snakemake -j2 benchmarks` measures it, {STABILITY_TABLE})"
        return f"{head} below {now:g}: its accuracy limit is not known here {known}"


def message(runs: Sequence[FlaggedRun], what: str, advice: Optional[Advice] = None) -> str:
    """The error of :func:`check`: every flagged run, then the fix per kv."""
    advice = advice or Advice()
    lines = [f"{what}: {len(runs)} flagged experiment(s), time step past its limit "
             "(docs/model.md section 6):"]
    lines += [f"  - {r.describe()}" for r in runs]
    fixes = []
    for kv in sorted({r.kv for r in runs}):
        at = [r for r in runs if r.kv == kv]
        fixes.append(advice.fix(kv, max(r.safety_factor for r in at),
                                any(r.above_stable_limit for r in at)))
    lines.append("To fix them, " + "; ".join(fixes) + f". Or set {ALLOW_KEY}: true to carry "
                 "them into the products, marked as flagged.")
    return "\n".join(lines)


def check(runs: Iterable[FlaggedRun], allow: bool, what: str,
          advice: Optional[Advice] = None) -> list:
    """Refuse the flagged ``runs`` (:class:`FlaggedRunsError`) unless ``allow``; with
    ``allow``, warn (:class:`FlaggedRunsWarning`) and return them."""
    flagged = [r for r in runs if r.flagged]
    if not flagged:
        return flagged
    if not allow:
        raise FlaggedRunsError(message(flagged, what, advice), flagged)
    warnings.warn(f"{what}: carrying {len(flagged)} flagged experiment(s), marked as flagged "
                  f"({ALLOW_KEY} is true):\n" + "\n".join(f"  - {r.describe()}" for r in flagged),
                  FlaggedRunsWarning, stacklevel=2)
    return flagged


def variant_runs(variants: Mapping, allow: bool, what: str,
                 advice: Optional[Advice] = None) -> dict:
    """:func:`check` the run records of named variant datasets (the calibration's, the
    sensitivity study's); returns name -> True where a run of the variant is flagged."""
    runs = {}
    for name, ds in variants.items():
        file = _source(ds, None) if ds.encoding.get("source") else ""
        runs[name] = runs_of(ds, f"{file}, variant {name}" if file else f"variant {name}")
    check((r for rs in runs.values() for r in rs), allow, what, advice)
    return {name: any(r.flagged for r in rs) for name, rs in runs.items()}
