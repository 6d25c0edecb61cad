"""Sample preparation: determinism, the sample's own criteria, exact continuation, errors."""

import numpy as np
import pytest

from floedem import io, run_phase, samples
from floedem.experiment import Experiment

ARRAYS = ("x", "v", "omega", "radius", "mass", "pairs", "shifts", "ft", "fstate")


def arrays_equal(a, b):
    return all(np.array_equal(a[k].values, b[k].values) for k in a.data_vars)


def test_diameters_follow_eq9():
    d = samples.draw_diameters(200_000, 0.05, np.random.default_rng(0))
    # d = <d> sqrt(1.5 - R): bounds sqrt(0.5) and sqrt(1.5), mean (1.5^1.5 - 0.5^1.5) / 1.5
    assert d.min() >= 0.05 * np.sqrt(0.5) and d.max() <= 0.05 * np.sqrt(1.5)
    assert d.mean() / 0.05 == pytest.approx((1.5**1.5 - 0.5**1.5) / 1.5, rel=2e-3)


@pytest.mark.parametrize("stage", samples.STAGES)
def test_same_seed_same_sample(small_prep, small_stages, stage):
    quiet = lambda m: None  # noqa: E731
    ds = samples.prepare_stage("fill", small_prep, 0.5, 1, log=quiet)
    for s in samples.STAGES[1: samples.STAGES.index(stage) + 1]:
        ds = samples.prepare_stage(s, small_prep, 0.5, 1, ds, log=quiet)
    assert arrays_equal(ds, small_stages[stage])
    runtime = set(io.RUNTIME_ATTRS)
    assert {k: v for k, v in ds.attrs.items() if k not in runtime} == \
        {k: v for k, v in small_stages[stage].attrs.items() if k not in runtime}


def test_different_seeds_differ(small_prep, small_stages):
    other = samples.prepare_stage("fill", small_prep, 0.5, 2, log=lambda m: None)
    assert not np.array_equal(other["x"].values, small_stages["fill"]["x"].values)
    assert not np.array_equal(other["radius"].values, small_stages["fill"]["radius"].values)


def test_fill_is_loose_without_overlaps(small_prep, small_stages):
    ds = small_stages["fill"]
    assert ds.attrs["area_fraction"] == pytest.approx(small_prep.fill_area_fraction, rel=1e-12)
    x, r, cell = ds["x"].values, ds["radius"].values, ds["cell"].values
    s = x[None, :, :] - x[:, None, :]
    s -= cell * np.round(s / cell)
    dist = np.hypot(s[..., 0], s[..., 1]) + np.eye(len(r)) * 1e9
    assert np.all(dist >= r[None, :] + r[:, None])
    momentum = (ds["mass"].values[:, None] * ds["v"].values).sum(axis=0)
    assert np.allclose(momentum, 0.0, atol=1e-15)


def test_compacted_sample_meets_its_criteria(small_prep, small_stages):
    ds = small_stages["compact"]
    target = small_prep.stop_pressure * small_prep.kn
    p_last = float(ds["compaction_pressure"].values[-1])
    assert abs(p_last / target - 1) <= small_prep.stop_tolerance
    assert ds.attrs["coordination"] >= small_prep.stop_coordination - 0.1
    # p ~ z kn delta phi / (pi d): the mean overlap follows from the target pressure
    z, phi = ds.attrs["coordination"], ds.attrs["area_fraction"]
    predicted = np.pi * small_prep.stop_pressure / (z * phi)
    assert ds.attrs["overlap_mean"] == pytest.approx(predicted, rel=0.25)
    assert ds.attrs["overlap_mean"] < 0.05  # the physically sensible bound of the calibration
    # the pressure rose steeply at the end: the densest state, not a loose one
    assert 0.8 < ds.attrs["area_fraction"] < 0.95


def test_relaxed_sample_is_at_rest(small_prep, small_stages):
    ds = small_stages["relax"]
    speed = np.hypot(*ds["v"].values.T)
    assert speed.max() <= small_prep.rest_speed
    # relaxation keeps the geometry: same area fraction as the compacted sample
    assert ds.attrs["area_fraction"] == pytest.approx(small_stages["compact"].attrs["area_fraction"])
    for name in ("compaction_pressure", "compaction_area_fraction"):
        assert name in ds and ds[name].attrs["units"]


def test_every_variable_has_units_and_long_name(small_stages):
    for ds in small_stages.values():
        for name, var in ds.data_vars.items():
            assert var.attrs.get("units") and var.attrs.get("long_name"), name
        assert ds.attrs["kernel_hash"]


def test_sample_continues_bitwise_after_a_round_trip(tmp_path, small_stages):
    path = io.write_atomic(small_stages["relax"], tmp_path / "s.nc")
    loaded = io.state_from_dataset(io.open_dataset(path))
    direct = io.state_from_dataset(small_stages["relax"])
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
        samples.prepare_stage("compact", prep, 0.5, 1, small_stages["fill"], log=lambda m: None)


def test_never_coming_to_rest_is_an_error(small_stages):
    prep = samples.Preparation(n_disks=100, relax_max_time=0.005, relax_interval=0.005,
                               rest_speed=1e-12)
    with pytest.raises(RuntimeError, match="rest"):
        samples.prepare_stage("relax", prep, 0.5, 1, small_stages["compact"], log=lambda m: None)


def test_wrong_stage_is_an_error(small_prep, small_stages):
    with pytest.raises(ValueError, match="stage"):
        samples.prepare_stage("relax", small_prep, 0.5, 1, small_stages["fill"])


def test_doubled_sample_has_twice_n_and_area(small_prep, small_stages):
    doubled = samples.prepare_stage("fill", small_prep.doubled(), 0.5, 1, log=lambda m: None)
    assert doubled.attrs["n_disks"] == 2 * small_stages["fill"].attrs["n_disks"]
    area = lambda ds: float(np.prod(ds["cell"].values))  # noqa: E731
    ratio = area(doubled) / area(small_stages["fill"])
    # same fill area fraction: the area ratio is the ratio of total disk areas, about 2
    disk_area = lambda ds: float(np.sum(ds["radius"].values ** 2))  # noqa: E731
    assert ratio == pytest.approx(disk_area(doubled) / disk_area(small_stages["fill"]), rel=1e-12)
    assert ratio == pytest.approx(2.0, rel=0.15)
