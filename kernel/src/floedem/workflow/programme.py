"""The meaning of a workflow config (the programme): its check, and the parameters and files
of each job (the one home of the config-to-job helpers that workflow/rules/*.smk bind to the
config).

The check runs before the first job: what the schema (workflow/schemas/config.schema.yaml)
checks is the types; this checks that the numbers are finite, that every interval divides its
duration, that every time asked for lies at an interval end within its run, and that every kv
a run uses has exactly one timing row (``experiments.timing``, the one per-kv table; a study
may override its rows' duration and interval with ``<study>.timing_override``, and the
divergence runs their step and scheme with ``sets.divergence.timing``), and that each
row's scheme and solver setting (:data:`SCHEME_KEYS`) makes sense: the implicit solver's block
on implicit rows only, an explicit row's kv at a number of steps a run can take. The Snakefile
calls :func:`check_programme` right after validating the schema. Each error is one
``ValueError`` naming the key path, e.g. ``experiments.timing[1].interval``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import PurePath
from typing import Optional

from ..studies.calibration import variant_name, variant_preparation
from ..core import (CONSTANTS, EXPLICIT, IMPLICIT, Phase, SolverSettings, State, time_step,
                    whole_multiple)
from ..runs.experiment import Experiment
from ..runs.samples import Preparation, compaction_friction, sample_name, source_keys
from ..core.numbers import is_finite, is_real
from ..studies.limit import LimitStudy
from .memory import check_cell

# A timing row's optional scheme and implicit solver setting (a solver: block of
# floedem.core.SolverSettings; defaults its own, docs/implicit.md): the keys an experiment
# takes from its kv's row besides the duration, interval and safety factor.
SCHEME_KEYS = ("scheme", "solver")

# Most steps one explicit experiment of a programme may take: a kv past it belongs to the
# implicit scheme (at 5.7e7 particle-steps/s, 1e9 steps of 1000 disks are about 5 hours).
MAX_EXPLICIT_STEPS = 10**9

# The largest seed a config or the command line may give (the schema's definitions.seed):
# one that every file can store, in 32 bits as in 64.
MAX_SEED = 2**31 - 1


def check_programme(config: dict, memory_mb: Optional[float] = None) -> None:
    """Raise ``ValueError`` naming the first key whose value makes no sense; ``memory_mb``:
    the memory a job on a cell gets (:func:`floedem.workflow.memory.job_memory_mb`; None:
    this machine's)."""
    _check_finite(config, "")
    _check_preparation(config)
    check_cell(2 * int(config["preparation"]["n_disks"]), f"preparation.n_disks = "
               f"{config['preparation']['n_disks']!r} (the doubled cell of sets.size_check)",
               memory_mb)
    _check_file_names(config)
    _check_calibration(config["calibration"])
    if "limit" in config:
        _check_limit(config)
    timing = _timing_rows(config["experiments"]["timing"], "experiments.timing")
    for k, row in enumerate(config["experiments"]["timing"]):
        _check_scheme(row, f"experiments.timing[{k}]", config["constants"])
    sets = config["sets"]
    for name in ("friction", "damping"):
        for k, kv in enumerate(sets[name]["kv"]):
            configured_row(timing, kv, f"sets.{name}.kv[{k}]", "experiments.timing")
    for key in ("sets.divergence.kv", "sets.size_check.kv", "figure1.kv", "calibration.kv"):
        section, _, leaf = key.rpartition(".")
        configured_row(timing, _get(config, section)[leaf], key, "experiments.timing")

    div = sets["divergence"]
    row = timing[float(div["kv"])]
    if "timing" in div:
        _check_scheme(timing_row(config, div["kv"], kind="divergence"), "sets.divergence.timing",
                      config["constants"])
    for k, t in enumerate(div["times"]):
        _check_interval_end(t, row, f"sets.divergence.times[{k}]", "sets.divergence.kv")
    fig = config["figure1"]
    row = timing[float(fig["kv"])]
    if not 0 <= fig["time"] <= row["duration"]:
        raise ValueError(f"figure1.time = {fig['time']!r} s lies beyond the run: the duration "
                         f"for figure1.kv = {fig['kv']!r} is {row['duration']!r} s")

    conv = config["convergence"]
    for k, kv in enumerate(conv["kv"]):
        configured_row(timing, kv, f"convergence.kv[{k}]", "experiments.timing")
    implicit = conv.get("implicit") or {}
    for k, kv in enumerate(implicit.get("kv", [])):
        if float(kv) not in {float(v) for v in conv["kv"]}:
            raise ValueError(f"convergence.implicit.kv[{k}] = {kv!r} is not one of convergence.kv "
                             f"{conv['kv']!r}: an implicit case is measured against the explicit "
                             f"case of its kv")
    solvers = []
    for k, block in enumerate(implicit.get("solvers", [])):
        key = f"convergence.implicit.solvers[{k}]"  # a solver: block, or {solver, safety_factors}
        s = (_solver(block["solver"], f"{key}.solver") if "safety_factors" in block
             else _solver(block, key))
        if s in solvers:
            raise ValueError(f"convergence.implicit.solvers[{k}] = {block!r} repeats an earlier "
                             f"setting")
        solvers.append(s)
    overrides = conv.get("timing_override", [])
    for k, over in enumerate(overrides):
        key = f"convergence.timing_override[{k}]"
        if float(over["kv"]) not in {float(kv) for kv in conv["kv"]}:
            raise ValueError(f"{key}.kv = {over['kv']!r} is not one of convergence.kv "
                             f"{conv['kv']!r}")
        if any(float(o["kv"]) == float(over["kv"]) for o in overrides[:k]):
            raise ValueError(f"{key}.kv = {over['kv']!r} repeats the kv of an earlier row: "
                             f"one row per kv")
        row = timing_row(config, over["kv"], "convergence")
        if not whole_multiple(row["duration"], row["interval"]):
            raise ValueError(f"{key}.interval = {row['interval']!r} s does not divide the "
                             f"duration {row['duration']!r} s of kv = {over['kv']!r} a whole "
                             f"number of times")


def _check_file_names(config: dict) -> None:
    """Values that name files (:func:`fmt`, :func:`variant_name`) each name their own: 0.5 and
    0.50000001 name one file, and the second experiment would be found only at aggregation;
    a divergence rate that is also a sweep rate names a sweep run's file."""
    sets = config["sets"]
    lists = {f"sets.{s}.{k}": sets[s][k] for s in ("friction", "damping") for k in ("mu", "kv")}
    lists.update({"experiments.e_v": config["experiments"]["e_v"],
                  "sets.divergence.e_v": sets["divergence"]["e_v"]})
    for key, values in lists.items():
        distinct_names(key, values, fmt)
    cal = config["calibration"]
    distinct_names("calibration.stop_pressure", cal["stop_pressure"],
                    lambda v: variant_name("stop_pressure", v))
    for name, values in cal["sensitivity"].items():
        distinct_names(f"calibration.sensitivity.{name}", values, lambda v: variant_name(name, v))
    sweep = {fmt(e) for e in config["experiments"]["e_v"]}
    for k, e in enumerate(sets["divergence"]["e_v"]):
        if fmt(e) in sweep:
            raise ValueError(f"sets.divergence.e_v[{k}] = {e!r} is also a sweep rate "
                             f"(experiments.e_v {config['experiments']['e_v']!r}): the divergence "
                             f"set takes the sweep runs at its mu and kv already; remove it")


def distinct_names(key: str, values: list, name) -> None:
    """Refuse two entries of ``values`` (the config's ``key``) whose file name, ``name(v)``, is
    the same."""
    seen = {}
    for k, v in enumerate(values):
        if name(v) in seen:
            j = seen[name(v)]
            raise ValueError(f"{key}[{k}] = {v!r} names the same file as {key}[{j}] = "
                             f"{values[j]!r} ({name(v)!r}): give each value once, apart by more "
                             f"than the file name's 6 significant digits")
        seen[name(v)] = k


def _check_calibration(cal: dict) -> None:
    """The fit's points as :func:`floedem.studies.calibration.fit_root` will count them after
    the scan has run; the result's path inside the project (the calibrate rule writes it)."""
    result = PurePath(cal["result"])
    if result.is_absolute() or ".." in result.parts or not result.parts:
        raise ValueError(f"calibration.result = {cal['result']!r} is not a path inside the "
                         f"project: give one relative to it without '..' (the default: "
                         f"results/calibration/calibration.csv)")
    n = len({variant_name("stop_pressure", v) for v in cal["stop_pressure"]})
    if n <= cal["fit_degree"]:
        raise ValueError(f"calibration.fit_degree = {cal['fit_degree']!r} needs more than "
                         f"{cal['fit_degree']} distinct calibration.stop_pressure values, the "
                         f"scan has {n}: lower the degree or scan more values")


def _check_limit(config: dict) -> None:
    """The limit study as its jobs will build it, and its intervals dividing its durations."""
    limit = config["limit"]
    for key in ("duration", "long_duration"):
        if not whole_multiple(limit[key], limit["interval"]):
            raise ValueError(f"limit.interval = {limit['interval']!r} s does not divide "
                             f"limit.{key} = {limit[key]!r} s a whole number of times")
    bench = limit.get("benchmark", {})
    if "interval" in bench and not whole_multiple(bench.get("duration", limit["duration"]),
                                                  bench["interval"]):
        raise ValueError(f"limit.benchmark.interval = {bench['interval']!r} s does not divide "
                         f"its duration {bench.get('duration', limit['duration'])!r} s")
    section = {k: v for k, v in limit.items() if k != "benchmark"}
    e_c = float(config["experiments"]["e_c"])
    LimitStudy.from_config(section, [float(e) / e_c for e in config["experiments"]["e_v"]], e_c,
                           config["constants"])


def _get(config: dict, dotted: str):
    for key in dotted.split("."):
        config = config[key]
    return config


def _check_finite(node, path: str) -> None:
    """Every number finite: NaN passes the schema's bounds (every comparison with NaN is
    false), and an infinite kv would need an implicit scheme. The one exception: an infinite
    ``solver.fail_factor`` (``.inf``, the solver never fails: a fixed number of sweeps)."""
    if is_real(node) and math.isinf(node) and node > 0 and path.endswith("solver.fail_factor"):
        return
    if isinstance(node, dict):
        for key, value in node.items():
            _check_finite(value, f"{path}.{key}" if path else str(key))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            _check_finite(value, f"{path}[{k}]")
    elif is_real(node) and not is_finite(node):
        why = ""
        if math.isinf(node) and path.rpartition(".")[2].startswith("kv"):
            why = (": kv = inf is a limit, not a run (the explicit step shrinks as kv grows; "
                   "the implicit scheme's problem becomes singular, docs/implicit.md): run a "
                   "large finite kv with scheme: implicit")
        raise ValueError(f"{path} must be a finite number, got {node!r}{why}")


def _timing_rows(rows: list, path: str) -> dict:
    """kv -> row, each row's interval dividing its duration, each kv once."""
    out = {}
    for k, row in enumerate(rows):
        kv = float(row["kv"])
        if kv in out:
            raise ValueError(f"{path}[{k}].kv = {row['kv']!r} repeats the kv of an earlier row: "
                             f"one row per kv")
        if not whole_multiple(row["duration"], row["interval"]):
            raise ValueError(f"{path}[{k}].interval = {row['interval']!r} s does not divide "
                             f"{path}[{k}].duration = {row['duration']!r} s a whole number of times")
        out[kv] = row
    return out


def _check_scheme(row: dict, path: str, constants: dict) -> None:
    """A row's scheme and solver setting: the ``solver:`` block only on an implicit row,
    checked as :class:`floedem.core.SolverSettings` checks it (naming the key);
    an explicit row's kv at a step count a run can take (eq. 10 for the smallest disk of
    eq. 9, d = <d> / sqrt(2))."""
    scheme = row.get("scheme", EXPLICIT)
    if scheme not in (EXPLICIT, IMPLICIT):
        raise ValueError(f"{path}.scheme must be {EXPLICIT!r} or {IMPLICIT!r}, got {scheme!r}")
    if scheme == EXPLICIT and "solver" in row:
        raise ValueError(f"{path}.solver = {row['solver']!r} is a setting of the implicit solver, "
                         f"but the row's scheme is explicit: remove it or set {path}.scheme: "
                         f"implicit")
    _solver(row.get("solver"), f"{path}.solver")
    mean_d = float(constants.get("mean_diameter", CONSTANTS.mean_diameter))
    r = 0.5 * mean_d / math.sqrt(2.0)
    state = State.from_disks([[0.0, 0.0], [4 * r, 4 * r]], [r, r], [8 * r, 8 * r],
                             rho=float(constants.get("rho", CONSTANTS.rho)))
    fields = dict(duration=float(row["duration"]), interval=float(row["interval"]),
                  kv=float(row["kv"]), safety_factor=float(row["safety_factor"]),
                  ks=float(constants.get("ks", CONSTANTS.ks)),
                  pstar=float(constants.get("pstar", CONSTANTS.pstar)),
                  **scheme_settings(row))
    try:
        dt, _, per_interval, n_intervals = time_step(state, Phase(**fields))
    except ValueError as e:
        raise ValueError(f"{path}.kv = {row['kv']!r}: {e}") from None
    if scheme == EXPLICIT and per_interval * n_intervals > MAX_EXPLICIT_STEPS:
        raise ValueError(f"{path}.kv = {row['kv']!r} needs about {per_interval * n_intervals:.3g} "
                         f"explicit steps of {dt:.3g} s (eq. 10) for the duration "
                         f"{row['duration']!r} s, more than {MAX_EXPLICIT_STEPS:.0e}: set "
                         f"{path}.scheme: implicit (its step does not shrink with kv)")


def configured_row(timing: dict, kv, key: str, table: str) -> dict:
    """kv's row of ``timing`` (kv -> row); a kv without one is refused naming ``key``."""
    if float(kv) not in timing:
        raise ValueError(f"{key} = {kv!r} has no row in {table} (rows for kv = "
                         f"{sorted(timing)})")
    return timing[float(kv)]


def _check_interval_end(t, row: dict, key: str, kv_key: str) -> None:
    dt = row["interval"]
    if not (whole_multiple(t, dt) and round(t / dt) <= round(row["duration"] / dt)):
        raise ValueError(f"{key} = {t!r} s is not the end of an averaging interval of the runs at "
                         f"{kv_key} = {row['kv']!r} (interval {dt!r} s, duration "
                         f"{row['duration']!r} s)")


def _check_preparation(config: dict) -> None:
    """The preparation as the workflow builds it (with the shared constants), and every
    calibration variant of it."""
    base = {**config["preparation"], **config["constants"]}
    Preparation.from_config(base)
    cal = config["calibration"]
    variants = [(f"calibration.stop_pressure[{k}]", "stop_pressure", v)
                for k, v in enumerate(cal["stop_pressure"])]
    variants += [(f"calibration.sensitivity.{key}[{k}]", key, v)
                 for key, values in cal["sensitivity"].items() for k, v in enumerate(values)]
    for path, key, value in variants:
        try:
            Preparation.from_config(variant_preparation(base, variant_name(key, value)))
        except ValueError as e:
            raise ValueError(f"{path} = {value!r}: {e}") from None


# --------------------------------------------------------------------------------------
# the jobs: what each rule's params, inputs and outputs are, from the config
# --------------------------------------------------------------------------------------

def fmt(value) -> str:
    """Numbers in file names: 0.5 -> '0.5', 100.0 -> '100', -0.02 -> '-0.02'."""
    return f"{float(value):g}"


def timing_row(config: dict, kv, study: Optional[str] = None, kind: str = "sweep") -> dict:
    """kv's row of ``experiments.timing`` (duration, interval, safety_factor, and optionally
    the scheme and solver setting, :func:`scheme_settings`); for a study
    (``convergence``), with the duration and interval of its ``timing_override`` row for kv
    where it has one; for the divergence runs (``kind``), with ``sets.divergence.timing``
    over it (their own safety factor, scheme and solver: a scheme named there comes with its
    own solver block or the defaults, never the row's)."""
    row = next((r for r in config["experiments"]["timing"] if float(r["kv"]) == float(kv)), None)
    if row is None:
        raise ValueError(f"experiments.timing has no entry for kv = {kv}")
    if study is not None:
        for over in config[study].get("timing_override", []):
            if float(over["kv"]) == float(kv):
                row = {**row, **over}
    if kind == "divergence":
        row = over_row(row, config["sets"]["divergence"].get("timing", {}))
    return row


def over_row(row: dict, over: dict) -> dict:
    """A timing row with a set's own ``timing`` over it (safety factor, scheme, solver): a
    scheme named there comes with its own solver block or the defaults, never the row's."""
    if "scheme" in over:
        row = {k: v for k, v in row.items() if k != "solver"}
    return {**row, **over}


def scheme_settings(row: dict) -> dict:
    """The scheme and solver fields (:data:`SCHEME_KEYS`) an experiment takes from its
    timing row: none for an explicit row (the Experiment's defaults are the explicit scheme,
    so an explicit job's params stay as they were); for an implicit row the scheme and every
    solver setting, the row's ``solver:`` block or :class:`floedem.core.SolverSettings`' own
    default, as plain values."""
    if row.get("scheme", EXPLICIT) == EXPLICIT:
        return {}
    return dict(scheme=IMPLICIT, solver=dataclasses.asdict(SolverSettings.of(row.get("solver"))))


def _solver(block, path: str) -> SolverSettings:
    """The SolverSettings of a config's ``solver:`` block (None: the defaults), checked as
    the kernel's Python face checks it; errors name the key path."""
    try:
        solver = SolverSettings.of(block)
        solver.validate()
    except (TypeError, ValueError) as e:  # "solver.<field> ..." -> "<path>.<field> ..."
        msg = str(e)
        raise ValueError(f"{path}.{msg.removeprefix('solver.')}" if msg.startswith("solver.")
                         else f"{path}: {msg}") from None
    return solver


def timing(config: dict, kv, kind: str = "sweep") -> dict:
    """The timing of kv's experiments of a kind, sweep or divergence (:func:`timing_row`)."""
    return timing_row(config, kv, kind=kind)


def job_threads(config: dict, wildcards) -> int:
    """The threads of a job that runs a cell of ``wildcards.n`` disks (config ``threads``):
    ``large`` from ``from_disks`` disks on, else one (Phase.threads: the same bits on any
    count)."""
    t = config["threads"]
    return int(t["large"]) if int(wildcards.n) >= int(t["from_disks"]) else 1


def n_disks(config: dict, size: str = "normal") -> int:
    n = config["preparation"]["n_disks"]
    return 2 * n if size == "doubled" else n


def preparation_config(config: dict, **changes) -> dict:
    """The preparation section with the constants it shares (mean diameter, rho, ks, P*):
    the keys of :class:`floedem.runs.samples.Preparation`."""
    return {**config["preparation"], **config["constants"], **changes}


def preparation(config: dict, **changes) -> Preparation:
    return Preparation.from_config(preparation_config(config, **changes))


def stage_preparation(config: dict, stage: str, wildcards) -> dict:
    """The preparation parameters of one stage and the stages before it (which the identity
    check compares with its source; a changed parameter reruns only the stages from the first
    that uses it)."""
    prep = preparation(config, n_disks=int(wildcards.n))
    return {k: getattr(prep, k) for k in source_keys(stage, prep)}


def sample_path(config: dict, stage: str, mu, n, seed) -> str:
    """A stage's file for the sample of friction mu: the fill carries no mu, the compaction
    its own friction (compaction_friction), the relaxation the sample's mu."""
    key = dict(fill=None, relax=float(mu),
               compact=compaction_friction(preparation(config), float(mu)))
    return f"results/samples/{stage}/{sample_name(key[stage], int(n), int(seed))}"


def compacted_sample(config: dict, wildcards) -> str:
    return sample_path(config, "compact", wildcards.mu, wildcards.n, wildcards.seed)


def ordered(node):
    """A config node with every mapping's keys in sorted order, nested ones and those of a
    list's rows too: a param compares by its text, and a config written back by a tool (a
    YAML dumper sorts the keys) may order them otherwise."""
    if isinstance(node, dict):
        return {k: ordered(node[k]) for k in sorted(node)}
    return [ordered(x) for x in node] if isinstance(node, list) else node


def flag_policy(config: dict, kvs=None) -> dict:
    """What a product does with flagged experiments (floedem.runs.flags): refuse them unless
    experiments.allow_flagged; the timing and the stability table name the fix. Of the timing
    rows only what the advice reads (their place in the list, kv and safety factor), and with
    ``kvs`` only the rows of those kvs: a param compares by its text, so a product reruns when
    the advice for its own runs changes, not when another kv's row or a solver block does."""
    rows = [dict(index=k, kv=float(row["kv"]), safety_factor=float(row["safety_factor"]))
            for k, row in enumerate(config["experiments"]["timing"])]
    if kvs is not None:
        wanted = {float(kv) for kv in kvs}
        rows = [row for row in rows if row["kv"] in wanted]
    return dict(allow=bool(config["experiments"]["allow_flagged"]), timing=rows,
                stability="results/tables/stability.csv")


def floats(value) -> list:
    """A config value that is a list or one number, as a list of floats."""
    return [float(v) for v in value] if isinstance(value, (list, tuple)) else [float(value)]


def set_kvs(config: dict, name: str) -> list:
    """The kvs of a set's runs (``sets.<name>.kv``, a list or one value)."""
    return floats(config["sets"][name]["kv"])


def rates(config: dict, kind: str) -> list:
    """The variable rates of a kind of run, as they appear in file names."""
    e_v = config["experiments"]["e_v"] if kind == "sweep" else config["sets"]["divergence"]["e_v"]
    return [fmt(e) for e in e_v]


def run_dir(kind: str, mu, kv, n, seed) -> str:
    return f"results/experiments/{kind}/mu{fmt(mu)}_kv{fmt(kv)}_N{n}_seed{seed}"


def run_files(config: dict, kind: str, mu, kv, n, seed) -> list:
    d = run_dir(kind, mu, kv, n, seed)
    return [f"{d}/ev{ev}_{o}.nc" for ev in rates(config, kind)
            for o in config["experiments"]["orientations"]]


# The Experiment fields a job's params name (besides those it changes): the configured ones;
# the scheme and solver setting (SCHEME_KEYS) only where the scheme is implicit, so that an
# explicit job's params (and whether it reruns) do not depend on them.
EXPERIMENT_KEYS = ("mu", "kv", "e_c", "e_v", "orientation", "duration", "interval",
                   "safety_factor", "margin", "ks", "pstar")


def experiment(config: dict, mu, kv, e_v, orientation: str, kind: str = "sweep",
               **changes) -> Experiment:
    """The experiment of a workflow config at (mu, kv, e_v, orientation): e_c and the
    margin of ``experiments``, the duration, interval, safety factor, scheme and solver
    setting of kv's row of ``experiments.timing`` (:func:`scheme_settings`; for the
    divergence runs, ``kind``, with ``sets.divergence.timing`` over it), ks and P* of
    ``constants``; ``changes`` replace any of them."""
    t = timing(config, kv, kind)
    constants = config["constants"]
    fields = dict(mu=float(mu), kv=float(kv), e_c=float(config["experiments"]["e_c"]),
                  e_v=float(e_v), orientation=orientation, duration=float(t["duration"]),
                  interval=float(t["interval"]), safety_factor=float(t["safety_factor"]),
                  margin=float(config["experiments"]["margin"]),
                  ks=float(constants["ks"]), pstar=float(constants["pstar"]),
                  **scheme_settings(t))
    return Experiment(**{**fields, **changes})


def experiment_job(config: dict, mu, kv, e_v, orientation: str, kind: str = "sweep",
                   **changes) -> dict:
    """One experiment's params (:func:`experiment`): the configured fields and the changed
    ones, as plain values (``Experiment(**job)``)."""
    exp = experiment(config, mu, kv, e_v, orientation, kind, **changes)
    scheme = SCHEME_KEYS if exp.scheme != EXPLICIT else ()
    job = {k: getattr(exp, k) for k in (*EXPERIMENT_KEYS, *scheme, *changes)}
    if "solver" in job:
        job["solver"] = dataclasses.asdict(job["solver"])
    return job


# the intervals at whose last step a sweep or divergence run stores its contacts (the first and
# the last: claim 10's network, the failing contacts by orientation; docs/claims.md)
RECORD_INTERVALS = (0, -1)


def experiment_runs(config: dict, kind: str, wildcards) -> list:
    """One job runs every rate and orientation of one sample and kv (per-job overhead), each
    storing its contacts at the ends of :data:`RECORD_INTERVALS`."""
    size = "doubled" if int(wildcards.n) == n_disks(config, "doubled") else "normal"
    return [experiment_job(config, wildcards.mu, wildcards.kv, ev, o, kind, size=size,
                           record_intervals=RECORD_INTERVALS)
            for ev in rates(config, kind) for o in config["experiments"]["orientations"]]


def set_experiments(config: dict, set_name: str) -> list:
    """Every experiment file a set's yield curves are assembled from."""
    seeds = config["samples"]["seeds"]
    s = config["sets"][set_name]
    files = []
    if set_name in ("friction", "damping"):
        for mu in s["mu"]:
            for kv in s["kv"]:
                for seed in seeds:
                    files += run_files(config, "sweep", mu, kv, n_disks(config), seed)
    elif set_name == "divergence":
        for seed in seeds:
            for kind in ("sweep", "divergence"):
                files += run_files(config, kind, s["mu"], s["kv"], n_disks(config), seed)
    else:  # size_check: the normal and the doubled cell
        for size in ("normal", "doubled"):
            for seed in seeds:
                files += run_files(config, "sweep", s["mu"], s["kv"], n_disks(config, size), seed)
    return files


def figure1_sample(config: dict) -> str:
    f = config["figure1"]
    return sample_path(config, "relax", f["mu"], n_disks(config), f["seed"])


def figure1_run(config: dict) -> dict:
    f = config["figure1"]
    return experiment_job(config, f["mu"], f["kv"], f["e_v"], f["orientation"],
                          snapshot_times=(float(f["time"]),))


def calibration_scan(config: dict) -> list:
    return [variant_name("stop_pressure", v) for v in config["calibration"]["stop_pressure"]]


def calibration_defaults(config: dict) -> str:
    """The variant of the defaults themselves: the config's own stop_pressure."""
    return variant_name("stop_pressure", config["preparation"]["stop_pressure"])


def sensitivity_parameters(config: dict) -> list:
    """The parameters ``calibration.sensitivity`` varies, in Preparation's field order: a
    param compares by its text, and a config written back by a tool may order the keys
    otherwise (Snakemake's merge keeps the overlay's order)."""
    given = config["calibration"]["sensitivity"]
    return [f.name for f in dataclasses.fields(Preparation) if f.name in given]


def calibration_sensitivity(config: dict) -> list:
    given = config["calibration"]["sensitivity"]
    return [variant_name(k, v) for k in sensitivity_parameters(config) for v in given[k]]


def calibration_variants(config: dict) -> list:
    """Every variant the calibration runs before its fit (each once)."""
    return list(dict.fromkeys([*calibration_scan(config), calibration_defaults(config),
                               *calibration_sensitivity(config)]))


def calibration_roles(config: dict) -> dict:
    return dict(scan=calibration_scan(config), defaults=[calibration_defaults(config)],
                sensitivity=calibration_sensitivity(config))


def calibration_variant(config: dict, wildcards) -> dict:
    """The preparation of one calibration variant: the defaults with one parameter changed."""
    return dict(prep=variant_preparation(preparation_config(config), wildcards.variant),
                mu=float(config["calibration"]["mu"]), seeds=config["samples"]["seeds"])


def calibration_defaults_values(config: dict) -> dict:
    """Each varied parameter's default (None: the sample's own friction), for the figure."""
    prep = preparation(config)
    return {k: getattr(prep, k) for k in sensitivity_parameters(config)}


def calibration_experiment(config: dict, wildcards) -> dict:
    """Pure shear at the calibration's mu and kv (run_variant runs both orientations)."""
    c = config["calibration"]
    return experiment_job(config, c["mu"], c["kv"], -float(config["experiments"]["e_c"]), "x")
