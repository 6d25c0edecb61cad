"""kernel/tools/step_check_solves.py: a stored implicit experiment rerun from its sample gives
its stored half-step change again with the run's solver; solved to tolerance it gives the
step's own."""
import importlib.util
import re
from pathlib import Path

import pytest

from floedem.data import io
from floedem.runs.experiment import Experiment, run_experiment

_SPEC = importlib.util.spec_from_file_location(
    "step_check_solves", Path(__file__).parents[1] / "kernel" / "tools" / "step_check_solves.py")
tool = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(tool)


def test_the_rerun_gives_the_stored_change_and_the_tight_solve_its_own(small_stages, tmp_path,
                                                                     capsys):
    sample = tmp_path / "relax.nc"
    io.write_sample(small_stages["relax"], sample)
    exp = Experiment(kv=2000.0, duration=0.004, interval=0.002, safety_factor=3.0,
                     scheme="implicit", solver={"max_sweeps": 3, "fail_factor": float("inf")})
    ds = run_experiment(io.read_sample(sample), exp, sample_file=str(sample))
    path = io.write_atomic(ds, tmp_path / "run.nc")
    assert tool.main([str(path), "--tolerance", "1e-8", "--max-sweeps", "5000"]) == 0
    line = capsys.readouterr().out
    stored, again, tight = (float(x) for x in re.findall(
        r"stored ([\d.e-]+),.*solver ([\d.e-]+) .*tolerance ([\d.e-]+) ", line)[0])
    assert again == pytest.approx(ds.attrs["step_check_change"], abs=5e-6)
    assert stored == pytest.approx(ds.attrs["step_check_change"], abs=5e-6)
    assert tight != again  # three sweeps a step are far from solved
