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


# --- the programme's meaning is checked before the first job -------------------------------

NAN, INF = float("nan"), float("inf")


def _timing_row(kv, duration, interval, safety_factor=0.2):
    return dict(kv=kv, duration=duration, interval=interval, safety_factor=safety_factor)


FULL_TIMING = [_timing_row(25, 0.1, 0.02, 0.3), _timing_row(100, 0.1, 0.02),
               _timing_row(2000, 0.03, 0.002, 0.3)]


def _timing(*changes):
    """The full programme's timing rows with (row, key, value) changes, or extra rows."""
    rows = [dict(r) for r in FULL_TIMING]
    for change in changes:
        if isinstance(change, dict):
            rows.append(change)
        else:
            row, key, value = change
            rows[row][key] = value
    return {"experiments": {"timing": rows}}


# override of config/config.yaml -> the key path the error must name
MEANINGLESS = {
    "interval does not divide": (_timing((1, "interval", 0.03)), "experiments.timing[1].interval"),
    "interval longer than duration": (_timing((2, "interval", 0.05)),
                                      "experiments.timing[2].interval"),
    "convergence interval": ({"convergence": {"timing": [
        {"kv": 25, "duration": 0.1, "interval": 0.03}, {"kv": 100, "duration": 0.1, "interval": 0.02},
        {"kv": 2000, "duration": 0.03, "interval": 0.002}]}}, "convergence.timing[0].interval"),
    "figure1.time beyond": ({"figure1": {"time": 0.2}}, "figure1.time"),
    "divergence time beyond": ({"sets": {"divergence": {"times": [0.01, 0.02, 0.04]}}},
                               "sets.divergence.times[2]"),
    "divergence time between ends": ({"sets": {"divergence": {"times": [0.015]}}},
                                     "sets.divergence.times[0]"),
    "e_c nan": ({"experiments": {"e_c": NAN}}, "experiments.e_c"),
    "e_v nan": ({"experiments": {"e_v": [0.02, NAN]}}, "experiments.e_v[1]"),
    "kn nan": ({"preparation": {"kn": NAN}}, "preparation.kn"),
    "pstar inf": ({"constants": {"pstar": INF}}, "constants.pstar"),
    "duplicate kv": (_timing(_timing_row(100, 0.04, 0.01)), "experiments.timing[3].kv"),
    "kv nan in timing": (_timing((0, "kv", NAN)), "experiments.timing[0].kv"),
    "kv inf in timing": (_timing((2, "kv", INF)), "experiments.timing[2].kv"),
    "set kv without timing": ({"sets": {"damping": {"kv": [25, 100, 500]}}},
                              "sets.damping.kv[2]"),
    "figure1 kv without timing": ({"figure1": {"kv": 50}}, "figure1.kv"),
    "calibration kv without timing": ({"calibration": {"kv": 50}}, "calibration.kv"),
    "convergence kv without timing": ({"convergence": {"kv": [25, 100, 2000, 400]}},
                                      "convergence.kv[3]"),
    "duplicate convergence kv": ({"convergence": {"timing": [
        {"kv": 25, "duration": 0.1, "interval": 0.02}, {"kv": 100, "duration": 0.1, "interval": 0.02},
        {"kv": 2000, "duration": 0.03, "interval": 0.002},
        {"kv": 25, "duration": 0.04, "interval": 0.01}]}}, "convergence.timing[3].kv"),
    "sensitivity value out of range": ({"calibration": {"sensitivity": {"stop_tolerance": [1.5]}}},
                                       "calibration.sensitivity.stop_tolerance[0]"),
    "calibration stop_pressure nan": ({"calibration": {"stop_pressure": [0.03, NAN]}},
                                      "calibration.stop_pressure[1]"),
}


@pytest.mark.parametrize("case", MEANINGLESS)
def test_a_meaningless_programme_is_refused_naming_the_key(case):
    from floedem.programme import check_programme

    override, key = MEANINGLESS[case]
    config = merged_config(override)
    with pytest.raises(ValueError) as e:
        check_programme(config)
    message = str(e.value)
    assert key in message and "\n" not in message, message
    if "inf" in case and "kv" in case:
        assert "finite kv" in message and "explicit" in message


@pytest.mark.parametrize("base", ["config/config.yaml", "config/quick.yaml"])
def test_the_shipped_programmes_mean_something(base):
    from floedem.programme import check_programme

    check_programme(merged_config(yaml.safe_load((ROOT / base).read_text())))


def test_an_interval_that_divides_only_in_binary_rounding_is_accepted():
    from floedem.programme import check_programme

    # 0.3 / 0.1 = 2.9999999999999996 in binary: a whole number to within rounding
    check_programme(merged_config(_timing((0, "duration", 0.3), (0, "interval", 0.1))))


def test_snakemake_checks_the_programme_before_any_job(tmp_path):
    copy_workflow(tmp_path)
    (tmp_path / "bad.yaml").write_text("figure1:\n  time: 0.5\n")
    r = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--configfile",
                        "config/quick.yaml", "bad.yaml"], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode != 0 and "figure1.time" in r.stdout + r.stderr


@pytest.mark.parametrize("option, value", [("--mu", "nan"), ("--mu", "-1"), ("--mu", "inf"),
                                           ("--seed", "-1")])
def test_prepare_refuses_a_bad_number_naming_it(tmp_path, capsys, option, value):
    args = {"--mu": "0.5", "--seed": "1", option: value}
    rc, out, err = _run_cli(capsys, "prepare", "fill", *[x for kv in args.items() for x in kv],
                            "--set", "n_disks=20", "--output", tmp_path / "fill.nc")
    assert rc != 0 and option in err and value in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "fill.nc").exists()


def test_a_non_finite_sample_attribute_is_never_written(tmp_path, small_stages):
    sample = small_stages["fill"]
    bad = io.Sample(sample.state, dict(sample.attrs, mu=NAN), sample.history)
    with pytest.raises(ValueError, match="'mu'"):
        io.write_sample(bad, tmp_path / "s.nc")
    assert list(tmp_path.iterdir()) == []
