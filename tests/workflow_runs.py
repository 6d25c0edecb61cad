"""Copies of the Snakemake workflow for the tests, Snakemake run in them, and the programme
runs that the workflow tests share (tests/conftest.py): each made once per test session, by
whichever pytest-xdist worker asks first while the others wait, in a folder every worker sees.
A test that runs Snakemake where a shared run lies, or writes there, takes its own copy of the
run (``copy_run``); the shared folder is only read."""

import fcntl
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
QUICK = ["--configfile", "config/quick.yaml"]
# the record of the quick run (kernel/tools/time_programme.py's run), beside it
PROGRAMME_RUN = "programme_run.json"


def _tool(name: str):
    """A script of kernel/tools as a module."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "kernel" / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


time_programme = _tool("time_programme")


def copy_workflow(dest: Path) -> Path:
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("Snakefile", "workflow", "config", "tests/configs"):
        src = ROOT / name
        (dest / name).parent.mkdir(parents=True, exist_ok=True)
        (shutil.copytree if src.is_dir() else shutil.copy)(src, dest / name)
    return dest


def edited_config(cwd, name, edit):
    cfg = yaml.safe_load((cwd / "config/quick.yaml").read_text())
    edit(cfg)
    (cwd / "config" / name).write_text(yaml.safe_dump(cfg))
    return ["--configfile", f"config/{name}"]


def snakemake(cwd, *args, check=True):
    r = subprocess.run([*SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return r


def planned_jobs(cwd, *args) -> dict:
    """Rule -> job count of a dry run."""
    return job_counts(snakemake(cwd, "-n", *args).stdout)


def job_counts(out: str) -> dict:
    """Rule -> job count of a dry run's output."""
    table = out[out.index("Job stats:"):]
    counts = {}
    for line in table.splitlines()[3:]:
        m = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if not m:
            break
        counts[m.group(1)] = int(m.group(2))
    return counts


def config_error(cwd, *args) -> str:
    """What the Snakefile's check before the first job (floedem.workflow.preflight) says of
    the config that ``snakemake <args>`` in ``cwd`` would build (the base config, then each
    ``--configfile`` in order): its one-line error as Snakemake shows it, or "" where it
    passes. The same function the Snakefile calls, in this process: a refusal costs no
    Snakemake start (the tests that run Snakemake itself show that it calls it)."""
    from snakemake.utils import update_config
    from floedem.workflow import preflight

    files, taking = [Path(cwd) / "config/config.yaml"], False
    for a in args:  # --configfile takes every value up to the next option
        if a.startswith("-"):
            taking = a == "--configfile"
        elif taking:
            files.append(Path(cwd) / a)
    config = {}
    try:
        for f in files:
            update_config(config, yaml.safe_load(f.read_text()) or {})
        preflight.check(config, files, Path(cwd) / "workflow/schemas/config.schema.yaml")
    except ValueError as e:
        return f"config: {e}"
    return ""


def merged_config(override: dict, base="config/config.yaml") -> dict:
    """The config Snakemake builds from the base and an override (--configfile)."""
    from snakemake.utils import update_config

    config = yaml.safe_load((ROOT / base).read_text())
    update_config(config, override)
    return config


def dry_run(folder: Path, override: str) -> subprocess.CompletedProcess:
    """``snakemake -n`` of a copy of the workflow, the quick programme with ``override``."""
    copy_workflow(folder)
    (folder / "bad.yaml").write_text(override)
    return snakemake(folder, "-n", *QUICK, "bad.yaml", check=False)


# --- programme runs shared among the tests that only read them -----------------------------

def shared_root(tmp_path_factory) -> Path:
    """The folder every worker of this session sees: the session's base temporary folder, or
    under pytest-xdist the folder above the workers' own."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def shared_run(tmp_path_factory, name: str, make) -> Path:
    """The folder ``name``, made by ``make(folder)`` once in this session: the first worker to
    ask makes it while holding a lock, the others wait for it and then read what it made. A
    run that failed fails every test that asks for it, with the same message."""
    root = shared_root(tmp_path_factory)
    folder, done = root / name, root / f"{name}.done.json"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            try:
                make(folder)
                outcome = {"ok": True}
            except Exception as e:  # recorded for the workers that ask after
                outcome = {"ok": False, "error": f"{type(e).__name__}: {e}"}
            done.write_text(json.dumps(outcome))
    outcome = json.loads(done.read_text())
    if not outcome["ok"]:
        raise AssertionError(f"the shared run {name} failed: {outcome['error']}")
    return folder


def copy_run(run: Path, dest: Path, names=None) -> Path:
    """A private copy of a shared run (all of it, or the files and folders ``names`` under it
    over a fresh copy of the workflow), file times kept so that Snakemake sees the same
    state."""
    if names is None:
        shutil.copytree(run, dest, symlinks=True)
        return dest
    copy_workflow(dest)
    for name in names:
        if (run / name).is_dir():
            shutil.copytree(run / name, dest / name, symlinks=True)  # copy2: the times kept
        else:
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(run / name, dest / name)
    return dest


def recorded(result: subprocess.CompletedProcess) -> dict:
    """A finished Snakemake call as JSON, for a shared run to hand to its readers."""
    return dict(args=result.args, returncode=result.returncode, stdout=result.stdout,
                stderr=result.stderr)


def replayed(record: dict) -> subprocess.CompletedProcess:
    return subprocess.CompletedProcess(**record)
