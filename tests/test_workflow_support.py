"""The job log of the workflow's scripts (floedem.workflow_support.job_log): warnings and the
logging module raised inside a job reach its log file, not only Snakemake's stderr."""

import logging
import warnings

import pytest

from floedem.convergence import ChatterWarning
from floedem.workflow_support import job_log


def test_warnings_reach_the_job_log_every_time(tmp_path):
    path = tmp_path / "logs" / "job.log"
    with job_log(path) as log:
        log("started")
        for k in range(2):  # the same line twice: a log must not swallow the repeat
            warnings.warn(f"chatter in run {k}", ChatterWarning)
        warnings.warn("something else", UserWarning)
    lines = path.read_text().splitlines()
    assert any("started" in line for line in lines)
    for k in range(2):
        assert sum(f"ChatterWarning: chatter in run {k}" in line for line in lines) == 1, lines
    assert any("UserWarning: something else" in line for line in lines)
    assert "done: wall time" in lines[-1]


def test_logging_reaches_the_job_log_and_is_detached_after(tmp_path):
    path = tmp_path / "job.log"
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    with job_log(path):
        logging.getLogger("floedem.some_module").warning("a logged warning")
        logging.getLogger("floedem.some_module").info("a logged note")
    text = path.read_text()
    assert "WARNING floedem.some_module: a logged warning" in text
    assert "INFO floedem.some_module: a logged note" in text
    # nothing is left attached once the job is done
    assert root.handlers == handlers and root.level == level
    logging.getLogger("floedem.some_module").warning("after the job")
    assert "after the job" not in path.read_text()


def test_a_failing_job_logs_its_warnings_then_its_error(tmp_path):
    path = tmp_path / "job.log"
    with pytest.raises(ValueError, match="bad value"):
        with job_log(path):
            warnings.warn("before the failure", ChatterWarning)
            raise ValueError("bad value")
    lines = path.read_text().splitlines()
    assert any("ChatterWarning: before the failure" in line for line in lines)
    assert "failed after" in lines[-1] and "ValueError: bad value" in lines[-1]


def test_the_code_hash_of_a_package_sees_every_module(tmp_path, monkeypatch):
    import sys
    import types

    from floedem.workflow_support import code_hash

    (tmp_path / "__init__.py").write_text("from .part import x\n")
    (tmp_path / "part.py").write_text("x = 1\n")
    package = types.ModuleType("floedem.some_package")
    package.__file__, package.__path__ = str(tmp_path / "__init__.py"), [str(tmp_path)]
    monkeypatch.setitem(sys.modules, "floedem.some_package", package)
    before = code_hash("some_package")
    (tmp_path / "part.py").write_text("x = 2\n")
    assert code_hash("some_package") != before
    assert code_hash("analysis") != code_hash("analysis", "io")
