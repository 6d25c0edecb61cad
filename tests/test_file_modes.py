"""Every output has the mode a plain open(path, "w") gives under the umask: the writers of
floedem.data.io (sample, netCDF, CSV, JSON) and the figures of floedem.plots."""

import os
import stat

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from floedem.data import io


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
