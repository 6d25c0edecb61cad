"""The per-kv scheme and solver setting of ``experiments.timing`` (floedem.workflow.programme): checked
naming the key, carried into every experiment the programme builds (the sets, Figure 1, the
calibration and the sensitivity runs) down to the kernel Phase, and absent from the params of
an explicit job (so that a kv whose row did not change does not rerun)."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

from floedem import Phase
from floedem.core import SolverSettings
from floedem.studies import calibration, sensitivity
from floedem.workflow import programme
from floedem.runs.experiment import Experiment

ROOT = Path(__file__).resolve().parents[1]

SETTING = dict(scheme="implicit",
               solver=dict(tolerance=2e-3, max_sweeps=7, relaxation=1.2, fail_factor=math.inf))


def shipped(base: str = "config/config.yaml") -> dict:
    """A shipped programme as Snakemake builds it (an overlay on config/config.yaml)."""
    from snakemake.utils import update_config

    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    update_config(config, yaml.safe_load((ROOT / base).read_text()))
    return config


def with_row(config: dict, kv, **keys) -> dict:
    """``config`` with kv's timing row replaced by its duration, interval and safety factor
    and ``keys``."""
    config = copy.deepcopy(config)
    rows = config["experiments"]["timing"]
    for k, row in enumerate(rows):
        if float(row["kv"]) == float(kv):
            rows[k] = {**{n: row[n] for n in ("kv", "duration", "interval", "safety_factor")},
                       **keys}
    return config


def explicit_only(config: dict) -> dict:
    """Every row explicit, without a scheme key (the programme before the scheme existed)."""
    config = copy.deepcopy(config)
    config["experiments"]["timing"] = [
        {n: r[n] for n in ("kv", "duration", "interval", "safety_factor")}
        for r in config["experiments"]["timing"]]
    return config


def assert_phase_has(phase: Phase, setting: dict) -> None:
    for key, value in setting.items():
        want = SolverSettings.of(value) if key == "solver" else value
        assert getattr(phase, key) == want, key


def test_an_implicit_row_reaches_the_phase_of_every_programme_experiment():
    config = with_row(shipped(), 100, **SETTING)
    runs = programme.experiment_runs(config, "sweep", SimpleNamespace(mu=0.5, kv=100, n=1000))
    assert runs and all(Experiment(**job).scheme == "implicit" for job in runs)
    for job in runs:
        assert_phase_has(Experiment(**job).phase(), SETTING)
    assert_phase_has(Experiment(**programme.figure1_run(config)).phase(), SETTING)  # kv 100
    assert_phase_has(Experiment(**programme.calibration_experiment(config, None)).phase(),
                     SETTING)
    exp = programme.experiment(config, 0.5, 100, -0.02, "x", set="sensitivity")
    assert_phase_has(exp.phase(), SETTING)


def test_a_tangentially_implicit_row_reaches_the_phase():
    """``tangential: implicit`` in a row's solver: block, at a safety factor past 1 (no
    stable limit for that variant)."""
    setting = dict(scheme="implicit", safety_factor=10.0,
                   solver=dict(max_sweeps=10, fail_factor=math.inf, tangential="implicit"))
    config = with_row(shipped(), 2000, **setting)
    programme.check_programme(config)
    exp = programme.experiment(config, 0.5, 2000, -0.02, "x")
    assert_phase_has(exp.phase(), setting)


def test_the_solver_defaults_are_the_kernels_own():
    """A row without a solver: block takes SolverSettings' defaults, which are the C++
    struct's (kernel/cpp/Params.h), typed as there."""
    from floedem import _kernel

    config = with_row(shipped(), 100, scheme="implicit")
    exp = programme.experiment(config, 0.5, 100, -0.02, "x")
    assert exp.scheme == "implicit" and exp.solver == Phase.solver == SolverSettings()
    cpp = _kernel.SolverSettings()
    for key in SolverSettings.names():
        assert getattr(exp.solver, key) == getattr(cpp, key), key
    assert isinstance(exp.solver.max_sweeps, int)


class _Stop(Exception):
    pass


def _capture(monkeypatch, module) -> list:
    seen = []

    def run_experiment(sample, exp):
        seen.append(exp.phase())
        raise _Stop

    monkeypatch.setattr(module, "run_experiment", run_experiment)
    return seen


def test_the_calibration_variants_run_the_rows_scheme(monkeypatch):
    config = with_row(shipped(), 100, **SETTING)
    exp = Experiment(**programme.calibration_experiment(config, None))
    monkeypatch.setattr(calibration.samples, "prepare", lambda prep, mu, seed: None)
    seen = _capture(monkeypatch, calibration)
    with pytest.raises(_Stop):
        calibration.run_variant(programme.preparation(config), 0.5, [1], exp)
    assert_phase_has(seen[0], SETTING)
    assert seen[0].strain_rate == (0.02, -0.02)   # pure shear, as the calibration measures


