"""Sample preparation: determinism, the sample's own criteria, exact continuation, the sample
files (netCDF4 alone), errors."""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from floedem.data import io, variables
from floedem import run_phase
from floedem.runs import samples
from floedem.runs.experiment import Experiment


def arrays_equal(a: io.Sample, b: io.Sample) -> bool:
    """Every array of two samples, bit for bit (state and compaction history)."""
    def arrays(s):
        out = {k: getattr(s.state, k) for k in variables.STATE if getattr(s.state, k) is not None}
        out.update({f"compaction_{k}": v for k, v in s.history.items()})
        return out
    a, b = arrays(a), arrays(b)
    return a.keys() == b.keys() and all(
        a[k].dtype == b[k].dtype and a[k].tobytes() == b[k].tobytes() for k in a)


def test_diameters_follow_eq9():
    d = samples.draw_diameters(200_000, 0.05, np.random.default_rng(0))
    # d = <d> sqrt(1.5 - R): bounds sqrt(0.5) and sqrt(1.5), mean (1.5^1.5 - 0.5^1.5) / 1.5
    assert d.min() >= 0.05 * np.sqrt(0.5) and d.max() <= 0.05 * np.sqrt(1.5)
    assert d.mean() / 0.05 == pytest.approx((1.5**1.5 - 0.5**1.5) / 1.5, rel=2e-3)


@pytest.mark.parametrize("stage", samples.STAGES)
def test_same_seed_same_sample(small_prep, small_stages, stage):
    sample = samples.prepare_stage("fill", small_prep, 0.5, 1)
    for s in samples.STAGES[1: samples.STAGES.index(stage) + 1]:
        sample = samples.prepare_stage(s, small_prep, 0.5, 1, sample)
    assert arrays_equal(sample, small_stages[stage])
    runtime = set(io.RUNTIME_ATTRS)
    assert {k: v for k, v in sample.attrs.items() if k not in runtime} == \
        {k: v for k, v in small_stages[stage].attrs.items() if k not in runtime}


def test_different_seeds_differ(small_prep, small_stages):
    other = samples.prepare_stage("fill", small_prep, 0.5, 2)
    assert not np.array_equal(other.state.x, small_stages["fill"].state.x)
    assert not np.array_equal(other.state.radius, small_stages["fill"].state.radius)


def test_fill_is_loose_without_overlaps(small_prep, small_stages):
    sample = small_stages["fill"]
    assert sample.attrs["area_fraction"] == pytest.approx(small_prep.fill_area_fraction, rel=1e-12)
    x, r, cell = sample.state.x, sample.state.radius, sample.state.cell
    s = x[None, :, :] - x[:, None, :]
    s -= cell * np.round(s / cell)
    dist = np.hypot(s[..., 0], s[..., 1]) + np.eye(len(r)) * 1e9
    assert np.all(dist >= r[None, :] + r[:, None])
    momentum = (sample.state.mass[:, None] * sample.state.v).sum(axis=0)
    assert np.allclose(momentum, 0.0, atol=1e-15)


def test_compacted_sample_meets_its_criteria(small_prep, small_stages):
    sample = small_stages["compact"]
    target = small_prep.stop_pressure * small_prep.kn
    p_last = float(sample.history["pressure"][-1])
    assert abs(p_last / target - 1) <= small_prep.stop_tolerance
    assert sample.attrs["coordination"] >= small_prep.stop_coordination - 0.1
    # p ~ z kn delta phi / (pi d): the mean overlap follows from the target pressure
    z, phi = sample.attrs["coordination"], sample.attrs["area_fraction"]
    predicted = np.pi * small_prep.stop_pressure / (z * phi)
    assert sample.attrs["overlap_mean"] == pytest.approx(predicted, rel=0.25)
    assert sample.attrs["overlap_mean"] < 0.05  # the physically sensible bound of the calibration
    # the pressure rose steeply at the end: the densest state, not a loose one
    assert 0.8 < sample.attrs["area_fraction"] < 0.95


def test_relaxed_sample_is_at_rest(small_prep, small_stages):
    sample = small_stages["relax"]
    speed = np.hypot(*sample.state.v.T)
    assert speed.max() <= small_prep.rest_speed
    # relaxation keeps the geometry: same area fraction as the compacted sample
    assert sample.attrs["area_fraction"] == pytest.approx(small_stages["compact"].attrs["area_fraction"])
    assert set(sample.history) == set(variables.SAMPLE_HISTORY)


@pytest.mark.parametrize("stage", samples.STAGES)
def test_a_sample_file_reads_back_bitwise(tmp_path, small_stages, stage):
    path = io.write_sample(small_stages[stage], tmp_path / "s.nc")
    loaded = io.read_sample(path)
    assert arrays_equal(loaded, small_stages[stage])
    assert loaded.attrs == small_stages[stage].attrs
    assert (loaded.state.time, loaded.state.pressure_prev) == \
        (small_stages[stage].state.time, small_stages[stage].state.pressure_prev)
    assert [p.name for p in tmp_path.iterdir()] == ["s.nc"]  # no temporary left behind


