"""The checksums of sample and experiment files (floedem.data.io): every array carries its
Fletcher-32 checksum and the attributes theirs, so that flipped bytes or an edit behind the
checksum are refused, naming the file, or read back bitwise unchanged; a file without
checksums is read with a warning."""

import shutil

import numpy as np
import pytest
import xarray as xr

from damaged_files import flip, rewrite, same_sample, state_arrays
from floedem.data import io


def test_sample_variables_carry_checksums_and_the_arrays_are_unchanged(tmp_path, small_stages):
    import netCDF4

    for stage, sample in small_stages.items():
        path = io.write_sample(sample, tmp_path / f"{stage}.nc")
        with netCDF4.Dataset(path) as nc:
            unchecked = [k for k, v in nc.variables.items()
                         if v.ndim and not v.filters()["fletcher32"]]
        assert unchecked == [], stage
        assert same_sample(io.read_sample(path), sample), stage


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
        damaged = flip(data, pos, pattern)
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
    _try_flips(path, state_arrays(sample), pattern, io.read_sample,
               lambda back: same_sample(back, sample), tmp_path)


@pytest.fixture(scope="module")
def experiment_file(small_stages, tmp_path_factory):
    from floedem.runs.experiment import Experiment, run_experiment

    ds = run_experiment(small_stages["relax"], Experiment(e_v=-0.02, duration=0.004,
                                                          interval=0.002, snapshot_times=(0.002,)))
    return ds, io.write_atomic(ds, tmp_path_factory.mktemp("exp") / "run.nc")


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
    return rewrite(path, None, checksums=False, out=path.with_suffix(".old"))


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
    assert same_sample(back, small_stages["relax"])


def test_an_experiment_without_checksums_is_read_with_a_warning(experiment_file):
    ds, path = experiment_file
    old = _without_checksums(path)
    with pytest.warns(io.UncheckedFileWarning, match=str(old)):
        back = io.open_dataset(old)
    assert _same_dataset(back, ds)
