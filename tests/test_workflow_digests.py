"""A result edited by hand (with netCDF4, which recomputes HDF5's Fletcher-32 checksums) stops
the quick programme with floedem's one line naming the file and the variable
(floedem.data.digests): an experiment, at the aggregation that reads it again; a yield curve,
at the tables and figures."""

import netCDF4
import pytest

from workflow_runs import QUICK, snakemake

EDITS = {
    "experiment": ("results/experiments/sweep/mu0.5_kv100_N200_seed1/ev0_x.nc", "stress",
                   lambda a: 2 * a),
    "yield curve": ("results/yield_curves/friction.nc", "sigma_c", lambda a: 0 * a + 1),
}


@pytest.mark.parametrize("kind", EDITS)
def test_a_result_edited_by_hand_stops_the_programme_naming_it(quick_copy, kind):
    path, name, change = EDITS[kind]
    with netCDF4.Dataset(quick_copy / path, "a") as nc:
        nc.variables[name][...] = change(nc.variables[name][...])
    r = snakemake(quick_copy, "-j2", *QUICK, check=False)
    assert r.returncode != 0
    # each failed job's last log line: floedem's message, one line
    failed = [line for line in (r.stdout + r.stderr).splitlines() if " failed after " in line]
    assert failed and all(line.endswith(f"DamagedFileError: {path}: edited file: variable "
                                        f"{name!r} does not match its digest (changed after "
                                        "floedem wrote it); rebuild it") for line in failed), failed
