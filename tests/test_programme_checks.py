"""The programme's meaning is checked before the first job (floedem.workflow.programme.
check_programme): an interval that does not divide, a time beyond its run, a kv without
timing, a non-finite number, a duplicate are refused naming the key."""

import pytest
import yaml

from workflow_runs import ROOT, dry_run, merged_config


# --- the programme's meaning is checked before the first job -------------------------------

NAN, INF = float("nan"), float("inf")


def _timing_row(kv, duration, interval, safety_factor=0.2):
    return dict(kv=kv, duration=duration, interval=interval, safety_factor=safety_factor)


FULL_TIMING = [_timing_row(25, 0.1, 0.02, 0.3), _timing_row(100, 0.1, 0.02),
               _timing_row(2000, 0.03, 0.002, 0.3)]


def _timing(*changes):
    """The full programme's timing rows with (row, key, value) changes, or extra rows."""
    rows = [dict(r) for r in FULL_TIMING]
    for change in changes:
        if isinstance(change, dict):
            rows.append(change)
        else:
            row, key, value = change
            rows[row][key] = value
    return {"experiments": {"timing": rows}}


# override of config/config.yaml -> the key path the error must name
MEANINGLESS = {
    "interval does not divide": (_timing((1, "interval", 0.03)), "experiments.timing[1].interval"),
    "interval longer than duration": (_timing((2, "interval", 0.05)),
                                      "experiments.timing[2].interval"),
    "convergence interval": ({"convergence": {"timing_override": [
        {"kv": 25, "duration": 0.1, "interval": 0.03}]}}, "convergence.timing_override[0].interval"),
    "convergence interval of the experiments' duration": (
        {"convergence": {"timing_override": [{"kv": 2000, "interval": 0.007}]}},
        "convergence.timing_override[0].interval"),
    "convergence override kv not run": ({"convergence": {"timing_override": [
        {"kv": 50, "duration": 0.1, "interval": 0.02}]}}, "convergence.timing_override[0].kv"),
    "figure1.time beyond": ({"figure1": {"time": 0.2}}, "figure1.time"),
    "divergence time beyond": ({"sets": {"divergence": {"times": [0.01, 0.02, 0.04]}}},
                               "sets.divergence.times[2]"),
    "divergence time between ends": ({"sets": {"divergence": {"times": [0.015]}}},
                                     "sets.divergence.times[0]"),
    "e_c nan": ({"experiments": {"e_c": NAN}}, "experiments.e_c"),
    "e_v nan": ({"experiments": {"e_v": [0.02, NAN]}}, "experiments.e_v[1]"),
    "kn nan": ({"preparation": {"kn": NAN}}, "preparation.kn"),
    "pstar inf": ({"constants": {"pstar": INF}}, "constants.pstar"),
    "duplicate kv": (_timing(_timing_row(100, 0.04, 0.01)), "experiments.timing[3].kv"),
    "kv nan in timing": (_timing((0, "kv", NAN)), "experiments.timing[0].kv"),
    "kv inf in timing": (_timing((2, "kv", INF)), "experiments.timing[2].kv"),
    "set kv without timing": ({"sets": {"damping": {"kv": [25, 100, 500]}}},
                              "sets.damping.kv[2]"),
    "figure1 kv without timing": ({"figure1": {"kv": 50}}, "figure1.kv"),
    "calibration kv without timing": ({"calibration": {"kv": 50}}, "calibration.kv"),
    "convergence kv without timing": ({"convergence": {"kv": [25, 100, 2000, 400]}},
                                      "convergence.kv[3]"),
    "duplicate convergence kv": ({"convergence": {"timing_override": [
        {"kv": 25, "duration": 0.1, "interval": 0.02},
        {"kv": 25, "duration": 0.04, "interval": 0.01}]}}, "convergence.timing_override[1].kv"),
    "sensitivity value out of range": ({"calibration": {"sensitivity": {"stop_tolerance": [1.5]}}},
                                       "calibration.sensitivity.stop_tolerance[0]"),
    "calibration stop_pressure nan": ({"calibration": {"stop_pressure": [0.03, NAN]}},
                                      "calibration.stop_pressure[1]"),
    # values that name one file, found only at aggregation before
    "friction mu twice": ({"sets": {"friction": {"mu": [0.1, 0.5, 0.5]}}}, "sets.friction.mu[2]"),
    "friction mu of one file name": ({"sets": {"friction": {"mu": [0.1, 0.5, 0.50000001]}}},
                                     "sets.friction.mu[2] = 0.50000001"),
    "damping kv of one file name": ({"sets": {"damping": {"kv": [25, 100, 100.0000001]}}},
                                    "sets.damping.kv[2]"),
    "sweep rate of one file name": ({"experiments": {"e_v": [0.02, 0.0200000001]}},
                                    "experiments.e_v[1]"),
    "divergence rate is a sweep rate": ({"sets": {"divergence": {"e_v": [-0.03, -0.02]}}},
                                        "sets.divergence.e_v[1] = -0.02"),
    "calibration variant of one name": ({"calibration": {"sensitivity": {"kn": [1e5, 1.0000001e5]}}},
                                        "calibration.sensitivity.kn[1]"),
    # found in the jobs before
    "calibration fit of too few points": ({"calibration": {"fit_degree": 7}},
                                          "calibration.fit_degree = 7"),
    "limit interval does not divide": ({"limit": {"interval": 0.0035}}, "limit.interval = 0.0035"),
    "limit interval of the long run": ({"limit": {"long_duration": 0.105}}, "limit.long_duration"),
    "limit kv too few": ({"limit": {"kv": [250, 500]}}, "limit: kv"),
    "n_disks past memory": ({"preparation": {"n_disks": 3000000000}}, "preparation.n_disks"),
    "calibration result above": ({"calibration": {"result": "../../x.csv"}}, "calibration.result"),
    "calibration result absolute": ({"calibration": {"result": "/tmp/x.csv"}}, "calibration.result"),
}


