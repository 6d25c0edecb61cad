"""One experiment: the netCDF it writes, the command line, and its errors."""

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from floedem.core import SolverSettings
from floedem.data import io
from floedem.analysis import yield_point
from floedem.runs.experiment import Experiment, run_experiment

SHORT = dict(duration=0.006, interval=0.002)


@pytest.fixture(scope="module")
def pure_shear(small_stages):
    return run_experiment(small_stages["relax"], Experiment(e_v=-0.02, **SHORT))


def test_layout_units_and_provenance(pure_shear):
    ds = pure_shear
    assert ds.sizes["interval"] == 3
    assert ds["stress"].dims == ("interval", "i", "j")
    assert np.allclose(ds["time"].values, [0.002, 0.004, 0.006], rtol=1e-12)
    for name, var in ds.data_vars.items():
        assert var.attrs["units"] and var.attrs["long_name"], name
    assert ds["stress"].attrs["units"] == "N m-1"
    for key in ("mu", "kv", "e_c", "e_v", "orientation", "seed", "dt", "steps", "kernel_hash",
                "wall_time_s", "pstar", "sample_file"):
        assert key in ds.attrs, key
    assert ds.attrs["steps"] == round(ds.attrs["duration"] / ds.attrs["dt"])


def test_parts_add_up_and_shear_is_deviatoric(pure_shear):
    ds = pure_shear
    total = ds["stress"].values
    assert np.allclose(ds["stress_normal"].values + ds["stress_tangential"].values, total,
                       rtol=1e-12, atol=0)
    p = yield_point(ds)
    # pure shear (convergence on x, divergence on y): sigma_xx is the larger principal stress
    assert p["sigma_c"] > p["sigma_v"] > 0 and abs(p["angle"]) < 10


def test_orientations_exchange_the_axes(small_stages, pure_shear):
    y = run_experiment(small_stages["relax"], Experiment(e_v=-0.02, orientation="y", **SHORT))
    sx, sy = pure_shear["stress"].values[1:].mean(axis=0), y["stress"].values[1:].mean(axis=0)
    # a different sample orientation, not a mirror image: the roles swap within the spread
    assert sy[1, 1] > sy[0, 0]
    assert sy[1, 1] == pytest.approx(sx[0, 0], rel=0.5)
    assert yield_point(y)["sigma_c"] == pytest.approx(yield_point(pure_shear)["sigma_c"], rel=0.5)


def test_cli_writes_the_same_file_as_the_function(tmp_path, small_stages, pure_shear):
    sample = io.write_sample(small_stages["relax"], tmp_path / "sample.nc")
    out = tmp_path / "run.nc"
    subprocess.run([sys.executable, "-m", "floedem", "experiment", "--sample", str(sample),
                    "--output", str(out), "--e-v", "-0.02", "--duration", "0.006",
                    "--interval", "0.002"], check=True, capture_output=True)
    ds = io.open_dataset(out)
    for name in pure_shear.data_vars:
        assert np.array_equal(ds[name].values, pure_shear[name].values), name


