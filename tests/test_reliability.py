"""Hostile input: corrupted and inconsistent sample files, an output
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

from floedem.data import io, variables


# --- every output has the mode a plain open(path, "w") gives under the umask ---------------

@pytest.fixture(params=[0o022, 0o002], ids=["umask022", "umask002"])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _figure(path):
    from floedem import plots

    return plots.save(plots.new_figure("fig1"), path, pdf=True)[0]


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

    from floedem.runs.samples import Preparation

    schema = yaml.safe_load(SCHEMA.read_text())
    names = schema["properties"]["calibration"]["properties"]["sensitivity"]["propertyNames"]
    assert names["enum"] == [f.name for f in dataclasses.fields(Preparation)]


def copy_workflow(dest: Path) -> Path:
    for name in ("Snakefile", "workflow", "config"):
        src = ROOT / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, dest / name)
    return dest


def dry_run(folder: Path, override: str) -> subprocess.CompletedProcess:
    """``snakemake -n`` of a copy of the workflow, the quick programme with ``override``."""
    copy_workflow(folder)
    (folder / "bad.yaml").write_text(override)
    return subprocess.run([sys.executable, "-m", "snakemake", "-n", "--configfile",
                           "config/quick.yaml", "bad.yaml"], cwd=folder, capture_output=True,
                          text=True)


def test_snakemake_refuses_a_misspelled_section(tmp_path):
    r = dry_run(tmp_path, "experiment:\n  e_c: 0.01\n")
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
    "convergence interval": ({"convergence": {"timing_override": [
        {"kv": 25, "duration": 0.1, "interval": 0.03}]}}, "convergence.timing_override[0].interval"),
    "convergence interval of the experiments' duration": (
        {"convergence": {"timing_override": [{"kv": 2000, "interval": 0.007}]}},
        "convergence.timing_override[0].interval"),
    "convergence override kv not run": ({"convergence": {"timing_override": [
        {"kv": 50, "duration": 0.1, "interval": 0.02}]}}, "convergence.timing_override[0].kv"),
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
    "duplicate convergence kv": ({"convergence": {"timing_override": [
        {"kv": 25, "duration": 0.1, "interval": 0.02},
        {"kv": 25, "duration": 0.04, "interval": 0.01}]}}, "convergence.timing_override[1].kv"),
    "sensitivity value out of range": ({"calibration": {"sensitivity": {"stop_tolerance": [1.5]}}},
                                       "calibration.sensitivity.stop_tolerance[0]"),
    "calibration stop_pressure nan": ({"calibration": {"stop_pressure": [0.03, NAN]}},
                                      "calibration.stop_pressure[1]"),
}


@pytest.mark.parametrize("case", MEANINGLESS)
def test_a_meaningless_programme_is_refused_naming_the_key(case):
    from floedem.workflow.programme import check_programme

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
    from floedem.workflow.programme import check_programme

    check_programme(merged_config(yaml.safe_load((ROOT / base).read_text())))


def test_an_interval_that_divides_only_in_binary_rounding_is_accepted():
    from floedem.workflow.programme import check_programme

    # 0.3 / 0.1 = 2.9999999999999996 in binary: a whole number to within rounding
    check_programme(merged_config(_timing((0, "duration", 0.3), (0, "interval", 0.1))))


def test_snakemake_checks_the_programme_before_any_job(tmp_path):
    r = dry_run(tmp_path, "figure1:\n  time: 0.5\n")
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


# --- a corrupted or inconsistent sample is refused when it is read ------------------------

def _state_arrays(sample):
    s = sample.state
    out = {k: getattr(s, k) for k in variables.STATE if getattr(s, k) is not None}
    out.update({f"compaction_{k}": v for k, v in sample.history.items()})
    out.update(time=np.float64(s.time), pressure_prev=np.float64(s.pressure_prev))
    return out


def _same_sample(a, b) -> bool:
    """Every array bit for bit (dtype included) and every attribute equal."""
    a_arr, b_arr = _state_arrays(a), _state_arrays(b)
    return (a_arr.keys() == b_arr.keys()
            and all(a_arr[k].dtype == b_arr[k].dtype and a_arr[k].tobytes() == b_arr[k].tobytes()
                    for k in a_arr)
            and a.attrs.keys() == b.attrs.keys()
            and all(np.array_equal(a.attrs[k], b.attrs[k]) for k in a.attrs))


def _continued_states(small_stages):
    """Real states the kernel wrote: compaction, relaxation, and runs that deform the cell
    far (pure shear, isotropic convergence, divergence) with several neighbour refreshes."""
    from floedem import run_phase
    from floedem.runs.experiment import Experiment

    out = {"compact": small_stages["compact"].state, "relax": small_stages["relax"].state}
    for name, e_v in (("shear", -0.02), ("convergence", 0.02), ("divergence", -0.1)):
        phase = Experiment(e_v=e_v, duration=0.02, interval=0.01).phase()
        out[name] = run_phase(small_stages["relax"].state.copy(), phase)[0]
    return out


@pytest.fixture(scope="module")
def kernel_states(small_stages):
    return _continued_states(small_stages)


def test_the_kernel_writes_only_shifts_of_one_image(kernel_states):
    """Derivation of the bound: at a neighbour refresh the kernel wraps every disk into the
    cell and takes the minimum image, so each component of a pair's image shift is -1, 0 or 1,
    and it is kept unchanged until the next refresh however far the disks drift. At the
    refresh positions (x - disp) / growth, each listed pair lies within half a cell."""
    for name, s in kernel_states.items():
        assert set(np.unique(s.shifts)) <= {-1, 0, 1}, name
        ref = (s.x - s.disp) / s.growth
        i, j = s.pairs.T
        sep = ref[j] - ref[i] + s.shifts * s.cell / s.growth
        assert np.all(np.abs(sep) <= 0.5 * s.cell / s.growth), name
        assert np.all(s.pairs[:, 0] < s.pairs[:, 1]), name
    assert any(np.any(s.growth != 1) and np.any(s.disp != 0) for s in kernel_states.values())


def test_every_real_state_passes_the_read_checks(tmp_path, small_stages, kernel_states):
    for name, state in kernel_states.items():
        sample = io.Sample(state, dict(small_stages["relax"].attrs), small_stages["relax"].history)
        back = io.read_sample(io.write_sample(sample, tmp_path / f"{name}.nc"))
        assert _same_sample(back, sample), name


def test_sample_variables_carry_checksums_and_the_arrays_are_unchanged(tmp_path, small_stages):
    import netCDF4

    for stage, sample in small_stages.items():
        path = io.write_sample(sample, tmp_path / f"{stage}.nc")
        with netCDF4.Dataset(path) as nc:
            unchecked = [k for k, v in nc.variables.items()
                         if v.ndim and not v.filters()["fletcher32"]]
        assert unchecked == [], stage
        assert _same_sample(io.read_sample(path), sample), stage


def _rewrite(path, name, values=None, dtype=None, drop=False, attrs=None, checksums=True,
             out=None):
    """Copy the file at ``path`` onto itself (or to ``out``) with one variable changed, retyped
    or dropped, or with attributes changed (None deletes one): what a damaged or foreign file
    holds."""
    import netCDF4

    tmp = path.with_suffix(".tmp")
    with netCDF4.Dataset(path) as src, netCDF4.Dataset(tmp, "w") as dst:
        src.set_auto_mask(False)
        for d, dim in src.dimensions.items():
            dst.createDimension(d, len(dim))
        for k, v in src.variables.items():
            if k == name and drop:
                continue
            a = v[...] if k != name or values is None else values
            t = dtype if k == name and dtype is not None else v.datatype
            w = dst.createVariable(k, t, v.dimensions, fletcher32=checksums and bool(v.ndim))
            w.setncatts({n: v.getncattr(n) for n in v.ncattrs()})
            w[...] = a
        new = {n: src.getncattr(n) for n in src.ncattrs()}
        for k, value in (attrs or {}).items():
            if value is None:
                new.pop(k)
            else:
                new[k] = value
        # a writer of consistent files (checksums on) signs its attributes; an old one did not
        new.pop(io.ATTRIBUTES_CHECKSUM, None)
        dst.setncatts(new)
        if checksums:
            dst.setncattr(io.ATTRIBUTES_CHECKSUM, io.attributes_checksum(dst))
    os.replace(tmp, out or path)
    return out or path


def _edited(array, index, value):
    a = np.array(array)
    a[index] = value
    return a


def _swap_shift_image(sample):
    """The 0 <-> -1 change of one shift that Fletcher-32 cannot see (0x0000 and 0xffff have the
    same sum modulo 65535): a pair listed with the wrong periodic image."""
    k = int(np.argmax(sample.state.shifts[:, 0] == 0))
    return _edited(sample.state.shifts, (k, 0), -1)


# name -> (stage, how the file is changed, what the error must name)
INCONSISTENT = {
    "shift -16777216": ("relax", lambda s: dict(name="shifts", values=_edited(
        s.state.shifts, (5, 1), -16777216)), "shifts"),
    "shift 2": ("relax", lambda s: dict(name="shifts", values=_edited(s.state.shifts, (0, 0), 2)),
                "shifts"),
    "shift -2": ("compact", lambda s: dict(name="shifts", values=_edited(
        s.state.shifts, (-1, 1), -2)), "shifts"),
    "shift of the wrong image": ("relax", lambda s: dict(name="shifts",
                                                         values=_swap_shift_image(s)), "shifts"),
    "shift wraps in int32": ("relax", lambda s: dict(name="shifts", dtype="i8", values=_edited(
        s.state.shifts.astype(np.int64), (3, 0), 2**32)), "shifts"),
    "shifts as floats": ("relax", lambda s: dict(name="shifts", dtype="f8",
                                                 values=s.state.shifts.astype(float)), "shifts"),
    "pair index N": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, (-1, 1), s.state.n)), "pairs"),
    "pair index -1": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, (0, 0), -1)), "pairs"),
    "pair i > j": ("relax", lambda s: dict(name="pairs", values=s.state.pairs[:, ::-1].copy()),
                   "pairs"),
    "pair i == j": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, (4, 1), s.state.pairs[4, 0])), "pairs"),
    "pair repeated": ("relax", lambda s: dict(name="pairs", values=_edited(
        s.state.pairs, 6, s.state.pairs[5])), "pairs"),
    "pairs unsorted": ("relax", lambda s: dict(name="pairs", values=s.state.pairs[::-1].copy()),
                       "pairs"),
    "pair index wraps in int32": ("relax", lambda s: dict(name="pairs", dtype="i8", values=_edited(
        s.state.pairs.astype(np.int64), (0, 1), 2**32 + int(s.state.pairs[0, 1]))), "pairs"),
    "pairs as floats": ("relax", lambda s: dict(name="pairs", dtype="f8",
                                                values=s.state.pairs.astype(float)), "pairs"),
    "fstate 3": ("relax", lambda s: dict(name="fstate", values=_edited(s.state.fstate, 2, 3)),
                 "fstate"),
    "fstate -1": ("relax", lambda s: dict(name="fstate", values=_edited(s.state.fstate, 2, -1)),
                  "fstate"),
    "fstate wraps in int8": ("relax", lambda s: dict(name="fstate", dtype="i4", values=_edited(
        s.state.fstate.astype(np.int32), 2, 258)), "fstate"),
    "fstate as floats": ("relax", lambda s: dict(name="fstate", dtype="f8",
                                                 values=s.state.fstate.astype(float)), "fstate"),
    "growth 0": ("relax", lambda s: dict(name="growth", values=np.array([0.0, 1.0])), "growth"),
    "growth negative": ("relax", lambda s: dict(name="growth", values=np.array([1.0, -1.0])),
                        "growth"),
    "ft NaN": ("relax", lambda s: dict(name="ft", values=_edited(s.state.ft, 0, np.nan)), "ft"),
    "radius 0": ("relax", lambda s: dict(name="radius", values=_edited(s.state.radius, 1, 0.0)),
                 "radius"),
    "x NaN": ("fill", lambda s: dict(name="x", values=_edited(s.state.x, (3, 1), np.nan)), "x"),
    "x as strings": ("fill", lambda s: dict(name="x", dtype=str, values=s.state.x.astype(
        str).astype(object)), "x"),
    "n_disks against the arrays": ("relax", lambda s: dict(name=None, attrs={"n_disks": 99}),
                                   "n_disks"),
    "n_disks not a number": ("relax", lambda s: dict(name=None, attrs={"n_disks": "100"}),
                             "n_disks"),
    "seed negative": ("relax", lambda s: dict(name=None, attrs={"seed": -1}), "seed"),
    "seed fractional": ("relax", lambda s: dict(name=None, attrs={"seed": 1.5}), "seed"),
    "mu NaN": ("relax", lambda s: dict(name=None, attrs={"mu": np.nan}), "mu"),
    "mu negative": ("relax", lambda s: dict(name=None, attrs={"mu": -0.5}), "mu"),
    "unknown stage": ("relax", lambda s: dict(name=None, attrs={"stage": "relaxed"}), "stage"),
    "relaxed without contacts": ("relax", lambda s: dict(name="pairs", drop=True), "pairs"),
    "fill with contacts": ("compact", lambda s: dict(name=None, attrs={"stage": "fill"}), "fill"),
    "neighbour block incomplete": ("relax", lambda s: dict(name="disp", drop=True), "disp"),
    "time NaN": ("relax", lambda s: dict(name=None, attrs={"time": np.nan}), "time"),
}


@pytest.mark.parametrize("case", INCONSISTENT)
def test_an_inconsistent_sample_is_refused_naming_the_field(tmp_path, small_stages, case):
    stage, change, field = INCONSISTENT[case]
    sample = small_stages[stage]
    path = io.write_sample(sample, tmp_path / "s.nc")
    _rewrite(path, **change(sample))
    with pytest.raises(ValueError) as e:
        io.read_sample(path)
    message = str(e.value)
    assert str(path) in message and field in message and "\n" not in message, message


def _flip(data: bytes, pos: int, pattern: str, width: int = 20) -> bytes:
    b = bytearray(data)
    for k in range(pos, min(pos + width, len(b))):
        b[k] = {"xor ff": b[k] ^ 0xFF, "set ff": 0xFF, "xor 5a": b[k] ^ 0x5A}[pattern]
    return bytes(b)


def _flip_positions(data: bytes, arrays: dict, spread: int = 64) -> list:
    """Evenly spread over the file, and the middle of every array's stored bytes (found by
    their content, so that every variable is hit whatever the layout)."""
    positions = set(range(0, len(data), max(1, len(data) // spread)))
    for a in arrays.values():
        raw = np.ascontiguousarray(a).tobytes()
        if len(raw) >= 40 and data.find(raw) >= 0:
            positions.add(data.find(raw) + len(raw) // 2 - 10)
    return sorted(positions)


FLIPS = ("xor ff", "set ff", "xor 5a")


def _try_flips(path, arrays, pattern, read, same, scratch):
    """Read every damaged copy of ``path``: each must be refused in one line naming the file,
    or read back the same (``same(read(copy))``)."""
    data = path.read_bytes()
    outcomes = {"refused": 0, "unchanged": 0}
    bad = scratch / "damaged.nc"
    for pos in _flip_positions(data, arrays):
        damaged = _flip(data, pos, pattern)
        if damaged == data:
            continue
        bad.write_bytes(damaged)
        try:
            back = read(bad)
        except ValueError as e:
            assert str(bad) in str(e) and "\n" not in str(e), (pos, str(e))
            outcomes["refused"] += 1
            continue
        assert same(back), f"{pattern} at byte {pos}: read, with other values"
        outcomes["unchanged"] += 1
    assert outcomes["refused"] >= 10 and sum(outcomes.values()) >= 50, outcomes


@pytest.mark.parametrize("pattern", FLIPS)
def test_a_sample_with_flipped_bytes_is_refused_or_unchanged(tmp_path, small_stages, pattern):
    sample = small_stages["relax"]
    path = io.write_sample(sample, tmp_path / "s.nc")
    _try_flips(path, _state_arrays(sample), pattern, io.read_sample,
               lambda back: _same_sample(back, sample), tmp_path)


@pytest.fixture(scope="module")
def experiment_file(small_stages, tmp_path_factory):
    from floedem.runs.experiment import Experiment, run_experiment

    ds = run_experiment(small_stages["relax"], Experiment(e_v=-0.02, duration=0.004,
                                                          interval=0.002, snapshot_times=(0.002,)))
    return ds, io.write_atomic(ds, tmp_path_factory.mktemp("exp") / "run.nc")


def test_a_boolean_attribute_is_written_as_an_integer(tmp_path, small_stages):
    """netCDF has no boolean: a parameter record's flag (Experiment.step_check, which the
    sensitivity study stores with every field of its Experiment) is written as 0 or 1, not a
    TypeError that loses the variant's runs."""
    from floedem.runs.experiment import Experiment

    ds = xr.Dataset({"x": ("i", np.arange(3.0))},
                    attrs={**Experiment().attributes(), "flag": np.bool_(False)})
    back = io.open_dataset(io.write_atomic(ds, tmp_path / "b.nc"))
    assert back.attrs["step_check"] == 1 and back.attrs["flag"] == 0
    assert type(back.attrs["step_check"]) is not bool


