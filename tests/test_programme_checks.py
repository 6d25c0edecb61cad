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
