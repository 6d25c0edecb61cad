"""Every part of the programme's time: run the whole programme (``snakemake -j2``, the README's
main job) in a fresh copy of the tree and write where its time went.

    python kernel/tools/time_programme.py [-j 2] [--configfile config/quick.yaml] \\
        [--output results/benchmarks/programme.json] [--keep DIR]

The copy holds the tracked files (and new files git does not ignore) as they are in the work
tree, nothing else: no results, so every job runs. It runs with this Python (the project's
``.venv``, built once by ``make install``; ``make time-programme`` runs the full programme).
The JSON holds:

- ``wall_s``: the programme's wall time; ``cpu_s``: the CPU seconds of Snakemake and every
  job (user + system, from the kernel's accounting of the finished children), the number
  that other processes on the machine disturb least;
- ``rules``: per rule, its jobs, ``job_s`` (the jobs' wall seconds, Snakemake's
  ``benchmark:`` records, column ``s``), ``cpu_s`` (their ``cpu_time``, which Snakemake
  samples, so that a job of a second or two may read 0) and ``process_cpu_s`` (the CPU
  seconds each job's log ends with: the script's whole process, imports included); every
  rule that runs a job has a ``benchmark:`` directive, and ``unbenchmarked`` lists the jobs
  that had none (the target rules, which run nothing, and the rules without outputs, the
  calibration's check and ``docs``, which a benchmark file would give an output and so stop
  from running every time: neither is in the programme); ``cpu_s`` less ``process_cpu_s``
  at the top is Snakemake's own CPU and the shells it starts the jobs in;
- ``kernel``: the kernel's own seconds, per stage of the sample preparation and per kv and
  time scheme of the experiments (the ``wall_time_s`` attribute of every file under
  ``results/samples`` and ``results/experiments``; ``step_check_s`` the half-step checks'
  ``step_check_wall_s``), with the runs and steps;
- ``non_kernel_s``: the job seconds that are not kernel seconds, per rule and in total: the
  jobs' start-up, imports, reading and writing, aggregation, tables and figures;
- ``machine``: CPU model, cores, load average at the start and at the end; ``commit``: the
  tree's commit (``dirty`` when the work tree differs from it).

Snakemake's own scheduling between jobs is ``wall_s`` less the jobs' critical path; with
``-j 2`` the job seconds are about twice the wall time when both cores are kept busy.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import netCDF4

ROOT = Path(__file__).resolve().parents[2]
# a job's header in Snakemake's log: "rule NAME:" or "localrule NAME:", then indented fields
_HEADER = re.compile(r"^(?:local)?(?:rule|checkpoint) (\w+):$")
_FIELD = re.compile(r"^\s+(\w+): (.*)$")
_PROCESS_CPU = re.compile(r"done: wall time [0-9.]+ s, process cpu ([0-9.]+) s\s*$")


def copy_tree(dest: Path, root: Path = ROOT) -> Path:
    """The files git tracks (as they are in the work tree) and new files it does not ignore,
    copied to ``dest``."""
    names = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                           cwd=root, capture_output=True, check=True).stdout.split(b"\0")
    for name in filter(None, (n.decode() for n in names)):
        src = root / name
        if src.is_file():  # a tracked file deleted in the work tree is left out
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    return dest


def machine() -> dict:
    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")), platform.processor())
    return dict(cpu=model, cores=os.cpu_count(), host=platform.node(), python=platform.python_version())


def commit(root: Path = ROOT) -> dict:
    def git(*args):
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True).stdout.strip()

    return dict(commit=git("rev-parse", "HEAD"), dirty=bool(git("status", "--porcelain", "--untracked-files=no")))


def run(cwd: Path, jobs: int = 2, configfiles: tuple = ()) -> dict:
    """``snakemake -j jobs`` in ``cwd``: its wall and CPU seconds, the load average before and
    after, and its log (the jobs it ran). Raises when Snakemake fails."""
    extra = ["--configfile", *configfiles] if configfiles else []
    load_start = os.getloadavg()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "snakemake", f"-j{jobs}", *extra], cwd=cwd,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"snakemake -j{jobs} {' '.join(extra)} failed in {cwd}:\n{r.stderr[-3000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return dict(jobs_option=jobs, configfiles=list(configfiles), wall_s=wall, cpu_s=cpu,
                load_start=list(load_start), load_end=list(os.getloadavg()), log=r.stderr)


def jobs_of(log: str) -> list:
    """(rule, benchmark file or None, log file or None) of every job in a Snakemake log."""
    out, rule, fields = [], None, {}
    for line in log.splitlines() + [""]:
        m = _HEADER.match(line)
        f = _FIELD.match(line) if rule else None
        if f:
            fields[f.group(1)] = f.group(2)
            continue
        if rule:
            out.append((rule, fields.get("benchmark"), fields.get("log")))
            rule, fields = None, {}
        if m:
            rule = m.group(1)
    return out


def benchmark_record(path: Path) -> dict:
    """A benchmark TSV's last row: wall ``s`` and ``cpu_time``."""
    with open(path) as f:
        row = list(csv.DictReader(f, delimiter="\t"))[-1]
    return dict(job_s=float(row["s"]), cpu_s=float(row["cpu_time"]))