def test_experiment_variables_carry_checksums_and_read_back_identical(experiment_file):
    import netCDF4

    ds, path = experiment_file
    with netCDF4.Dataset(path) as nc:
        unchecked = [k for k, v in nc.variables.items() if v.ndim and not v.filters()["fletcher32"]]
    assert unchecked == []
    back = io.open_dataset(path)
    xr.testing.assert_identical(back, ds)
    for name, var in ds.variables.items():
        assert back[name].values.tobytes() == var.values.tobytes(), name


def _same_dataset(a, b) -> bool:
    return (a.variables.keys() == b.variables.keys() and a.attrs.keys() == b.attrs.keys()
            and all(a[k].dtype == b[k].dtype and a[k].values.tobytes() == b[k].values.tobytes()
                    for k in a.variables)
            and all(np.array_equal(a.attrs[k], b.attrs[k]) for k in a.attrs))


@pytest.mark.parametrize("pattern", FLIPS)
def test_an_experiment_file_with_flipped_bytes_is_refused_or_unchanged(tmp_path, experiment_file,
                                                                       pattern):
    ds, path = experiment_file
    arrays = {k: v.values for k, v in ds.variables.items() if v.dtype.kind in "fiu"}
    _try_flips(path, arrays, pattern, io.open_dataset, lambda back: _same_dataset(back, ds),
               tmp_path)


