"""The digests of every variable's data (floedem.data.digests): a file changed by anything but
floedem's writer (netCDF4 and xarray recompute HDF5's Fletcher-32) is refused naming the file
and the variable; a file that claims the current format without them is refused; an older
format is read with a warning; a product records the digests of the files it was made from
(a CSV in a sidecar) and is refused when one of them changed since."""

import shutil

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from damaged_files import same_sample
from floedem.analysis import assemble, load_yield_curve
from floedem.data import digests, io


@pytest.fixture(scope="module")
def experiments(small_stages, tmp_path_factory):
    """Two experiment files of one small sample (pure shear in x and y) and the sample file."""
    from floedem.runs.experiment import Experiment, run_experiment

    folder = tmp_path_factory.mktemp("digests")
    sample = io.write_sample(small_stages["relax"], folder / "relax.nc")
    paths = []
    for o in ("x", "y"):
        ds = run_experiment(small_stages["relax"], Experiment(e_v=-0.02, duration=0.004,
                                                              interval=0.002, orientation=o))
        paths.append(io.write_atomic(ds, folder / f"run_{o}.nc", inputs=[sample]))
    return sample, paths


def _copy(path, tmp_path):
    return shutil.copy(path, tmp_path / path.name)


def _edit(path, name, change):
    """Change a variable's data in place with netCDF4, which recomputes the Fletcher-32
    checksums: what a hand edit does."""
    import netCDF4

    with netCDF4.Dataset(path, "a") as nc:
        var = nc.variables[name]
        var[...] = change(var[...])


def test_data_digest_is_of_the_bytes_as_stored_with_dtype_shape_and_dimensions():
    a = np.arange(6, dtype="<f8").reshape(2, 3)
    d = digests.data_digest(a, ("p", "q"))
    assert digests.data_digest(a.astype(">f8"), ("p", "q")) == d  # little-endian either way
    assert digests.data_digest(np.asfortranarray(a), ("p", "q")) == d  # C order either way
    others = [digests.data_digest(a, ("p", "r")), digests.data_digest(a.reshape(3, 2), ("p", "q")),
              digests.data_digest(a.astype("<f4"), ("p", "q")),
              digests.data_digest(a.ravel(), ("p",))]
    assert len({d, *others}) == 5


@pytest.mark.parametrize("name, change", [("stress", lambda a: 2 * a),
                                          ("overlaps", lambda a: a + 1),
                                          ("time", lambda a: a * (1 + 1e-15))])
def test_an_experiment_edited_with_netcdf4_is_refused_naming_the_file_and_variable(
        experiments, tmp_path, name, change):
    path = _copy(experiments[1][0], tmp_path)
    _edit(path, name, change)
    with pytest.raises(io.DamagedFileError) as e:
        io.open_dataset(path)
    assert str(e.value).startswith(f"{path}: edited file: variable {name!r} does not match its "
                                   "digest") and "\n" not in str(e.value)


def test_a_sample_edited_with_netcdf4_is_refused_naming_the_variable(small_stages, tmp_path):
    path = io.write_sample(small_stages["relax"], tmp_path / "s.nc")
    assert same_sample(io.read_sample(path), small_stages["relax"])
    _edit(path, "v", lambda a: a + 1e-3)
    with pytest.raises(io.DamagedFileError, match=r"s\.nc: edited file: variable 'v' does not "
                                                  r"match its digest"):
        io.read_sample(path)


def test_a_yield_curve_edited_with_netcdf4_is_refused(experiments, tmp_path):
    yc = assemble([io.open_dataset(p) for p in experiments[1]], "damping", "kv")
    path = io.write_atomic(yc, tmp_path / "damping.nc", inputs=experiments[1])
    assert load_yield_curve(path)["sigma_c"].values.tobytes() == yc["sigma_c"].values.tobytes()
    _edit(path, "sigma_c", lambda a: np.ones_like(a))
    with pytest.raises(io.DamagedFileError, match="variable 'sigma_c' does not match its digest"):
        load_yield_curve(path)


def test_an_xarray_edit_that_keeps_the_attributes_is_refused(experiments, tmp_path):
    with xr.open_dataset(experiments[1][0]) as ds:
        ds = ds.load()
    ds["stress"] = (2 * ds["stress"]).assign_attrs(ds["stress"].attrs)
    ds.to_netcdf(tmp_path / "edited.nc")
    with pytest.raises(io.DamagedFileError, match="variable 'stress' does not match its digest"):
        io.open_dataset(tmp_path / "edited.nc")