def test_sample_files_open_with_xarray_with_units(tmp_path, small_stages):
    """The netCDF4-only writer gives the documented layout (results/README.md)."""
    for stage, sample in small_stages.items():
        with xr.open_dataset(io.write_sample(sample, tmp_path / f"{stage}.nc")) as ds:
            assert list(ds["axis"].values) == ["x", "y"]
            assert ds["x"].dims == ("disk", "axis") and ds.sizes["disk"] == sample.state.n
            for name, var in ds.data_vars.items():
                assert var.attrs.get("units") and var.attrs.get("long_name"), name
            assert ds.attrs["stage"] == stage and ds.attrs["kernel_hash"]
            assert ds.attrs["time"] == sample.state.time
            assert np.array_equal(ds["x"].values, sample.state.x)
            if sample.state.pairs is not None:
                assert ds["pairs"].dims == ("pair", "pair_end")
                assert list(ds["pair_end"].values) == ["i", "j"]
                assert np.array_equal(ds["pairs"].values, sample.state.pairs)
            for name, a in sample.history.items():
                assert np.array_equal(ds[f"compaction_{name}"].values, a)
        if stage == "relax":
            assert ds.sizes["compaction_interval"] == len(sample.history["time"])


def test_a_non_finite_sample_is_never_written(tmp_path, small_stages):
    bad = small_stages["relax"].state.copy()
    bad.v[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite.*'v'"):
        io.write_sample(io.Sample(bad, dict(small_stages["relax"].attrs)), tmp_path / "s.nc")
    assert list(tmp_path.iterdir()) == []


def test_a_file_that_is_not_a_sample_is_refused(tmp_path):
    path = tmp_path / "other.nc"
    io.write_atomic(xr.Dataset({"y": ("t", np.zeros(3))}), path)
    with pytest.raises(ValueError, match="not a floedem sample"):
        io.read_sample(path)


def test_sample_continues_bitwise_after_a_round_trip(tmp_path, small_stages):
    loaded = io.read_sample(io.write_sample(small_stages["relax"], tmp_path / "s.nc")).state
    direct = small_stages["relax"].state.copy()
    phase = Experiment(e_v=-0.02, duration=0.004, interval=0.002).phase()
    a, ra = run_phase(direct, phase)
    b, rb = run_phase(loaded, phase)
    for k in ("x", "v", "omega", "ft"):
        assert np.array_equal(getattr(a, k), getattr(b, k))
    assert np.array_equal(ra.intervals["stress"], rb.intervals["stress"])


@pytest.mark.parametrize("key, value", [
    ("kn", -1.0), ("fill_area_fraction", 0.7), ("n_disks", 1.5), ("stop_tolerance", 2.0),
    ("rest_speed", float("nan")),
])
def test_bad_config_names_the_key(key, value):
    with pytest.raises(ValueError, match=key):
        samples.Preparation.from_config({key: value})


def test_unknown_key_is_an_error():
    with pytest.raises(ValueError, match="stop_presure"):
        samples.Preparation.from_config({"stop_presure": 0.03})


def test_never_reaching_the_densest_state_is_an_error(small_stages):
    prep = samples.Preparation(n_disks=100, compaction_max_time=0.01, compaction_interval=0.005)
    with pytest.raises(RuntimeError, match="densest state"):
        samples.prepare_stage("compact", prep, 0.5, 1, small_stages["fill"])


def test_never_coming_to_rest_is_an_error(small_stages):
    prep = samples.Preparation(n_disks=100, relax_max_time=0.005, relax_interval=0.005,
                               rest_speed=1e-12)
    with pytest.raises(RuntimeError, match="rest"):
        samples.prepare_stage("relax", prep, 0.5, 1, small_stages["compact"])


def test_wrong_stage_is_an_error(small_prep, small_stages):
    with pytest.raises(ValueError, match="stage"):
        samples.prepare_stage("relax", small_prep, 0.5, 1, small_stages["fill"])


def test_doubled_sample_has_twice_n_and_area(small_prep, small_stages):
    doubled = samples.prepare_stage("fill", small_prep.doubled(), 0.5, 1)
    assert doubled.attrs["n_disks"] == 2 * small_stages["fill"].attrs["n_disks"]
    area = lambda s: float(np.prod(s.state.cell))  # noqa: E731
    ratio = area(doubled) / area(small_stages["fill"])
    # same fill area fraction: the area ratio is the ratio of total disk areas, about 2
    disk_area = lambda s: float(np.sum(s.state.radius ** 2))  # noqa: E731
    assert ratio == pytest.approx(disk_area(doubled) / disk_area(small_stages["fill"]), rel=1e-12)
    assert ratio == pytest.approx(2.0, rel=0.15)


def test_sample_file_names():
    assert samples.sample_name(None, 1000, 3) == "N1000_seed3.nc"   # the fill: no friction
    assert samples.sample_name(0.0, 1000, 3) == "mu0_N1000_seed3.nc"
    assert samples.sample_name(0.5, 2000, 1) == "mu0.5_N2000_seed1.nc"


def test_the_default_compaction_is_frictionless():
    assert samples.Preparation().compaction_mu == 0.0


def test_frictionless_compaction_builds_no_tangential_force(small_stages):
    """Friction 0 caps the tangential spring at mu |Fn| = 0: no tangential force, so no torque
    and no spin, on a network with many contacts."""
    compact = small_stages["compact"]
    assert compact.attrs["contacts"] > compact.attrs["n_disks"]
    assert compact.state.ft.size > 0 and np.all(compact.state.ft == 0.0)
    assert np.all(compact.state.omega == 0.0)
    assert compact.attrs["prep_compaction_mu"] == 0.0 and "mu" not in compact.attrs


@pytest.mark.parametrize("mu", [None, 0.1, 1.0])
def test_the_compaction_is_the_same_whatever_the_sample_mu(small_prep, small_stages, mu):
    again = samples.prepare_stage("compact", small_prep, mu, 1, small_stages["fill"])
    assert arrays_equal(again, small_stages["compact"])
    runtime = set(io.RUNTIME_ATTRS)
    assert {k: v for k, v in again.attrs.items() if k not in runtime} == \
        {k: v for k, v in small_stages["compact"].attrs.items() if k not in runtime}


def test_every_mu_relaxes_from_the_same_compaction(small_prep, small_stages):
    relaxed = {mu: samples.prepare_stage("relax", small_prep, mu, 1, small_stages["compact"])
               for mu in (0.1, 1.0)}
    for mu, s in relaxed.items():
        assert s.attrs["mu"] == mu and s.attrs["prep_compaction_mu"] == 0.0
        # the relaxation's tangential force obeys its own Coulomb cap mu |Fn| <= mu P* (eq. 7)
        assert np.abs(s.state.ft).max() <= mu * small_prep.pstar
        assert np.array_equal(s.state.cell, small_stages["compact"].state.cell)
    # friction enters with the relaxation: the same compacted sample comes to rest differently
    assert not np.array_equal(relaxed[0.1].state.x, relaxed[1.0].state.x)


def test_compacting_with_the_sample_friction_is_a_departure_kept_as_an_option(small_prep, small_stages):
    own = dataclasses.replace(small_prep, compaction_mu=None)
    with pytest.raises(ValueError, match="compaction_mu is null"):
        samples.prepare_stage("compact", own, None, 1, small_stages["fill"])
    frictional = samples.prepare_stage("compact", own, 0.5, 1, small_stages["fill"])
    assert frictional.attrs["prep_compaction_mu"] == 0.5
    assert np.any(frictional.state.ft != 0.0)
    # the sample's own friction of 0 is the paper's compaction, bit for bit
    assert arrays_equal(samples.prepare_stage("compact", own, 0.0, 1, small_stages["fill"]),
                        small_stages["compact"])
    # a relaxation of another friction cannot start from it
    samples.check_source(frictional, own, 0.5, 1, "compact")
    with pytest.raises(ValueError, match="compaction_mu = 0.5 in the sample, 0.1 requested"):
        samples.prepare_stage("relax", own, 0.1, 1, frictional)
    with pytest.raises(ValueError, match="compaction_mu = 0.5 in the sample, 0 requested"):
        samples.prepare_stage("relax", small_prep, 0.5, 1, frictional)


def test_a_source_of_another_preparation_or_seed_is_refused(small_prep, small_stages):
    other = dataclasses.replace(small_prep, stop_pressure=0.05)
    with pytest.raises(ValueError, match="stop_pressure = 0.03 in the sample, 0.05 requested"):
        samples.prepare_stage("relax", other, 0.5, 1, small_stages["compact"])
    with pytest.raises(ValueError, match="fill_speed = 0.01 in the sample, 0.02 requested"):
        samples.prepare_stage("compact", dataclasses.replace(small_prep, fill_speed=0.02), None, 1,
                              small_stages["fill"])
    with pytest.raises(ValueError, match="seed 1, the requested seed is 2"):
        samples.prepare_stage("relax", small_prep, 0.5, 2, small_stages["compact"])
    with pytest.raises(ValueError, match="needs the sample's friction"):
        samples.prepare_stage("relax", small_prep, None, 1, small_stages["compact"])


def test_cli_prepares_without_mu_until_the_relaxation(tmp_path, small_stages):
    def prepare(*args):
        return subprocess.run([sys.executable, "-m", "floedem", "prepare", *args, "--seed", "1",
                               "--set", "n_disks=100"], capture_output=True, text=True, cwd=tmp_path)

    assert prepare("fill", "--output", "fill.nc").returncode == 0
    assert prepare("compact", "--input", "fill.nc", "--output", "compact.nc").returncode == 0
    assert arrays_equal(io.read_sample(tmp_path / "compact.nc"), small_stages["compact"])
    r = prepare("relax", "--input", "compact.nc", "--output", "relax.nc")
    assert r.returncode == 1 and "friction mu" in r.stderr and "Traceback" not in r.stderr
    # today's commands, with --mu at every stage, still work
    assert prepare("compact", "--mu", "0.5", "--input", "fill.nc", "--output", "c2.nc").returncode == 0
    assert arrays_equal(io.read_sample(tmp_path / "c2.nc"), small_stages["compact"])
