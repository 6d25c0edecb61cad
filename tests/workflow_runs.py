"""Copies of the Snakemake workflow for the tests, and Snakemake run in them."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
QUICK = ["--configfile", "config/quick.yaml"]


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
    out = snakemake(cwd, "-n", *args).stdout
    table = out[out.index("Job stats:"):]
    counts = {}
    for line in table.splitlines()[3:]:
        m = re.match(r"^(\w+)\s+(\d+)$", line.strip())
        if not m:
            break
        counts[m.group(1)] = int(m.group(2))
    return counts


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
