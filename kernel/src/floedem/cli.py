"""Command line: ``floedem prepare`` (one sample stage), ``floedem experiment`` (one run) and
``floedem overhead``, writing the same netCDF files as the workflow. The options of
``experiment`` are the fields of :class:`floedem.runs.experiment.Experiment` (:func:`experiment_options`)."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import logging
import math
import os
import sys
import time
import typing
from pathlib import Path


from .data import io
from .runs import samples
from .runs.experiment import ORIENTATIONS, Experiment
from .core import IMPLICIT, SCHEMES, SolverSettings
from .core.phase import validate_threads


def _log(msg: str) -> None:
    print(f"{time.strftime('%H:%M:%S')} {msg}", flush=True)


def _refuse_output_over_input(output, **inputs) -> None:
    """An output that is one of the inputs (by another name, a symlink or a hard link too)
    would replace it: refused before any work."""
    for option, path in inputs.items():
        if path is None:
            continue
        if Path(output).resolve() == Path(path).resolve() or (
                os.path.exists(output) and os.path.exists(path) and os.path.samefile(output, path)):
            raise ValueError(f"--output {output} is the input --{option} {path}: choose another "
                             f"output path")


def _refuse_other_than_files(**inputs) -> None:
    """An input that is not a regular file (a FIFO would block the read for ever, a folder
    would fail deep in netCDF) is refused before any work."""
    for option, path in inputs.items():
        if path is not None and os.path.exists(path) and not os.path.isfile(path):
            raise ValueError(f"--{option} {path} is not a regular file")


def parse_setting(setting: str) -> tuple:
    """``KEY=VALUE`` of ``--set``, the value read as the type of the preparation parameter
    (floedem.runs.samples.Preparation): YAML would read 1e6 as a string (it wants 1.0e+6)."""
    key, eq, text = setting.partition("=")
    types = typing.get_type_hints(samples.Preparation)
    if not eq or key not in types:
        raise ValueError(f"--set {setting!r}: expected KEY=VALUE with KEY a preparation "
                         f"parameter ({', '.join(types)})")
    optional = type(None) in typing.get_args(types[key])
    if optional and text.strip().lower() in ("null", "none", "~"):
        return key, None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"--set {key}={text}: not a number") from None
    if types[key] is int:
        if not value.is_integer():
            raise ValueError(f"--set {key}={text}: not an integer")
        value = int(value)
    return key, value


def prepare_parser(ap: argparse.ArgumentParser) -> None:
    ap.description = (
        "Make one stage of a sample: fill (loose), compact (elastic, to the densest state) or "
        "relax (viscous-plastic, to rest). Preparation parameters come from the 'preparation' "
        "and 'constants' sections of a config file, overridden by --set key=value.")
    ap.add_argument("stage", choices=samples.STAGES)
    ap.add_argument("--mu", type=float, default=None, help=(
        "friction coefficient of the sample: needed by relax, and by compact only when "
        "compaction_mu is null (compacting with the sample's own friction); fill and the "
        "default frictionless compaction do not use it"))
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--config", help="YAML file with a 'preparation' section")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override one preparation parameter (repeatable)")
    ap.add_argument("--input", help="the previous stage's sample (compact, relax)")
    ap.add_argument("--output", required=True)
    ap.add_argument("--threads", type=int, default=1, help=HELP["threads"])


def prepare(a: argparse.Namespace) -> int:
    _refuse_output_over_input(a.output, input=a.input, config=a.config)
    _refuse_other_than_files(input=a.input, config=a.config)
    if a.mu is not None and not (math.isfinite(a.mu) and a.mu >= 0):
        raise ValueError(f"--mu (friction) must be a finite number >= 0, got {a.mu!r}")
    from .workflow import config_file
    from .workflow.programme import MAX_SEED, preparation_config

    if not 0 <= a.seed <= MAX_SEED:
        raise ValueError(f"--seed must be an integer from 0 to {MAX_SEED}, got {a.seed!r}")
    validate_threads(a.threads)
    cfg = {}
    if a.config:
        try:
            doc = config_file.load_mapping(a.config)
        except ValueError as e:
            raise ValueError(f"--config {e}") from None
        try:  # a partial config: its preparation and constants as the workflow's schema has them
            config_file.validate(doc, sections=("preparation", "constants"))
        except ValueError as e:
            raise ValueError(f"--config {a.config}: {e}") from None
        # as the workflow does: the preparation section with the constants it shares
        cfg = preparation_config({"preparation": {}, "constants": {}, **doc})
    for setting in a.set:
        key, value = parse_setting(setting)
        cfg[key] = value
    prep = samples.Preparation.from_config(cfg)
    source = io.read_sample(a.input) if a.input else None
    sample = samples.prepare_stage(a.stage, prep, a.mu, a.seed, source, a.threads)
    # its inputs recorded with their digests, as the workflow's jobs record theirs
    io.write_sample(sample, a.output, inputs=[p for p in (a.input, a.config) if p])
    _log(f"wrote {a.output}")
    return 0


# Experiment fields with no option: the workflow's labels of a run.
HIDDEN_FIELDS = ("set", "size", "model", "record_intervals")  # model: the readings of the
# sensitivity study only; record_intervals: the workflow's contact records
# An option named otherwise than its field.
OPTION_NAMES = {"snapshot_times": "--snapshot"}
CHOICES = {"orientation": ORIENTATIONS, "scheme": SCHEMES}
HELP = {
    "mu": "friction (default: the sample's)",
    "snapshot_times": "record the contact network at this time (s; repeatable)",
    "scheme": ("time scheme of the normal force: explicit (the step bound by kv, eq. 10) or "
               "implicit (the force at the velocity it produces; the step bound by the "
               "tangential spring, floedem.implicit_time_step)"),
    "solver_tolerance": "implicit solve: residual that ends the sweeps, in units of P*",
    "solver_max_sweeps": "implicit solve: most projected Gauss-Seidel sweeps per step",
    "solver_relaxation": "implicit solve: over-relaxation factor, in (0, 2)",
    "solver_fail_factor": ("implicit solve: fail where the residual ends above this many "
                           "tolerances (inf: never, for a fixed number of sweeps)"),
    "solver_tangential": ("implicit scheme: the tangential force lagged (explicit spring, the "
                          "step bound by it) or implicit (solved with the normal force; the "
                          "step bound by accuracy only, docs/implicit.md)"),
    "solver_tangential_relaxation": ("implicit solve: over-relaxation of the implicit "
                                     "tangential row alone, in (0, 2); 0: the relaxation's"),
    "solver_tangential_theta": ("implicit solve: weight of the new velocity in the implicit "
                                "tangential spring, in [0.5, 1] (1: backward Euler, 0.5: "
                                "the trapezoidal rule)"),
    "step_check": "the half-step check of the final state (floedem.runs.step_check)",
    "threads": ("threads of the kernel (the same bits on any count; a cell uses at most one "
                "a 256 disks)"),
}


def option_name(field: str) -> str:
    return OPTION_NAMES.get(field, "--" + field.replace("_", "-"))


def experiment_options(ap: argparse.ArgumentParser) -> None:
    """One option per public field of :class:`~floedem.runs.experiment.Experiment`, typed and
    defaulted as the field (``--mu`` defaults to the sample's friction); the solver's fields
    as ``--solver-<field>`` (:class:`~floedem.core.SolverSettings`)."""
    types = typing.get_type_hints(Experiment)
    for f in dataclasses.fields(Experiment):
        if f.name in HIDDEN_FIELDS:
            continue
        if f.name == "solver":
            solver_types = typing.get_type_hints(SolverSettings)
            for g in dataclasses.fields(SolverSettings):
                name = f"solver_{g.name}"
                kind = solver_types[g.name]
                choices = typing.get_args(kind) or None  # (a Literal: its choices)
                ap.add_argument(option_name(name), dest=name, help=HELP.get(name),
                                type=str if choices else kind, choices=choices,
                                default=g.default)
            continue
        kw = dict(dest=f.name, help=HELP.get(f.name), choices=CHOICES.get(f.name))
        if f.name == "snapshot_times":
            kw.update(type=float, action="append", default=[])
        elif types[f.name] is bool:
            kw.update(action=argparse.BooleanOptionalAction, default=f.default)
        else:
            kind = str if f.name == "scheme" else types[f.name]  # (a Literal: its choices)
            kw.update(type=kind, default=None if f.name == "mu" else f.default)
        ap.add_argument(option_name(f.name), **kw)


def experiment_parser(ap: argparse.ArgumentParser) -> None:
    ap.description = (
        "Run one experiment from a relaxed sample: constant rate e_c on one axis, e_v on the "
        "other (1/s, convergence positive), viscous-plastic contacts.")
    ap.add_argument("--sample", required=True, help="relaxed sample (netCDF)")
    ap.add_argument("--output", required=True)
    experiment_options(ap)


def experiment(a: argparse.Namespace) -> int:
    from .runs.experiment import run_experiment  # (xarray: not needed by prepare)

    _refuse_output_over_input(a.output, sample=a.sample)
    _refuse_other_than_files(sample=a.sample)
    if not a.kv > 0:  # as the config's schema: the explicit step needs a finite kv > 0
        raise ValueError(f"--kv (viscosity) must be a number > 0, got {a.kv!r}")
    sample = io.read_sample(a.sample)
    fields = {f.name: getattr(a, f.name) for f in dataclasses.fields(Experiment)
              if f.name not in (*HIDDEN_FIELDS, "solver")}
    fields["solver"] = SolverSettings(**{g: getattr(a, f"solver_{g}") for g in SolverSettings.names()})
    fields["snapshot_times"] = tuple(fields["snapshot_times"])
    if sample.attrs.get("stage") != "relax":
        raise ValueError(f"--sample {a.sample} is a {sample.attrs.get('stage')!r}-stage sample: "
                         f"an experiment starts from a relaxed one (floedem prepare relax)")
    if fields["mu"] is None:
        fields["mu"] = float(sample.attrs["mu"])
    exp = Experiment(**fields)
    _refuse_too_many_steps(sample, exp)
    ds = run_experiment(sample, exp, progress=_log, sample_file=a.sample)
    io.write_atomic(ds, a.output, inputs=[a.sample])  # the sample, with its digest
    solve = (f", {ds.attrs['solver_sweeps_mean']:.3g} sweeps per step (most "
             f"{ds.attrs['solver_sweeps_max']}), residual at most "
             f"{ds.attrs['solver_residual_max']:.3g} P*" if exp.scheme == IMPLICIT else "")
    _log(f"wrote {a.output} ({ds.attrs['steps']} steps, dt = {ds.attrs['dt']:.4g} s{solve}) "
         f"in {ds.attrs['wall_time_s']:.2f} s")
    return 0


def _refuse_too_many_steps(sample, exp: Experiment) -> None:
    """The workflow's step-count guard (floedem.workflow.programme.MAX_EXPLICIT_STEPS) on
    this run, before any work: a kv of 1e12 or a safety factor of 1e-12 asks for 1e13 steps."""
    from .core import time_step
    from .workflow.programme import MAX_EXPLICIT_STEPS

    dt, _, per_interval, n_intervals = time_step(sample.state, exp.phase())
    steps = per_interval * n_intervals
    if steps > MAX_EXPLICIT_STEPS:
        fix = ("--scheme implicit (its step does not shrink with kv)" if exp.scheme != IMPLICIT
               else "a larger --safety-factor")
        raise ValueError(f"--kv {exp.kv:g} --safety-factor {exp.safety_factor:g} needs about "
                         f"{steps:.3g} {exp.scheme} steps of {dt:.3g} s for --duration "
                         f"{exp.duration:g}, more than {MAX_EXPLICIT_STEPS:.0e}: use {fix}")


def overhead_parser(ap: argparse.ArgumentParser) -> None:
    ap.description = (
        "Per-job overhead of a finished workflow run: job wall times (benchmarks/) against "
        "the kernel time recorded in the results (results/).")
    ap.add_argument("root", nargs="?", default=".", help="the workflow's working directory")


def overhead(a: argparse.Namespace) -> int:
    from .workflow.support import overhead as measure

    if not Path(a.root, "benchmarks").is_dir():
        raise ValueError(f"{a.root} holds no finished workflow run (no benchmarks/ folder): give "
                         f"the folder snakemake ran in")
    for kind, v in measure(a.root).items():
        print(f"{kind:12s} {v['jobs']:4d} jobs  job time {v['job_s']:9.1f} s  kernel time "
              f"{v['kernel_s']:9.1f} s  overhead {100 * v['overhead']:6.1f}%")
    return 0


COMMANDS = {"prepare": (prepare_parser, prepare), "experiment": (experiment_parser, experiment),
            "overhead": (overhead_parser, overhead)}


# Where a failed command writes its full text (docs/running.md, "When a command fails")
LOG = "floedem.log"


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="floedem")
    sub = ap.add_subparsers(dest="command", required=True, metavar="{prepare,experiment,overhead}")
    for name, (build, run) in COMMANDS.items():
        p = sub.add_parser(name, prog=f"floedem {name}")
        build(p)
        p.add_argument("--log", default=LOG, metavar="FILE",
                       help=f"where a failure's full text goes (traceback, details), appended; "
                            f"default {LOG} in the working directory")
        p.set_defaults(run=run)
    return ap


def _chain(error: BaseException) -> list:
    """``error`` and every exception behind it (its cause or context, also where the message
    was made without them, ``raise ... from None``), outermost first."""
    out = []
    while error is not None and error not in out:
        out.append(error)
        error = error.__cause__ or error.__context__
    return out


def write_log(path, argv, error: BaseException) -> str:
    """Append the full text of a failed command to ``path``: the time and command line, then
    each exception of :func:`_chain` with its traceback and its ``detail`` (the text an error
    keeps besides its one line, e.g. the schema's full verdict). Returns the note the one-line
    message ends with: the file, or why it could not be written (the error itself is never
    hidden by the log's)."""
    import traceback

    lines = [f"--- {time.strftime('%Y-%m-%dT%H:%M:%S%z')} floedem {' '.join(argv)}"]
    for k, e in enumerate(_chain(error)):
        if k:
            lines.append("behind it:")
        lines += [t.rstrip("\n") for t in traceback.format_exception(type(e), e, e.__traceback__,
                                                                      chain=False)]
        detail = getattr(e, "detail", None)
        if detail:
            lines += ["detail:", str(detail)]
    try:
        with open(path, "a") as f:
            f.write("\n".join(lines) + "\n")
    except OSError as e:
        return f"no log written: {e.strerror or e} ({path})"
    return f"full text in {path}"


@contextlib.contextmanager
def _progress_to_stdout():
    """The records of floedem's loggers (INFO and above) as time-stamped lines on stdout."""
    handler = logging.StreamHandler(sys.stdout)
    handler.setFormatter(logging.Formatter("%(asctime)s %(message)s", "%H:%M:%S"))
    logger = logging.getLogger("floedem")
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in COMMANDS:
        print("usage: floedem {prepare,experiment,overhead} ... (see floedem COMMAND --help)",
              file=sys.stderr)
        return 2
    a = parser().parse_args(argv)
    try:
        with _progress_to_stdout():
            return a.run(a)
    except (ValueError, RuntimeError, OSError) as e:  # bad input, a failed run, a bad file
        print(f"floedem {argv[0]}: error: {e} ({write_log(a.log, argv, e)})", file=sys.stderr)
        return 1
    except MemoryError as e:  # run_phase names N and the phase; NumPy names the array
        what = str(e) if "out of memory" in str(e) else f"out of memory: {e}"
        print(f"floedem {argv[0]}: error: {what} ({write_log(a.log, argv, e)})", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C: nothing was written (every output is atomic)
        print(f"floedem {argv[0]}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