def test_cli_reports_bad_input_clearly(tmp_path, small_stages):
    sample = io.write_sample(small_stages["relax"], tmp_path / "sample.nc")
    r = subprocess.run([sys.executable, "-m", "floedem", "experiment", "--sample", str(sample),
                        "--output", str(tmp_path / "x.nc"), "--duration", "0.005",
                        "--interval", "0.002"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 1
    assert "interval" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.nc").exists()


@pytest.mark.parametrize("content, message", [
    (None, "No such file"), (b"not netCDF", "Unknown file format"),
])
def test_cli_reports_a_missing_or_unreadable_sample_clearly(tmp_path, content, message):
    sample = tmp_path / "sample.nc"
    if content is not None:
        sample.write_bytes(content)
    for command in (["experiment", "--sample", str(sample)],
                    ["prepare", "relax", "--mu", "0.5", "--seed", "1", "--input", str(sample)]):
        r = subprocess.run([sys.executable, "-m", "floedem", *command, "--output",
                            str(tmp_path / "x.nc")], capture_output=True, text=True,
                           cwd=tmp_path)
        assert r.returncode == 1, command
        assert message in r.stderr and "sample.nc" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.nc").exists()


def test_experiments_need_a_relaxed_sample(small_stages):
    with pytest.raises(ValueError, match="relaxed"):
        run_experiment(small_stages["compact"], Experiment(**SHORT))


def test_bad_orientation(small_stages):
    with pytest.raises(ValueError, match="orientation"):
        run_experiment(small_stages["relax"], Experiment(orientation="z", **SHORT))


def test_snapshot_records_the_contact_network(small_stages):
    ds = run_experiment(small_stages["relax"], Experiment(snapshot_times=(0.002,), **SHORT))
    fn = ds["snapshot_0_fn"].values
    assert fn.size > 0 and np.all((fn >= 0) & (fn <= ds.attrs["pstar"]))
    normal = ds["snapshot_0_normal"].values
    assert np.allclose(np.hypot(normal[:, 0], normal[:, 1]), 1.0, rtol=1e-12)


def _overlapping_pairs(x, radius, cell):
    """The pairs (i < j) whose centre distance (minimum image) is below r_i + r_j: the slow
    way, every pair."""
    d = x[:, None, :] - x[None, :, :]
    d -= cell * np.round(d / cell)
    dist = np.hypot(d[..., 0], d[..., 1])
    i, j = np.nonzero(np.triu(dist < radius[:, None] + radius[None, :], k=1))
    return set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("scheme", [dict(), dict(scheme="implicit", safety_factor=5.0,
                                                 solver=dict(tangential="implicit", max_sweeps=20))])
def test_records_leave_the_run_bitwise_and_hold_the_overlapping_pairs(small_stages, tmp_path,
                                                                      scheme):
    """The contacts recorded at the first and last interval ends (record_* variables) change no
    bit of the run; they are the overlapping pairs of the disks at that step (a snapshot at the
    same time has the positions), and come back from a written file."""
    from floedem.runs.experiment import records

    plain = run_experiment(small_stages["relax"], Experiment(**SHORT, **scheme))
    rec = run_experiment(small_stages["relax"], Experiment(**SHORT, **scheme, record_intervals=(0, -1)))
    for name in plain.data_vars:
        assert plain[name].values.tobytes() == rec[name].values.tobytes(), name
    assert {n for n in rec.data_vars} - set(plain.data_vars) == {
        "record_interval", "record_time", "record_count", "record_pairs", "record_normal",
        "record_fn"}
    assert rec["record_interval"].values.tolist() == [0, 2]
    steps = rec.attrs["interval_steps"]
    assert np.allclose(rec["record_time"].values, [(steps - 1) * rec.attrs["dt"],
                                                   (3 * steps - 1) * rec.attrs["dt"]], rtol=1e-12)
    assert rec["record_count"].attrs["sample_dimension"] == "record_contact"
    last_time = float(rec["record_time"].values[-1])
    both = run_experiment(small_stages["relax"], Experiment(**SHORT, **scheme, record_intervals=(-1,),
                                                            snapshot_times=(last_time,)))
    got = records(io.open_dataset(io.write_atomic(both, tmp_path / "run.nc")))
    assert len(got) == 1 and got[0]["interval"] == 2
    pairs = {tuple(sorted(p)) for p in got[0]["pairs"].tolist()}
    x = both["snapshot_0_x"].values
    assert pairs == _overlapping_pairs(x, both["radius"].values, both["snapshot_0_cell"].values)
    assert len(pairs) == len(got[0]["pairs"]) == int(both["record_count"].values[0])
    fn = got[0]["fn"]
    assert np.all((fn >= 0) & (fn <= rec.attrs["pstar"]))
    assert np.array_equal(fn, both["snapshot_0_fn"].values)
    assert np.array_equal(got[0]["normal"], both["snapshot_0_normal"].values)


def test_atomic_write_leaves_nothing_on_failure(tmp_path, pure_shear, monkeypatch):
    target = tmp_path / "run.nc"

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(type(pure_shear), "to_netcdf", boom)
    with pytest.raises(OSError):
        io.write_atomic(pure_shear, target)
    assert list(tmp_path.iterdir()) == []


def test_runs_of_different_samples_assemble_into_one_curve(small_prep, small_stages):
    from floedem import analysis
    from floedem.runs import samples
    other = samples.prepare_stage("fill", small_prep, 0.5, 2)
    for stage in ("compact", "relax"):
        other = samples.prepare_stage(stage, small_prep, 0.5, 2, other)
    runs = [run_experiment(s, Experiment(e_v=ev, **SHORT))
            for s in (small_stages["relax"], other) for ev in (0.02, -0.02)]
    # the nominal <d> is shared; each sample's own mean diameter differs
    assert runs[0].attrs["mean_diameter"] == runs[2].attrs["mean_diameter"]
    assert runs[0].attrs["sample_mean_diameter"] != runs[2].attrs["sample_mean_diameter"]
    yc = analysis.assemble(runs, "friction", "mu")
    assert yc["n_runs"].values.tolist() == [[2, 2]]


# --- the command line is generated from the Experiment fields --------------------------------

def test_every_public_experiment_field_has_an_option():
    from floedem import cli

    ap = cli.parser()
    sub = ap._subparsers._group_actions[0].choices["experiment"]
    options = {o for a in sub._actions for o in a.option_strings}
    solver = [f"solver_{name}" for name in SolverSettings.names()]  # --solver-tolerance, ...
    for name in [f.name for f in dataclasses.fields(Experiment) if f.name != "solver"] + solver:
        if name not in cli.HIDDEN_FIELDS:
            assert cli.option_name(name) in options, name
    a = ap.parse_args(["experiment", "--sample", "s.nc", "--output", "o.nc"])
    defaults = Experiment()
    for f in dataclasses.fields(Experiment):
        if f.name not in (*cli.HIDDEN_FIELDS, "mu", "snapshot_times", "solver"):
            assert getattr(a, f.name) == getattr(defaults, f.name), f.name
    for name in SolverSettings.names():
        assert getattr(a, f"solver_{name}") == getattr(defaults.solver, name), name


@pytest.mark.parametrize("argv", [
    # today's invocations in tests/ and the README
    ["experiment", "--sample", "s.nc", "--output", "o.nc", "--e-v", "-0.02", "--duration",
     "0.006", "--interval", "0.002"],
    ["experiment", "--sample", "s.nc", "--output", "o.nc", "--kv", "2000", "--scheme",
     "implicit", "--solver-tolerance", "1e-4", "--solver-max-sweeps", "50",
     "--solver-relaxation", "1.2", "--solver-fail-factor", "inf", "--safety-factor", "0.5",
     "--margin", "0.2", "--ks", "2.5e5", "--pstar", "0.00625", "--mu", "0.5", "--e-c", "0.02",
     "--orientation", "y", "--snapshot", "0.01", "--snapshot", "0.02"],
    ["prepare", "relax", "--mu", "0.5", "--seed", "1", "--input", "c.nc", "--output", "r.nc",
     "--config", "c.yaml", "--set", "kn=1e6"],
    ["overhead", "."],
])
def test_todays_invocations_still_parse(argv):
    from floedem import cli

    a = cli.parser().parse_args(argv)
    if argv[0] == "experiment" and "--snapshot" in argv:
        assert a.snapshot_times == [0.01, 0.02] and a.orientation == "y"
        assert math.isinf(a.solver_fail_factor) and a.solver_max_sweeps == 50


def test_the_version_is_the_package_metadata():
    from importlib.metadata import version

    import floedem

    assert floedem.__version__ == version("floedem")