def test_the_sensitivity_variants_run_the_rows_scheme(monkeypatch):
    config = with_row(shipped(), 100, **SETTING)
    job = programme.experiment_job(config, 0.5, 100, -0.02, "x", set="sensitivity")
    sample = SimpleNamespace(state=None, history={},
                             attrs=dict(seed=1, area_fraction=0.9, coordination=4.0,
                                        overlap_mean=0.02))
    monkeypatch.setattr(sensitivity, "scaled_inertia", lambda state, factor: state)
    seen = _capture(monkeypatch, sensitivity)
    with pytest.raises(_Stop):
        sensitivity.run_variant({1: sample}, Experiment(**job))
    assert_phase_has(seen[0], SETTING)


@pytest.mark.parametrize("base", ["config/config.yaml", "config/quick.yaml"])
def test_an_explicit_jobs_params_do_not_name_the_scheme(base):
    """With kv = 25 and 100 explicit, their jobs' params are those of a programme without the
    scheme keys (so they do not rerun when the kv = 2000 row changes); an implicit job's name
    every key."""
    config = with_row(explicit_only(shipped(base)), 2000, **SETTING)
    before = explicit_only(config)
    for kv in (25, 100):
        args = (0.5, kv, -0.02, "x")
        assert programme.experiment_job(config, *args) == programme.experiment_job(before, *args)
        assert "scheme" not in programme.experiment_job(config, *args)
    assert programme.calibration_experiment(config, None) == \
        programme.calibration_experiment(before, None)
    job = programme.experiment_job(config, 0.5, 2000, -0.02, "x")
    assert job["scheme"] == "implicit"
    assert set(programme.SCHEME_KEYS) <= set(job)


def config_row(config: dict, kv) -> dict:
    return programme.timing_row(config, kv)


def test_an_explicit_row_may_name_its_scheme_without_changing_its_job():
    config = shipped()
    pinned = with_row(config, 100, scheme="explicit")
    assert programme.experiment_job(pinned, 0.5, 100, 0.0, "y") == \
        programme.experiment_job(explicit_only(config), 0.5, 100, 0.0, "y")
    programme.check_programme(pinned)