def process_cpu(path: Path) -> float:
    """The CPU seconds a job's log ends with (floedem.workflow.support.job_log), 0 if none."""
    m = _PROCESS_CPU.search(path.read_text()) if path.is_file() else None
    return float(m.group(1)) if m else 0.0


def rule_times(cwd: Path, log: str) -> tuple[dict, list]:
    """rule -> jobs, job_s, cpu_s (benchmark records) and process_cpu_s (the jobs' logs); and
    the rules of the jobs that kept no benchmark record."""
    rules, unbenchmarked = {}, []
    for rule, bench, job_log in jobs_of(log):
        r = rules.setdefault(rule, dict(jobs=0, job_s=0.0, cpu_s=0.0, process_cpu_s=0.0))
        r["jobs"] += 1
        if job_log:
            r["process_cpu_s"] += process_cpu(cwd / job_log)
        if bench is None:
            unbenchmarked.append(rule)
            continue
        for k, v in benchmark_record(cwd / bench).items():
            r[k] += v
    return rules, unbenchmarked


def kernel_times(results: Path) -> dict:
    """The kernel's seconds recorded in the sample stages (per stage) and the experiments (per
    kv and scheme, "kv100/explicit")."""
    out = defaultdict(lambda: dict(runs=0, kernel_s=0.0, step_check_s=0.0, steps=0))
    for path in sorted(results.glob("samples/*/*.nc")) + sorted(results.glob("experiments/**/*.nc")):
        with netCDF4.Dataset(path) as nc:
            a = {k: nc.getncattr(k) for k in nc.ncattrs()}
        if "stage" in a:
            key, steps = f"samples/{a['stage']}", a.get(f"{a['stage']}_steps", 0)
        else:
            key, steps = f"experiments/kv{float(a['kv']):g}/{a.get('scheme', 'explicit')}", a["steps"]
        o = out[key]
        o["runs"] += 1
        o["kernel_s"] += float(a["wall_time_s"])
        o["step_check_s"] += float(a.get("step_check_wall_s", 0.0))
        o["steps"] += int(steps)
    return dict(sorted(out.items()))


# the rules whose jobs run the kernel, and the kernel-time keys that are theirs
KERNEL_RULES = {"prepare_fill": "samples/fill", "prepare_compact": "samples/compact",
                "prepare_relax": "samples/relax", "run_sweep": "experiments/",
                "run_divergence": "experiments/", "run_snapshot": "experiments/"}


