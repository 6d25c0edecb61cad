"""Out of resources: the kernel names N and the phase when memory runs out, and a full disk
is called a full disk (no space left on device) by every writer, and only when it is full."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from floedem.data import io

TESTS = Path(__file__).resolve().parent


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
    r = subprocess.run([sys.executable, "-c", _OOM.format(tests=str(TESTS))],
                       capture_output=True, text=True, timeout=300)
    message = r.stdout.strip()
    assert "N = 1000000" in message and "viscous_plastic" in message, (message, r.stderr)
    assert "out of memory" in message and "\n" not in message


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