def _without_checksums(path):
    """A copy of the file as an earlier floedem wrote it: no Fletcher-32 on any variable."""
    return _rewrite(path, None, checksums=False, out=path.with_suffix(".old"))


@pytest.mark.parametrize("attrs", [{"seed": 2}, {"mu": 0.1}, {"n_disks": 99}])
def test_a_sample_whose_attributes_changed_behind_their_checksum_is_refused(tmp_path,
                                                                            small_stages, attrs):
    import netCDF4

    path = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    with netCDF4.Dataset(path, "a") as nc:  # an edit in place: the checksum is not updated
        nc.setncatts(attrs)
    with pytest.raises(io.DamagedFileError, match=r"s\.nc: damaged file: its attributes do not "
                                                  r"match their checksum"):
        io.read_sample(path)


@pytest.mark.parametrize("attrs", [{"kv": 25.0}, {"e_v": 0.01}, {"flagged": 0, "seed": 3},
                                   {"stress/units": "kN m-1"}])
def test_an_experiment_whose_attributes_changed_behind_their_checksum_is_refused(
        tmp_path, experiment_file, attrs):
    import netCDF4

    ds, path = experiment_file
    copy = tmp_path / "run.nc"
    shutil.copy(path, copy)
    assert io.open_dataset(copy).attrs == ds.attrs  # read back whole, the checksum not in it
    with netCDF4.Dataset(copy, "a") as nc:
        for key, value in attrs.items():
            var, _, name = key.rpartition("/")
            (nc.variables[var] if var else nc).setncattr(name, value)
    with pytest.raises(io.DamagedFileError, match="its attributes do not match their checksum"):
        io.open_dataset(copy)


