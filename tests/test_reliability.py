"""Hostile input (issue 14, defects 2-7): corrupted and inconsistent sample files, an output
over its input, misspelled or meaningless configs, file modes under the umask, and one-line
errors instead of tracebacks. Each case either fails cleanly, naming what is wrong, or leaves
the result bitwise as it was."""

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from floedem import io


# --- every output has the mode a plain open(path, "w") gives under the umask ---------------

@pytest.fixture(params=[0o022, 0o002], ids=["umask022", "umask002"])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _figure(path):
    from floedem import plots

    return plots._save(plots._figure("fig1"), path)[0]


WRITERS = {
    "sample": lambda stages, path: io.write_sample(stages["fill"], path),
    "netcdf": lambda stages, path: io.write_atomic(xr.Dataset({"y": ("t", np.zeros(3))}), path),
    "csv": lambda stages, path: io.write_csv_atomic(pd.DataFrame({"a": [1.5]}), path),
    "json": lambda stages, path: io.write_json_atomic({"a": 1}, path),
    "figure": lambda stages, path: _figure(path.with_suffix(".png")),
}


@pytest.mark.parametrize("writer", WRITERS)
def test_outputs_have_the_mode_the_umask_gives(tmp_path, small_stages, umask, writer):
    plain = tmp_path / "plain.txt"
    with open(plain, "w"):
        pass
    out = WRITERS[writer](small_stages, tmp_path / "out.nc")
    expected = 0o666 & ~umask  # what open() asks for, less the umask
    assert stat.S_IMODE(plain.stat().st_mode) == expected
    assert stat.S_IMODE(os.stat(out).st_mode) == expected, oct(os.stat(out).st_mode)


# --- an output that resolves to an input is refused before any work ------------------------

def _run_cli(capsys, *argv):
    from floedem import cli

    rc = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _alias(kind, target, folder):
    """Another path of the file ``target``: the same name, a detour, a symlink, a hard link."""
    if kind == "same":
        return target
    if kind == "detour":
        (folder / "sub").mkdir(exist_ok=True)
        return folder / "sub" / ".." / target.name
    link = folder / f"{kind}.nc"
    (os.symlink if kind == "symlink" else os.link)(target, link)
    return link


ALIASES = ("same", "detour", "symlink", "hardlink")


@pytest.mark.parametrize("alias", ALIASES)
def test_experiment_output_over_its_sample_is_refused(tmp_path, small_stages, capsys, alias):
    sample = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    before = sample.read_bytes()
    rc, out, err = _run_cli(capsys, "experiment", "--sample", sample, "--output",
                            _alias(alias, sample, tmp_path), "--duration", "0.002",
                            "--interval", "0.002")
    assert rc != 0 and "--output" in err and "--sample" in err
    assert len(err.strip().splitlines()) == 1 and "interval 1" not in out  # before any work
    assert sample.read_bytes() == before


@pytest.mark.parametrize("alias", ALIASES)
@pytest.mark.parametrize("option", ["--input", "--config"])
def test_prepare_output_over_an_input_is_refused(tmp_path, small_stages, capsys, alias, option):
    sample = io.write_sample(small_stages["fill"], tmp_path / "fill.nc")
    config = tmp_path / "c.yaml"
    config.write_text("preparation: {n_disks: 100}\n")
    target = sample if option == "--input" else config
    before = target.read_bytes()
    rc, out, err = _run_cli(capsys, "prepare", "compact", "--mu", "0.5", "--seed", "1",
                            "--input", sample, "--config", config,
                            "--output", _alias(alias, target, tmp_path))
    assert rc != 0 and "--output" in err and option in err
    assert len(err.strip().splitlines()) == 1 and out == ""
    assert target.read_bytes() == before


# --- a misspelled config section is an error, at every level of the schema ---------------

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"


def merged_config(override: dict, base="config/config.yaml") -> dict:
    """The config Snakemake builds from the base and an override (--configfile)."""
    from snakemake.utils import update_config

    config = yaml.safe_load((ROOT / base).read_text())
    update_config(config, override)
    return config


def validate(config: dict) -> None:
    from snakemake.utils import validate as snakemake_validate

    snakemake_validate(config, str(SCHEMA))


@pytest.mark.parametrize("base", ["config/config.yaml", "config/quick.yaml"])
def test_the_shipped_configs_are_valid(base):
    config = merged_config(yaml.safe_load((ROOT / base).read_text()))
    validate(config)


MISSPELLED = {
    "experiment": {"experiment": {"e_c": 0.01}},
    "sample": {"sample": {"seeds": [7]}},
    "nested": {"experiments": {"timings": []}},
    "sensitivity": {"calibration": {"sensitivity": {"kn_": [1.0]}}},
    "timing row": {"experiments": {"timing": [{"kv": 100, "duration": 0.1, "interval": 0.02,
                                               "safety_factor": 0.2, "safety": 0.1}]}},
}


@pytest.mark.parametrize("case", MISSPELLED)
def test_a_misspelled_key_fails_validation_naming_it(case):
    override = MISSPELLED[case]
    from snakemake.exceptions import WorkflowError

    key = {"experiment": "experiment", "sample": "sample", "nested": "timings",
           "sensitivity": "kn_", "timing row": "safety"}[case]
    with pytest.raises(WorkflowError, match=f"'{key}'"):
        validate(merged_config(override))


def _object_schemas(node, where="config"):
    if isinstance(node, dict):
        if node.get("type") == "object" or "properties" in node:
            yield where, node
        for k, v in node.items():
            yield from _object_schemas(v, f"{where}.{k}")
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _object_schemas(v, f"{where}[{k}]")


def test_every_object_in_the_schema_refuses_unknown_keys():
    schema = yaml.safe_load(SCHEMA.read_text())
    open_objects = [where for where, node in _object_schemas(schema)
                    if node.get("additionalProperties") is not False
                    and "propertyNames" not in node]
    assert open_objects == []


def test_the_sensitivity_keys_are_the_preparation_parameters():
    import dataclasses

    from floedem.samples import Preparation

    schema = yaml.safe_load(SCHEMA.read_text())
    names = schema["properties"]["calibration"]["properties"]["sensitivity"]["propertyNames"]
    assert names["enum"] == [f.name for f in dataclasses.fields(Preparation)]


def copy_workflow(dest: Path) -> Path:
    for name in ("Snakefile", "workflow", "config"):
        src = ROOT / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, dest / name)
    return dest


def test_snakemake_refuses_a_misspelled_section(tmp_path):
    copy_workflow(tmp_path)
    (tmp_path / "bad.yaml").write_text("experiment:\n  e_c: 0.01\n")
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--configfile",
                        "config/quick.yaml", "bad.yaml"], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode != 0 and "'experiment'" in r.stdout + r.stderr
