"""Shared fixtures: small prepared samples, and the quick programme's run, made once per test
session."""

import json

import pytest

from floedem.runs import samples
from workflow_runs import PROGRAMME_RUN, QUICK, copy_run, copy_workflow, shared_run, time_programme


SMALL = dict(n_disks=100)


@pytest.fixture(autouse=True)
def _cli_log_in_tmp(tmp_path, monkeypatch):
    """A command-line failure in a test writes its log (floedem.cli.LOG) under the test's
    folder, not the working directory's."""
    from floedem import cli

    monkeypatch.setattr(cli, "LOG", str(tmp_path / "floedem.log"))


@pytest.fixture(scope="session")
def small_prep():
    return samples.Preparation(**SMALL)


@pytest.fixture(scope="session")
def small_stages(small_prep):
    """fill, compact and relax stages (floedem.data.io.Sample) of one small sample (mu = 0.5,
    seed 1)."""
    fill = samples.prepare_stage("fill", small_prep, 0.5, 1)
    compact = samples.prepare_stage("compact", small_prep, 0.5, 1, fill)
    relax = samples.prepare_stage("relax", small_prep, 0.5, 1, compact)
    return dict(fill=fill, compact=compact, relax=relax)


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """The quick programme (config/quick.yaml), run once end to end in this session and shared
    by every test that reads its products (tests/workflow_runs.py): read it, never write there;
    a test that runs Snakemake on it takes a copy (quick_copy)."""
    return shared_run(tmp_path_factory, "quick", timed_quick_run)


def timed_quick_run(cwd):
    """The quick programme through kernel/tools/time_programme.py's run, its record (wall and
    CPU seconds, load, Snakemake's log) kept beside it for tests/test_time_programme.py."""
    record = time_programme.run(copy_workflow(cwd), 2, tuple(QUICK[1:]))
    (cwd / PROGRAMME_RUN).write_text(json.dumps(record))


@pytest.fixture
def quick_copy(quick_run, tmp_path):
    """A private copy of the quick run, file times kept: Snakemake finds it complete."""
    return copy_run(quick_run, tmp_path / "quick")


SHARED_RUNS = ("quick_run", "quick_copy", "sf5_run")


def pytest_collection_modifyitems(items):
    """The longest chain of shared runs starts first: one reader of the sf5 run (which needs
    the quick run), or where none is collected one of the quick run, leads, so that one
    worker makes them while the others run the tests that need no programme; the other
    readers of the shared runs come last, when the runs are made. The order is the same in every pytest-xdist worker, as xdist requires."""
    def uses(item, names):
        return any(name in getattr(item, "fixturenames", ()) for name in names)

    # (without the long tests, `make test`, a reader of the quick run leads instead)
    lead = [next((i for i in items if uses(i, ("sf5_run",))), None)
            or next((i for i in items if uses(i, ("quick_run", "quick_copy"))), None)]
    lead = [i for i in lead if i is not None]
    readers = [i for i in items if uses(i, SHARED_RUNS) and i not in lead]
    rest = [i for i in items if not uses(i, SHARED_RUNS)]
    items[:] = lead + rest + readers