def test_a_sample_without_checksums_is_read_with_a_warning(tmp_path, small_stages):
    old = _without_checksums(io.write_sample(small_stages["relax"], tmp_path / "s.nc"))
    with pytest.warns(io.UncheckedFileWarning, match=r"without checksums.*rebuild"):
        back = io.read_sample(old)
    assert _same_sample(back, small_stages["relax"])


def test_an_experiment_without_checksums_is_read_with_a_warning(experiment_file):
    ds, path = experiment_file
    old = _without_checksums(path)
    with pytest.warns(io.UncheckedFileWarning, match=str(old)):
        back = io.open_dataset(old)
    assert _same_dataset(back, ds)


def test_the_cli_names_a_damaged_sample_in_one_line(tmp_path, small_stages, capsys):
    path = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    data = path.read_bytes()
    x = small_stages["relax"].state.x.tobytes()
    path.write_bytes(_flip(data, data.find(x) + len(x) // 2, "xor 5a"))
    rc, out, err = _run_cli(capsys, "experiment", "--sample", path, "--output", tmp_path / "o.nc")
    assert rc == 1 and str(path) in err and "damaged" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.nc").exists()


# --- one line where a traceback used to be --------------------------------------------------

MISSING = {
    "no mass": dict(name="mass", drop=True),
    "no v": dict(name="v", drop=True),
    "no omega": dict(name="omega", drop=True),
    "no seed": dict(name=None, attrs={"seed": None}),
    "no mu": dict(name=None, attrs={"mu": None}),
    "no n_disks": dict(name=None, attrs={"n_disks": None}),
    "no stage": dict(name=None, attrs={"stage": None}),
}


@pytest.mark.parametrize("case", MISSING)
def test_a_sample_missing_a_field_is_one_line_naming_it(tmp_path, small_stages, capsys, case):
    change = MISSING[case]
    path = _rewrite(io.write_sample(small_stages["relax"], tmp_path / "s.nc"), **change)
    rc, out, err = _run_cli(capsys, "experiment", "--sample", path, "--output", tmp_path / "o.nc")
    field = case.split()[1]
    assert rc == 1 and str(path) in err and f"'{field}'" in err, err
    assert len(err.strip().splitlines()) == 1


def test_ctrl_c_exits_130_with_one_line(tmp_path, small_stages):
    import signal
    import time

    sample = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    out = tmp_path / "run.nc"
    p = subprocess.Popen([sys.executable, "-m", "floedem", "experiment", "--sample", str(sample),
                          "--output", str(out), "--duration", "10", "--interval", "0.0005"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert "interval 1:" in p.stdout.readline()  # the kernel is running
        p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        _, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 130 and time.monotonic() - t0 < 30
    assert err.strip().splitlines() == ["floedem experiment: interrupted"], err
    assert not out.exists() and [f.name for f in tmp_path.iterdir()] == ["s.nc"]


_OOM = """
import resource, sys
sys.path.insert(0, {tests!r})
from kernel_samples import dense
from floedem import Phase, run_phase
state = dense(1000, 1000, seed=1)
vm = next(int(l.split()[1]) * 1024 for l in open("/proc/self/status") if l.startswith("VmSize"))
resource.setrlimit(resource.RLIMIT_AS, (vm + 100 * 2**20, resource.RLIM_INFINITY))
try:
    run_phase(state, Phase(duration=1e-4, interval=1e-4, strain_rate=(0.02, -0.02)))
except MemoryError as e:
    print(e)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS and /proc: Linux")
def test_out_of_memory_names_n_and_the_phase():
    """A real std::bad_alloc: a million disks under an address-space limit 100 MiB above what
    the process holds once the state is built."""
    r = subprocess.run([sys.executable, "-c", _OOM.format(tests=str(ROOT / "tests"))],
                       capture_output=True, text=True, timeout=300)
    message = r.stdout.strip()
    assert "N = 1000000" in message and "viscous_plastic" in message, (message, r.stderr)
    assert "out of memory" in message and "\n" not in message


def test_the_cli_reports_out_of_memory_in_one_line(tmp_path, small_stages, capsys, monkeypatch):
    from floedem import _kernel

    def bad_alloc(*args):
        raise MemoryError("std::bad_alloc")

    monkeypatch.setattr(_kernel, "run_phase", bad_alloc)
    sample = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    rc, out, err = _run_cli(capsys, "experiment", "--sample", sample, "--output", tmp_path / "o.nc")
    assert rc == 1 and f"N = {small_stages['relax'].state.n}" in err and "out of memory" in err
    assert len(err.strip().splitlines()) == 1


def _can_mount_tmpfs(where) -> bool:
    if os.geteuid() != 0:
        return False
    where.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(where)],
                          capture_output=True).returncode == 0


@pytest.fixture
def full_disk(tmp_path):
    """A 64 KiB tmpfs (as root); skipped where it cannot be mounted."""
    where = tmp_path / "tiny"
    if not _can_mount_tmpfs(where):
        pytest.skip("needs root to mount a tmpfs")
    yield where
    # lazily: netCDF-C keeps a file whose close failed open until the process ends
    subprocess.run(["umount", "-l", str(where)], check=True)


BIG_WRITERS = {
    "sample": lambda stages, path: io.write_sample(stages["relax"], path),
    "netcdf": lambda stages, path: io.write_atomic(xr.Dataset({"y": ("t", np.zeros(20000))}),
                                                   path),
    "csv": lambda stages, path: io.write_csv_atomic(pd.DataFrame({"a": np.arange(2e4)}), path),
    "json": lambda stages, path: io.write_json_atomic({"a": list(range(20000))}, path),
}


@pytest.mark.parametrize("writer", BIG_WRITERS)
def test_a_full_disk_says_no_space_left(full_disk, small_stages, writer):
    path = full_disk / "out.nc"
    with pytest.raises(OSError) as e:
        BIG_WRITERS[writer](small_stages, path)
    assert "no space left on device" in str(e.value) and str(path) in str(e.value), str(e.value)
    assert not path.exists()


@pytest.mark.parametrize("free, full", [(0, True), (10**9, False)])
def test_an_hdf_error_is_called_a_full_disk_only_when_the_disk_is_full(tmp_path, small_stages,
                                                                       monkeypatch, free, full):
    import collections
    import shutil as sh

    import netCDF4

    def failing_close(self):
        raise RuntimeError("NetCDF: HDF error")

    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr(netCDF4.Dataset, "__exit__", lambda self, *a: failing_close(self))
    monkeypatch.setattr(sh, "disk_usage", lambda p: usage(10**10, 10**10 - free, free))
    with pytest.raises((OSError, RuntimeError)) as e:
        io.write_sample(small_stages["fill"], tmp_path / "s.nc")
    message = str(e.value)
    assert ("no space left on device" in message) == full, message
    assert str(tmp_path / "s.nc") in message and "HDF error" in message


@pytest.mark.parametrize("setting, key, value", [
    ("safety_factor=1e6", "safety_factor", 1e6),
    ("kn=2.5E+5", "kn", 2.5e5),
    ("fill_speed=2e-2", "fill_speed", 0.02),
    ("n_disks=2e1", "n_disks", 20),
    ("n_disks=30", "n_disks", 30),
    ("compaction_mu=null", "compaction_mu", None),
    ("compaction_mu=1e-1", "compaction_mu", 0.1),
])
def test_set_reads_numbers_as_numbers(setting, key, value):
    from floedem import cli

    k, parsed = cli.parse_setting(setting)
    assert k == key and parsed == value and type(parsed) is type(value)


@pytest.mark.parametrize("setting", ["n_disks=2.5", "fill_speed=fast", "kn=", "nonsense=1",
                                     "kn"])
def test_set_refuses_what_is_not_a_value_of_the_parameter(setting):
    from floedem import cli

    with pytest.raises(ValueError, match="--set"):
        cli.parse_setting(setting)


def test_set_with_an_exponent_reaches_the_sample(tmp_path, capsys):
    rc, out, err = _run_cli(capsys, "prepare", "fill", "--mu", "0.5", "--seed", "1", "--set",
                            "n_disks=2e1", "--set", "fill_speed=2e-2", "--output",
                            tmp_path / "fill.nc")
    assert rc == 0, err
    sample = io.read_sample(tmp_path / "fill.nc")
    assert sample.state.n == 20 and sample.attrs["prep_fill_speed"] == 0.02
