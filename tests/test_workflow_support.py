"""The job log of the workflow's scripts (floedem.workflow.support.job_log): warnings and the
logging module raised inside a job reach its log file, not only Snakemake's stderr."""

import logging
import warnings
from pathlib import Path

import pytest

from floedem.runs.checks import ChatterWarning
from floedem.workflow.support import job_log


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


def test_code_hash_of_a_package_covers_every_module_in_it(tmp_path, monkeypatch):
    import floedem
    from floedem.workflow.support import code_hash

    pkg = tmp_path / "hashedpkg"
    (pkg / "sub").mkdir(parents=True)
    for f in ("__init__.py", "a.py", "sub/__init__.py", "sub/b.py"):
        (pkg / f).write_text(f"# {f}\n")
    monkeypatch.setattr(floedem, "__path__", [*floedem.__path__, str(tmp_path)])
    before = code_hash("hashedpkg")
    assert code_hash("hashedpkg") == before and code_hash("hashedpkg.a") != before
    (pkg / "sub" / "b.py").write_text("# changed\n")  # a module of a subpackage
    assert code_hash("hashedpkg") != before


def test_code_hash_of_a_module_is_its_name_and_its_source(tmp_path, monkeypatch):
    """A plain module hashes as it always did, its name and its source after the kernel hash:
    the hash changes when that source changes and not when another module's does, and two
    modules of the same source hash apart."""
    import hashlib

    import floedem
    from floedem.core import KERNEL_HASH
    from floedem.data import io
    from floedem.workflow.support import code_hash

    want = hashlib.sha256(KERNEL_HASH.encode() + b"data.io" + Path(io.__file__).read_bytes())
    assert code_hash("data.io") == want.hexdigest()[:16]
    pkg = tmp_path / "hashedmods"
    pkg.mkdir()
    for f in ("__init__.py", "a.py", "b.py", "c.py"):
        (pkg / f).write_text("x = 1\n")
    monkeypatch.setattr(floedem, "__path__", [*floedem.__path__, str(tmp_path)])
    a = code_hash("hashedmods.a")
    assert code_hash("hashedmods.c") != a  # the same source under another name
    (pkg / "b.py").write_text("x = 2\n")  # another module of the package
    assert code_hash("hashedmods.a") == a
    (pkg / "a.py").write_text("x = 2\n")  # its own source
    assert code_hash("hashedmods.a") != a
