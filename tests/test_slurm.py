"""The quick programme through a real single-node SLURM (workflow/slurm/cluster.sh) and
Snakemake's SLURM executor gives the same arrays as a local run. Needs root (it installs and
starts slurmctld, slurmd and munged); run by .ci/run with `make test-slurm`. If the daemons
cannot start, the test fails: it never skips."""

import subprocess

import numpy as np
import pytest
import xarray as xr

from test_workflow import QUICK, ROOT, copy_workflow, snakemake

pytestmark = pytest.mark.slurm
CLUSTER = ROOT / "workflow/slurm/cluster.sh"
PROFILES = ["--profile", "profiles/slurm", "--profile", "workflow/slurm/local-profile"]


@pytest.fixture(scope="module")
def cluster():
    r = subprocess.run([str(CLUSTER), "start"], capture_output=True, text=True)
    assert r.returncode == 0, f"the SLURM daemons did not start:\n{r.stdout}\n{r.stderr}"
    yield
    subprocess.run([str(CLUSTER), "stop"], capture_output=True, text=True)


def test_quick_programme_through_slurm_equals_local(cluster, tmp_path):
    local = copy_workflow(tmp_path / "local")
    snakemake(local, "-j2", *QUICK)
    slurm = copy_workflow(tmp_path / "slurm")
    (slurm / "profiles").mkdir()
    subprocess.run(["cp", "-r", str(ROOT / "profiles/slurm"), str(slurm / "profiles")], check=True)
    snakemake(slurm, *PROFILES, *QUICK)
    files = sorted(p.relative_to(local) for p in (local / "results").rglob("*.nc"))
    assert files == sorted(p.relative_to(slurm) for p in (slurm / "results").rglob("*.nc"))
    for rel in files:
        with xr.open_dataset(local / rel) as a, xr.open_dataset(slurm / rel) as b:
            for name in a.data_vars:
                x, y = a[name].values, b[name].values
                nan = np.issubdtype(x.dtype, np.floating)
                assert np.array_equal(x, y, equal_nan=nan), (rel, name)
    for name in ("table1", "yield_fits", "size_check"):
        assert (local / f"results/tables/{name}.csv").read_text() == \
            (slurm / f"results/tables/{name}.csv").read_text()