# bad timing rows of the full programme -> the key path the error must name
K2000 = "experiments.timing[2]"
BAD = {
    "solver on an explicit row": (dict(scheme="explicit", solver=dict(max_sweeps=5)),
                                  f"{K2000}.solver"),
    "solver without a scheme": (dict(solver=dict(tolerance=1e-3)), f"{K2000}.solver"),
    "nan tolerance": (dict(scheme="implicit", solver=dict(tolerance=math.nan)),
                      f"{K2000}.solver.tolerance"),
    "inf tolerance": (dict(scheme="implicit", solver=dict(tolerance=math.inf)),
                      f"{K2000}.solver.tolerance"),
    "negative sweeps": (dict(scheme="implicit", solver=dict(max_sweeps=-3)),
                        f"{K2000}.solver.max_sweeps"),
    "fractional sweeps": (dict(scheme="implicit", solver=dict(max_sweeps=2.5)),
                          f"{K2000}.solver.max_sweeps"),
    "relaxation 2": (dict(scheme="implicit", solver=dict(relaxation=2.0)),
                     f"{K2000}.solver.relaxation"),
    "fail factor under 1": (dict(scheme="implicit", solver=dict(fail_factor=0.5)),
                            f"{K2000}.solver.fail_factor"),
    "fail factor nan": (dict(scheme="implicit", solver=dict(fail_factor=math.nan)),
                        f"{K2000}.solver.fail_factor"),
    "unknown tangential": (dict(scheme="implicit", solver=dict(tangential="explicit")),
                           f"{K2000}.solver.tangential"),
    "unknown solver key": (dict(scheme="implicit", solver=dict(sweeps=5)),
                           f"{K2000}.solver.sweeps"),
    "unknown scheme": (dict(scheme="semi"), f"{K2000}.scheme"),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_scheme_setting_is_refused_naming_the_key(case):
    keys, path = BAD[case]
    with pytest.raises(ValueError) as e:
        programme.check_programme(with_row(shipped(), 2000, **keys))
    assert path in str(e.value) and "\n" not in str(e.value), str(e.value)


@pytest.mark.parametrize("kv, scheme", [(math.inf, "explicit"), (math.inf, "implicit"),
                                        (1e12, "explicit"), (1e300, "explicit")])
def test_an_infinite_or_huge_kv_is_refused_naming_it(kv, scheme):
    config = with_row(shipped(), 2000, scheme=scheme)
    config["experiments"]["timing"][2]["kv"] = kv
    with pytest.raises(ValueError, match=r"experiments\.timing\[2\]\.kv"):
        programme.check_programme(config)


def test_a_huge_kv_runs_with_the_implicit_scheme():
    """Its step is the tangential spring's (docs/implicit.md): kv = 1e12 is a programme."""
    config = with_row(shipped(), 2000, scheme="implicit")
    config["experiments"]["timing"][2]["kv"] = 1e12
    for section in ("damping",):
        config["sets"][section]["kv"] = [25, 100, 1e12]
    config["sets"]["divergence"]["kv"] = 1e12
    config["convergence"]["kv"] = [25, 100, 1e12]
    config["convergence"]["implicit"]["kv"] = [25, 100, 1e12]
    programme.check_programme(config)


def test_an_infinite_fail_factor_is_a_setting_not_an_error():
    programme.check_programme(with_row(shipped(), 2000, scheme="implicit",
                                       solver=dict(max_sweeps=5, fail_factor=math.inf)))


def test_the_schema_takes_the_scheme_keys_and_refuses_others():
    from snakemake.exceptions import WorkflowError
    from snakemake.utils import validate

    schema = str(ROOT / "workflow/schemas/config.schema.yaml")
    validate(with_row(shipped(), 2000, **{**SETTING, "solver": {**SETTING["solver"],
                                                               "fail_factor": 100.0}}), schema)
    with pytest.raises(WorkflowError, match="'sweeps'"):
        validate(with_row(shipped(), 2000, scheme="implicit", solver=dict(sweeps=5)), schema)
    with pytest.raises(WorkflowError, match="'solver_max_sweeps'"):  # the old flat spelling
        validate(with_row(shipped(), 2000, scheme="implicit", solver_max_sweeps=5), schema)
    with pytest.raises(WorkflowError):
        validate(with_row(shipped(), 2000, scheme="implicit", solver=dict(max_sweeps=-1)), schema)


def test_the_sf5_overlay_pins_the_explicit_scheme_for_kv_2000():
    """tests/configs/sf5.yaml must stay a flagged programme whatever the defaults' scheme."""
    overlay = yaml.safe_load((ROOT / "tests/configs/sf5.yaml").read_text())
    row = next(r for r in overlay["experiments"]["timing"] if float(r["kv"]) == 2000)
    assert row["scheme"] == "explicit" and row["safety_factor"] > 1


def test_the_default_rows_are_the_measured_settings():
    """docs/implicit.md ("The programme's defaults"): every kv the tangentially implicit
    variant with a fixed number of sweeps, at safety factors 30, 3 and 10 (kv = 100 with its
    tangential row not over-relaxed); the divergence runs the lagged scheme at 0.3, solved to
    its tolerance. The quick programme runs the same schemes and solvers at kv = 25 and 2000
    (kv = 2000 at a smaller step, kv = 100 explicit: N = 200, config/quick.yaml)."""
    config = shipped()
    for kv, factor, sweeps, omega_t in ((25, 30, 20, 0.0), (100, 3, 10, 1.0), (2000, 10, 10, 0.0)):
        row = config_row(config, kv)
        assert (row["scheme"], row["safety_factor"]) == ("implicit", factor)
        assert SolverSettings.of(row["solver"]) == SolverSettings(
            tangential="implicit", max_sweeps=sweeps, fail_factor=math.inf,
            tangential_relaxation=omega_t)
    div = programme.timing_row(config, 2000, kind="divergence")
    assert (div["scheme"], div["safety_factor"], "solver" in div) == ("implicit", 0.3, False)
    quick = shipped("config/quick.yaml")
    assert config_row(quick, 100).get("scheme", "explicit") == "explicit"
    for kv in (25, 2000):
        assert {k: config_row(quick, kv).get(k) for k in programme.SCHEME_KEYS} == \
            {k: config_row(config, kv).get(k) for k in programme.SCHEME_KEYS}
    q = programme.timing_row(quick, 2000, kind="divergence")
    assert (q["scheme"], q["safety_factor"], "solver" in q) == ("implicit", 0.3, False)


def with_divergence_timing(config: dict, **timing) -> dict:
    config = copy.deepcopy(config)
    config["sets"]["divergence"]["timing"] = timing
    return config


def test_the_divergence_runs_take_their_own_step_and_scheme():
    """``sets.divergence.timing`` replaces the safety factor and scheme of kv's row for the
    divergence runs only; a scheme named there comes with its own solver (the defaults here),
    not the row's; the sweep runs of the same kv keep the row."""
    base = with_row(shipped(), 2000, **SETTING)
    config = with_divergence_timing(base, safety_factor=0.25, scheme="implicit")
    kv = config["sets"]["divergence"]["kv"]
    wild = SimpleNamespace(mu=0.5, kv=kv, n=1000)
    for job in programme.experiment_runs(config, "divergence", wild):
        exp = Experiment(**job)
        assert (exp.safety_factor, exp.scheme, exp.solver) == (0.25, "implicit", SolverSettings())
    assert programme.experiment_runs(config, "sweep", wild) == \
        programme.experiment_runs(base, "sweep", wild)
    explicit = with_divergence_timing(base, scheme="explicit")
    for job in programme.experiment_runs(explicit, "divergence", wild):
        assert "scheme" not in job and "solver" not in job
    programme.check_programme(config)


@pytest.mark.parametrize("timing, match", [
    (dict(scheme="explicit", solver=dict(max_sweeps=5)), r"sets\.divergence\.timing\.solver"),
    (dict(scheme="implicit", solver=dict(relaxation=2.5)),
     r"sets\.divergence\.timing\.solver\.relaxation"),
])
def test_a_bad_divergence_timing_is_refused_naming_its_key(timing, match):
    with pytest.raises(ValueError, match=match):
        programme.check_programme(with_divergence_timing(shipped(), **timing))
