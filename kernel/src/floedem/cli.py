"""Command line: ``floedem prepare`` (one sample stage) and ``floedem experiment`` (one run),
writing the same netCDF files as the workflow."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import typing
from pathlib import Path

import yaml

from . import io, samples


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


def parse_setting(setting: str) -> tuple:
    """``KEY=VALUE`` of ``--set``, the value read as the type of the preparation parameter
    (floedem.samples.Preparation): YAML would read 1e6 as a string (it wants 1.0e+6)."""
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


def prepare(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="floedem prepare", description=(
        "Make one stage of a sample: fill (loose), compact (elastic, to the densest state) or "
        "relax (viscous-plastic, to rest). Preparation parameters come from the 'preparation' "
        "and 'constants' sections of a config file, overridden by --set key=value."))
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
    a = ap.parse_args(argv)
    _refuse_output_over_input(a.output, input=a.input, config=a.config)
    if a.mu is not None and not (math.isfinite(a.mu) and a.mu >= 0):
        raise ValueError(f"--mu (friction) must be a finite number >= 0, got {a.mu!r}")
    if a.seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {a.seed!r}")
    cfg = {}
    if a.config:
        with open(a.config) as f:
            doc = yaml.safe_load(f)
        # as the workflow does: the preparation section with the SPEC constants it shares
        cfg = {**doc.get("preparation", {}), **doc.get("constants", {})}
    for setting in a.set:
        key, value = parse_setting(setting)
        cfg[key] = value
    prep = samples.Preparation.from_config(cfg)
    source = io.read_sample(a.input) if a.input else None
    sample = samples.prepare_stage(a.stage, prep, a.mu, a.seed, source, log=_log)
    io.write_sample(sample, a.output)
    _log(f"wrote {a.output}")
    return 0


def experiment(argv=None) -> int:
    from .experiment import Experiment, run_experiment  # (xarray: not needed by prepare)

    d = Experiment()
    ap = argparse.ArgumentParser(prog="floedem experiment", description=(
        "Run one experiment from a relaxed sample: constant rate e_c on one axis, e_v on the "
        "other (1/s, convergence positive), viscous-plastic contacts."))
    ap.add_argument("--sample", required=True, help="relaxed sample (netCDF)")
    ap.add_argument("--output", required=True)
    ap.add_argument("--mu", type=float, default=None, help="friction (default: the sample's)")
    ap.add_argument("--kv", type=float, default=d.kv)
    ap.add_argument("--e-c", type=float, default=d.e_c)
    ap.add_argument("--e-v", type=float, default=d.e_v)
    ap.add_argument("--orientation", choices=("x", "y"), default=d.orientation)
    ap.add_argument("--duration", type=float, default=d.duration)
    ap.add_argument("--interval", type=float, default=d.interval)
    ap.add_argument("--safety-factor", type=float, default=d.safety_factor)
    ap.add_argument("--margin", type=float, default=d.margin)
    ap.add_argument("--ks", type=float, default=d.ks)
    ap.add_argument("--pstar", type=float, default=d.pstar)
    ap.add_argument("--snapshot", type=float, action="append", default=[],
                    help="record the contact network at this time (s; repeatable)")
    ap.add_argument("--scheme", choices=("explicit", "implicit"), default=d.scheme, help=(
        "time scheme of the normal force: explicit (the step bound by kv, eq. 10) or implicit "
        "(the force at the velocity it produces; the step bound by the tangential spring, "
        "floedem.implicit_time_step)"))
    ap.add_argument("--solver-tolerance", type=float, default=d.solver_tolerance,
                    help="implicit solve: residual that ends the sweeps, in units of P*")
    ap.add_argument("--solver-max-sweeps", type=int, default=d.solver_max_sweeps,
                    help="implicit solve: most projected Gauss-Seidel sweeps per step")
    ap.add_argument("--solver-relaxation", type=float, default=d.solver_relaxation,
                    help="implicit solve: over-relaxation factor, in (0, 2)")
    ap.add_argument("--solver-fail-factor", type=float, default=d.solver_fail_factor, help=(
        "implicit solve: fail where the residual ends above this many tolerances "
        "(inf: never, for a fixed number of sweeps)"))
    a = ap.parse_args(argv)
    _refuse_output_over_input(a.output, sample=a.sample)
    sample = io.read_sample(a.sample)
    exp = Experiment(
        mu=float(sample.attrs["mu"]) if a.mu is None else a.mu, kv=a.kv, e_c=a.e_c, e_v=a.e_v,
        orientation=a.orientation, duration=a.duration, interval=a.interval,
        safety_factor=a.safety_factor, margin=a.margin, ks=a.ks, pstar=a.pstar,
        snapshot_times=tuple(a.snapshot), scheme=a.scheme, solver_tolerance=a.solver_tolerance,
        solver_max_sweeps=a.solver_max_sweeps, solver_relaxation=a.solver_relaxation,
        solver_fail_factor=a.solver_fail_factor)
    ds = run_experiment(sample, exp, progress=_log, sample_file=a.sample)
    io.write_atomic(ds, a.output)
    solve = (f", {ds.attrs['solver_sweeps_mean']:.3g} sweeps per step (most "
             f"{ds.attrs['solver_sweeps_max']}), residual at most "
             f"{ds.attrs['solver_residual_max']:.3g} P*" if a.scheme == "implicit" else "")
    _log(f"wrote {a.output} ({ds.attrs['steps']} steps, dt = {ds.attrs['dt']:.4g} s{solve}) "
         f"in {ds.attrs['wall_time_s']:.2f} s")
    return 0


def overhead(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="floedem overhead", description=(
        "Per-job overhead of a finished workflow run: job wall times (benchmarks/) against "
        "the kernel time recorded in the results (results/)."))
    ap.add_argument("root", nargs="?", default=".", help="the workflow's working directory")
    a = ap.parse_args(argv)
    from .workflow_support import overhead as measure

    for kind, v in measure(a.root).items():
        print(f"{kind:12s} {v['jobs']:4d} jobs  job time {v['job_s']:9.1f} s  kernel time "
              f"{v['kernel_s']:9.1f} s  overhead {100 * v['overhead']:6.1f}%")
    return 0


COMMANDS = {"prepare": prepare, "experiment": experiment, "overhead": overhead}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] not in COMMANDS:
        print("usage: floedem {prepare,experiment,overhead} ... (see floedem COMMAND --help)",
              file=sys.stderr)
        return 2
    try:
        return COMMANDS[argv[0]](argv[1:])
    except (ValueError, RuntimeError, OSError) as e:  # bad input, a failed run, a bad file
        print(f"floedem {argv[0]}: error: {e}", file=sys.stderr)
        return 1
    except MemoryError as e:  # run_phase names N and the phase; NumPy names the array
        what = str(e) if "out of memory" in str(e) else f"out of memory: {e}"
        print(f"floedem {argv[0]}: error: {what}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C: nothing was written (every output is atomic)
        print(f"floedem {argv[0]}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
