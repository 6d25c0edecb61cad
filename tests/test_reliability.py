"""Hostile input (issue 14, defects 2-7): corrupted and inconsistent sample files, an output
over its input, misspelled or meaningless configs, file modes under the umask, and one-line
errors instead of tracebacks. Each case either fails cleanly, naming what is wrong, or leaves
the result bitwise as it was."""

import os
import stat

import numpy as np
import pandas as pd
import pytest
import xarray as xr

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