@pytest.mark.parametrize("case", MEANINGLESS)
def test_a_meaningless_programme_is_refused_naming_the_key(case):
    from floedem.workflow.programme import check_programme

    override, key = MEANINGLESS[case]
    config = merged_config(override)
    with pytest.raises(ValueError) as e:
        check_programme(config)
    message = str(e.value)
    assert key in message and "\n" not in message, message
    if "inf" in case and "kv" in case:
        assert "finite kv" in message and "explicit" in message


def test_the_issues_limit_interval_is_refused_in_the_quick_programme_before_the_first_job():
    """Issue 21's case, ``limit.interval: 0.0025`` over the quick programme (limit.duration
    0.006 s: 2.4 intervals), failed in the first limit job; check_programme now names it.
    Over the full programme 0.0025 divides 0.03 and 0.1 s and is accepted (its limit runs
    complete, 12 and 40 intervals)."""
    from floedem.workflow.programme import check_programme

    quick = yaml.safe_load((ROOT / "config/quick.yaml").read_text())
    config = merged_config({**quick, "limit": {**quick["limit"], "interval": 0.0025}})
    with pytest.raises(ValueError, match=r"^limit\.interval = 0\.0025 s does not divide "
                                         r"limit\.duration = 0\.006 s"):
        check_programme(config)
    check_programme(merged_config({"limit": {"interval": 0.0025}}))


@pytest.mark.parametrize("base", ["config/config.yaml", "config/quick.yaml"])
def test_the_shipped_programmes_mean_something(base):
    from floedem.workflow.programme import check_programme

    check_programme(merged_config(yaml.safe_load((ROOT / base).read_text())))


def test_an_interval_that_divides_only_in_binary_rounding_is_accepted():
    from floedem.workflow.programme import check_programme

    # 0.3 / 0.1 = 2.9999999999999996 in binary: a whole number to within rounding
    check_programme(merged_config(_timing((0, "duration", 0.3), (0, "interval", 0.1))))


def test_snakemake_checks_the_programme_before_any_job(tmp_path):
    r = dry_run(tmp_path, "figure1:\n  time: 0.5\n")
    assert r.returncode != 0 and "figure1.time" in r.stdout + r.stderr


def test_memory_is_estimated_against_the_jobs_mem_mb():
    from floedem.workflow.programme import check_programme

    config = merged_config({"preparation": {"n_disks": 200000}})
    check_programme(config, memory_mb=10**6)
    with pytest.raises(ValueError, match=r"preparation.n_disks = 200000 .* \(500 MB\)"):
        check_programme(config, memory_mb=500)


def _copy_without(tmp_path, section):
    from workflow_runs import copy_workflow

    copy_workflow(tmp_path)
    config = yaml.safe_load((tmp_path / "config/config.yaml").read_text())
    del config[section]
    (tmp_path / "config/config.yaml").write_text(yaml.safe_dump(config))
    return tmp_path


def test_a_missing_section_is_named_in_one_line(tmp_path):
    from workflow_runs import config_error

    assert config_error(_copy_without(tmp_path, "limit")) == "config: 'limit' is a required property"


def test_snakemake_gives_a_schema_error_in_one_line(tmp_path):
    r = dry_run(tmp_path, "experiments:\n  timing:\n    - {kv: 0, duration: 0.1, interval: 0.02, "
                          "safety_factor: 1}\n")
    out = r.stdout + r.stderr
    assert r.returncode != 0 and "config: experiments.timing[0].kv: 0 is less than" in out, out
    assert "On instance" not in out and "Failed validating" not in out and len(out.splitlines()) < 12


@pytest.mark.parametrize("resources", [["--default-resources", "mem_mb=300"],
                                       ["--set-resources", "run_sweep:mem_mb=300"]])
def test_snakemake_refuses_an_n_past_the_jobs_mem_mb(tmp_path, resources):
    from workflow_runs import QUICK, copy_workflow, snakemake

    copy_workflow(tmp_path)
    (tmp_path / "big.yaml").write_text("preparation: {n_disks: 100000}\n")
    r = snakemake(tmp_path, "-n", *QUICK, "big.yaml", *resources, check=False)
    assert r.returncode != 0 and "preparation.n_disks = 100000" in r.stdout + r.stderr
    assert "300 MB" in r.stdout + r.stderr


def test_a_key_written_twice_is_refused_naming_the_file(tmp_path):
    from workflow_runs import QUICK, config_error, copy_workflow

    copy_workflow(tmp_path)
    (tmp_path / "bad.yaml").write_text("experiments: {e_c: 0.01}\nexperiments: {e_c: 0.02}\n")
    error = config_error(tmp_path, *QUICK, "bad.yaml")
    assert "'experiments' is written twice" in error and "bad.yaml" in error


@pytest.mark.parametrize("overlay, words", [
    ("a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi")),
     "aliases expand"),
])
def test_snakemake_refuses_yaml_that_drops_or_explodes(tmp_path, overlay, words):
    import subprocess

    from workflow_runs import QUICK, SNAKEMAKE, copy_workflow

    copy_workflow(tmp_path)
    (tmp_path / "bad.yaml").write_text(overlay)
    try:  # before: the aliases' expansion took over 1 GB and no answer came in 60 s
        r = subprocess.run([*SNAKEMAKE, "-n", *QUICK, "bad.yaml"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("snakemake -n gave no answer in 60 s")
    assert r.returncode != 0 and words in r.stdout + r.stderr and "bad.yaml" in r.stdout + r.stderr