def summary(cwd: Path, record: dict) -> dict:
    """The JSON of a finished run (``record`` from :func:`run`) in ``cwd``."""
    rules, unbenchmarked = rule_times(cwd, record["log"])
    kernel = kernel_times(cwd / "results")
    kernel_s = sum(v["kernel_s"] + v["step_check_s"] for v in kernel.values())
    job_s = sum(r["job_s"] for r in rules.values())
    experiment_rules = [r for r, k in KERNEL_RULES.items() if k == "experiments/" and r in rules]
    non_kernel = {}
    for rule, r in rules.items():
        key = KERNEL_RULES.get(rule)
        if key is None:
            non_kernel[rule] = r["job_s"]
        elif key.startswith("samples"):
            non_kernel[rule] = r["job_s"] - kernel.get(key, {}).get("kernel_s", 0.0)
    experiments_kernel = sum(v["kernel_s"] + v["step_check_s"] for k, v in kernel.items()
                             if k.startswith("experiments/"))
    non_kernel["experiments (run_sweep, run_divergence, run_snapshot)"] = (
        sum(rules[r]["job_s"] for r in experiment_rules) - experiments_kernel)
    return dict(
        wall_s=record["wall_s"], cpu_s=record["cpu_s"], jobs_option=record["jobs_option"],
        configfiles=record["configfiles"],
        jobs=sum(r["jobs"] for r in rules.values()) - len(unbenchmarked),
        job_s=job_s, job_cpu_s=sum(r["cpu_s"] for r in rules.values()),
        process_cpu_s=sum(r["process_cpu_s"] for r in rules.values()),
        kernel_s=kernel_s, non_kernel_s=job_s - kernel_s,
        rules=dict(sorted(rules.items(), key=lambda kv: -kv[1]["job_s"])),
        unbenchmarked=sorted(set(unbenchmarked)),
        kernel=kernel, non_kernel_by_rule=dict(sorted(non_kernel.items(), key=lambda kv: -kv[1])),
        machine=dict(machine(), load_start=record["load_start"], load_end=record["load_end"]),
        **commit(),
        created=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-j", "--jobs", type=int, default=2, help="Snakemake's -j (default 2)")
    ap.add_argument("--configfile", action="append", default=[],
                    help="a config merged over config/config.yaml (Snakemake's --configfile), "
                         "e.g. config/quick.yaml")
    ap.add_argument("--output", type=Path, default=ROOT / "results/benchmarks/programme.json")
    ap.add_argument("--keep", type=Path, help="run in this folder (made, must not exist) and keep it")
    a = ap.parse_args(argv)
    if a.jobs < 1:
        ap.error(f"-j must be at least 1, not {a.jobs}")
    for c in a.configfile:
        if not (ROOT / c).is_file():
            ap.error(f"--configfile {c}: no such file in {ROOT}")
    if a.keep and a.keep.exists():
        ap.error(f"--keep {a.keep}: exists already")
    cwd = a.keep or Path(tempfile.mkdtemp(prefix="floedem-programme-"))
    try:
        copy_tree(cwd)
        out = summary(cwd, run(cwd, a.jobs, tuple(a.configfile)))
    finally:
        if not a.keep:
            shutil.rmtree(cwd, ignore_errors=True)
    a.output.parent.mkdir(parents=True, exist_ok=True)
    a.output.write_text(json.dumps(out, indent=1) + "\n")
    print(f"{a.output}: wall {out['wall_s']:.1f} s, cpu {out['cpu_s']:.1f} s, {out['jobs']} jobs, "
          f"{out['job_s']:.1f} job-s (kernel {out['kernel_s']:.1f}, non-kernel "
          f"{out['non_kernel_s']:.1f}), jobs' process cpu {out['process_cpu_s']:.1f} s, load "
          f"{out['machine']['load_start'][0]:.2f} -> {out['machine']['load_end'][0]:.2f}")
    for rule, r in out["rules"].items():
        print(f"  {rule:22s} {r['jobs']:4d} jobs {r['job_s']:8.1f} job-s {r['process_cpu_s']:8.1f} "
              f"process cpu-s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