def test_a_file_of_the_current_format_without_a_digest_is_refused(experiments, tmp_path):
    import netCDF4

    path = _copy(experiments[1][0], tmp_path)
    with netCDF4.Dataset(path, "a") as nc:  # the digest dropped, the attributes signed again
        nc.variables["stress"].delncattr(digests.DIGEST)
        nc.setncattr(io.ATTRIBUTES_CHECKSUM, io.attributes_checksum(nc))
    with pytest.raises(io.DamagedFileError, match=r"variable 'stress' has no digest, though the "
                                                  r"file claims format 2"):
        io.open_dataset(path)


def _format_1(path):
    """A copy of the file as the floedem before the digests wrote it: Fletcher-32 on, the
    attributes signed, no format and no digests."""
    import netCDF4

    old = shutil.copy(path, path.with_suffix(".v1"))
    with netCDF4.Dataset(old, "a") as nc:
        nc.delncattr(digests.FORMAT_ATTR)
        for var in nc.variables.values():
            var.delncattr(digests.DIGEST)
        nc.setncattr(io.ATTRIBUTES_CHECKSUM, io.attributes_checksum(nc))
    return old


def test_a_file_of_the_older_format_is_read_with_a_warning(experiments, small_stages, tmp_path):
    old = _format_1(_copy(experiments[1][0], tmp_path))
    with pytest.warns(io.UncheckedFileWarning, match=r"file format 1, before the data digests"):
        io.open_dataset(old)
    sample = _format_1(io.write_sample(small_stages["relax"], tmp_path / "s.nc"))
    with pytest.warns(io.UncheckedFileWarning, match=r"file format 1, before the data digests"):
        assert same_sample(io.read_sample(sample), small_stages["relax"])


def test_digests_are_not_read_into_the_dataset_and_arrays_are_unchanged(experiments):
    ds = io.open_dataset(experiments[1][0])
    assert digests.FORMAT_ATTR not in ds.attrs and io.ATTRIBUTES_CHECKSUM not in ds.attrs
    assert not [k for k, v in ds.variables.items() if digests.DIGEST in v.attrs]
    assert ds["overlaps"].dtype == np.int32


def test_a_product_records_its_inputs_and_refuses_a_changed_one(experiments, tmp_path):
    sample, runs = experiments
    record = io.open_dataset(runs[0]).attrs[io.INPUTS]
    assert record == f"{digests.file_digest(sample)} {sample}"
    io.check_inputs(runs)
    # the yield curve from copies of the runs; one copy then replaced by the other run's file,
    # itself consistent (a swapped or rerun input the product did not see)
    copies = [_copy(p, tmp_path) for p in runs]
    yc = io.write_atomic(assemble(copies, "damping", "kv"), tmp_path / "yc.nc", inputs=copies)
    io.check_inputs([yc])
    shutil.copy(runs[1], copies[0])
    with pytest.raises(io.ChangedInputError, match=rf"{yc}: made from {copies[0]}, which changed"):
        io.check_inputs([yc])
    copies[0].unlink()  # an input no longer there: Snakemake does not need it either
    io.check_inputs([yc])


def test_a_csv_product_has_a_sidecar_and_is_refused_when_edited_or_stale(experiments, tmp_path):
    run = _copy(experiments[1][0], tmp_path)
    csv = io.write_csv_atomic(pd.DataFrame({"a": [1.5, 2.0]}), tmp_path / "t.csv")
    before = csv.read_bytes()
    io.record_inputs([csv], [run])
    assert csv.read_bytes() == before and digests.sidecar(csv).exists()
    io.check_inputs([csv])
    csv.write_text(before.decode().replace("1.5", "1.6"))
    with pytest.raises(io.ChangedInputError, match=r"t\.csv: does not match its digest"):
        io.check_inputs([csv])
    csv.write_bytes(before)
    _edit(run, "stress", lambda a: a)  # rewritten, same values: the file changed all the same
    io.check_inputs([csv])  # (the data digests equal: the signature is of the content)
    shutil.copy(experiments[1][1], run)
    with pytest.raises(io.ChangedInputError, match=rf"made from {run}, which changed"):
        io.check_inputs([csv])
    digests.sidecar(csv).unlink()
    with pytest.raises(io.ChangedInputError, match="no record of its digest"):
        io.check_inputs([csv])
