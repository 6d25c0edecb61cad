"""kernel/tools/time_programme.py: where the programme's time goes, from the quick programme
that the workflow tests share (its run timed by the tool's own ``run``, tests/conftest.py):
the JSON's keys, every job counted once under its rule, and job seconds that add up."""
import json
import math

import pytest

from workflow_runs import PROGRAMME_RUN, job_counts, time_programme as tp

KEYS = {"wall_s", "cpu_s", "jobs_option", "configfiles", "jobs", "job_s", "job_cpu_s",
        "process_cpu_s", "kernel_s", "non_kernel_s", "rules", "unbenchmarked", "kernel",
        "non_kernel_by_rule", "machine", "commit", "dirty", "created"}


@pytest.fixture
def timing(quick_run):
    record = json.loads((quick_run / PROGRAMME_RUN).read_text())
    return record, tp.summary(quick_run, record)


def test_programme_json_has_every_part(timing):
    record, out = timing
    assert set(out) == KEYS
    json.dumps(out)  # plain JSON
    assert out["configfiles"] == ["config/quick.yaml"] and out["jobs_option"] == 2
    assert out["wall_s"] > 0 and out["cpu_s"] > 0
    assert set(out["machine"]) >= {"cpu", "cores", "load_start", "load_end"}
    assert len(out["commit"]) == 40
    # every stage of the preparation and every kv and scheme of the quick programme
    assert set(out["kernel"]) == {"samples/fill", "samples/compact", "samples/relax",
                                  "experiments/kv25/implicit", "experiments/kv100/explicit",
                                  "experiments/kv2000/implicit"}
    assert all(v["runs"] > 0 and v["kernel_s"] > 0 for v in out["kernel"].values())


def test_every_job_is_counted_once_under_its_rule(timing):
    record, out = timing
    planned = job_counts(record["log"])
    total = planned.pop("total")
    assert {rule: r["jobs"] for rule, r in out["rules"].items()} == planned
    # the target rule alone runs nothing and keeps no benchmark record
    assert out["unbenchmarked"] == ["all"]
    assert out["jobs"] == total - 1
    assert all(r["job_s"] > 0 and r["process_cpu_s"] > 0
               for rule, r in out["rules"].items() if rule != "all")


def test_job_seconds_add_up(timing):
    record, out = timing
    rules = out["rules"]
    assert math.isclose(out["job_s"], sum(r["job_s"] for r in rules.values()))
    # at most -j jobs at a time, inside the programme's wall time
    assert out["job_s"] <= out["jobs_option"] * out["wall_s"]
    # the jobs' processes are part of the programme's CPU
    assert out["process_cpu_s"] <= out["cpu_s"]
    # the kernel runs inside the jobs that run it
    kernel_jobs = sum(rules[r]["job_s"] for r in tp.KERNEL_RULES if r in rules)
    assert 0 < out["kernel_s"] <= kernel_jobs
    assert math.isclose(out["non_kernel_s"], out["job_s"] - out["kernel_s"])
    assert math.isclose(sum(out["non_kernel_by_rule"].values()), out["non_kernel_s"])


@pytest.mark.parametrize("args, message", [(["-j", "0"], "-j must be at least 1"),
                                           (["--configfile", "config/none.yaml"], "no such file")])
def test_bad_options_are_refused_naming_the_value(args, message, capsys):
    with pytest.raises(SystemExit):
        tp.main(args)
    assert message in capsys.readouterr().err
