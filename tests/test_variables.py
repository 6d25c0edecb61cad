"""The registry of netCDF variables (floedem.data.variables) and the files that follow it."""

import netCDF4
import numpy as np
import pytest

from floedem import analysis as an
from floedem.data import io, variables
from floedem.runs.experiment import Experiment, run_experiment
from yield_data import ellipse_set


@pytest.mark.parametrize("group", sorted(variables.GROUPS))
def test_every_entry_names_dims_units_and_long_name(group):
    for name, var in variables.GROUPS[group].items():
        assert isinstance(var, variables.Var), name
        assert var.dims and all(isinstance(d, str) and d for d in var.dims), name
        assert isinstance(var.units, str) and var.units, name
        assert isinstance(var.long_name, str) and var.long_name, name
        dims, units, long_name = var
        assert var.attrs == {"units": units, "long_name": long_name}


def test_a_sample_file_follows_the_registry(small_stages, tmp_path):
    path = io.write_sample(small_stages["compact"], tmp_path / "compact.nc")
    with netCDF4.Dataset(path) as nc:
        state = [n for n in variables.STATE if n in nc.variables]
        history = [n for n in variables.SAMPLE_HISTORY if f"compaction_{n}" in nc.variables]
        assert {"x", "radius", "cell", "pairs"} <= set(state) and history
        for name, var in [(n, variables.STATE[n]) for n in state] + \
                [(f"compaction_{n}", variables.SAMPLE_HISTORY[n]) for n in history]:
            v = nc.variables[name]
            assert v.dimensions == var.dims, name
            assert (v.units, v.long_name) == (var.units, var.long_name), name


def test_an_experiment_follows_the_registry(small_stages):
    ds = run_experiment(small_stages["relax"], Experiment(duration=0.004, interval=0.002))
    for name, var in variables.INTERVAL.items():
        assert ds[name].dims == var.dims and ds[name].attrs == var.attrs, name
    assert not set(variables.IMPLICIT) & set(ds.data_vars)


def test_an_experiment_with_records_follows_the_registry(small_stages):
    ds = run_experiment(small_stages["relax"], Experiment(duration=0.004, interval=0.002,
                                                          record_intervals=(0, -1)))
    for name, var in variables.RECORD.items():
        assert ds[name].dims == var.dims, name
        assert {k: ds[name].attrs[k] for k in ("units", "long_name")} == var.attrs, name
    assert ds["record_pairs"].dtype == np.int32 and ds["record_count"].dtype == np.int32
    assert int(ds["record_count"].sum()) == ds.sizes["record_contact"]


def test_a_yield_curve_file_follows_the_registry():
    yc = an.assemble(ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0)), "friction", "mu")
    for name, var in variables.POINT.items():
        assert yc[name].dims == var.dims and yc[name].attrs["units"] == var.units, name
        assert yc[name].attrs["long_name"].startswith(var.long_name), name
        assert yc[f"{name}_raw"].dims == var.dims + ("run",), name
    per = an.experiment_principal(ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0,))[0])
    assert all(per[k].attrs == variables.POINT[k].attrs for k in per.data_vars)
    assert np.all(np.isfinite(per["sigma_c"].values))
