"""The Snakemake workflow: the plan for both programmes, the quick programme end to end,
reruns of only what a change touches, recovery from a killed job, and flagged runs: none in
either default programme, and the quick programme with a kv = 2000 time step past its limit
(tests/configs/sf5.yaml) stopped, or with the opt-in marked in every product."""

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import time

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from PIL import Image
from floedem.workflow import programme

from workflow_runs import (QUICK, ROOT, SNAKEMAKE, config_error, copy_run, copy_workflow, edited_config,
                           job_counts, planned_jobs, recorded, replayed, shared_run, snakemake)

SF5 = [*QUICK, "tests/configs/sf5.yaml"]
SF5_ALLOWED = [*SF5, "tests/configs/allow_flagged.yaml"]


# Derivation of the plans (config/config.yaml): samples needed are mu 0.1, 0.5, 1.0 at N = 1000
# and mu 0.5 at N = 2000 (size check), 3 seeds each: 12 relaxed samples, from one frictionless
# compaction (and one fill) per N and seed, so 6 of each. Sweep jobs, one per
# (mu, kv, N, seed): (0.1, 100), (0.5, 100), (1.0, 100), (0.5, 25), (0.5, 2000) at N = 1000 and
# (0.5, 100) at N = 2000, times 3 seeds = 18; divergence: 1 per seed = 3; the Figure 1
# snapshot 1; 4 sets; fig1 + 6 yield-curve figures; 1 tables job; 1 claims job; Table 1
# beside the paper; the flags of every experiment; all.
FULL_PLAN = dict(prepare_fill=6, prepare_compact=6, prepare_relax=12, run_sweep=18,
                 run_divergence=3, run_snapshot=1, aggregate=4, fig1=1, yield_curve_figure=6,
                 tables=1, claims=1, table1_vs_paper=1, experiment_flags=1, all=1)
# config/quick.yaml: the same with one seed.
QUICK_PLAN = dict(prepare_fill=2, prepare_compact=2, prepare_relax=4, run_sweep=6,
                  run_divergence=1, run_snapshot=1, aggregate=4, fig1=1, yield_curve_figure=6,
                  tables=1, claims=1, table1_vs_paper=1, experiment_flags=1, all=1)
# `snakemake strong` from nothing (config/config.yaml, strong.seeds 1-10, the friction, damping
# and divergence sets): per seed one fill and compaction, 3 relaxations, 5 sweep jobs and a
# divergence job; its 3 sets' curves and its claims.
STRONG_PLAN = dict(prepare_fill=10, prepare_compact=10, prepare_relax=30, run_sweep=50,
                   run_divergence=10, aggregate_strong=3, claims_strong=1, strong=1)


def planned_files(out: str) -> dict:
    """Rule -> [(inputs, outputs)] of every job of a dry run's output (grouped jobs are
    indented)."""
    jobs, rule = {}, None
    for line in out.splitlines():
        if m := re.match(r"^\s*(?:local)?(?:rule|checkpoint) (\w+):$", line):
            rule = m.group(1)
            jobs.setdefault(rule, []).append(([], []))
        elif rule and (m := re.match(r"^\s+(input|output): (.*)$", line)):
            jobs[rule][-1][m.group(1) == "output"].extend(m.group(2).split(", "))
        elif not line.strip():
            rule = None
    return jobs


@pytest.fixture(scope="module")
def dry_run_of(tmp_path_factory):
    """The output of ``snakemake -n ARGS`` on an untouched copy of the workflow, run once for
    each ARGS in the session and shared by the tests that read the same plan."""
    def plan(*args) -> str:
        def make(cwd):
            (copy_workflow(cwd) / "plan.txt").write_text(snakemake(cwd, "-n", *args).stdout)

        name = "plan-" + hashlib.sha256(repr(args).encode()).hexdigest()[:12]
        return (shared_run(tmp_path_factory, name, make) / "plan.txt").read_text()

    return plan


def test_every_mu_of_a_seed_relaxes_from_one_frictionless_compaction(dry_run_of):
    jobs = planned_files(dry_run_of())
    relax = {out[0]: inp for inp, out in jobs["prepare_relax"]}
    for seed in (1, 2, 3):
        for mu in ("0.1", "0.5", "1"):
            assert relax[f"results/samples/relax/mu{mu}_N1000_seed{seed}.nc"] == \
                [f"results/samples/compact/mu0_N1000_seed{seed}.nc"]
    compact = {out[0]: inp for inp, out in jobs["prepare_compact"]}
    assert compact == {f"results/samples/compact/mu0_N{n}_seed{s}.nc": [f"results/samples/fill/N{n}_seed{s}.nc"]
                       for n in (1000, 2000) for s in (1, 2, 3)}


def test_compacting_with_the_sample_friction_makes_one_compaction_per_mu(tmp_path):
    copy_workflow(tmp_path)
    args = edited_config(tmp_path, "own.yaml", lambda c: c["preparation"].update(compaction_mu=None))
    jobs = planned_files(snakemake(tmp_path, "-n", *args).stdout)
    assert len(jobs["prepare_fill"]) == 2 and len(jobs["prepare_compact"]) == 4
    relax = {out[0]: inp for inp, out in jobs["prepare_relax"]}
    assert relax["results/samples/relax/mu0.1_N200_seed1.nc"] == ["results/samples/compact/mu0.1_N200_seed1.nc"]
    assert relax["results/samples/relax/mu1_N200_seed1.nc"] == ["results/samples/compact/mu1_N200_seed1.nc"]


@pytest.mark.parametrize("args, plan", [((), FULL_PLAN), (QUICK, QUICK_PLAN)])
def test_dry_run_plans_the_programme(dry_run_of, args, plan):
    counts = job_counts(dry_run_of(*args))
    assert counts.pop("total") == sum(plan.values())
    assert counts == plan


def test_the_strong_target_shares_the_programmes_runs_and_keeps_its_products_apart(dry_run_of):
    strong, full = dry_run_of("strong"), dry_run_of()
    counts = job_counts(strong)
    assert counts.pop("total") == sum(STRONG_PLAN.values()) and counts == STRONG_PLAN
    outputs = {rule: {f for _, out in jobs for f in out}
               for rule, jobs in planned_files(strong).items()}
    programme = {f for jobs in planned_files(full).values() for _, out in jobs for f in out}
    # the three shared seeds' samples and runs are the programme's own files
    shared = {f for rule in ("prepare_relax", "run_sweep", "run_divergence") for f in outputs[rule]
              if re.search(r"seed[123][/.]", f)}
    assert shared and shared <= programme
    # its yield curves and tables are its own: nothing of the three-sample products
    own = outputs["aggregate_strong"] | outputs["claims_strong"]
    assert own == {"results/samples_10/yield_curves/friction.nc",
                   "results/samples_10/yield_curves/damping.nc",
                   "results/samples_10/yield_curves/divergence.nc",
                   "results/tables/claims_10_samples.csv",
                   "results/samples_10/tables/kv2000_drift.csv"}
    assert not own & programme


def test_bad_config_is_refused_naming_the_key(tmp_path):
    copy_workflow(tmp_path)
    cfg = yaml.safe_load((tmp_path / "config/quick.yaml").read_text())
    cfg["experiments"]["e_c"] = 0
    (tmp_path / "config/bad.yaml").write_text(yaml.safe_dump(cfg))
    assert "experiments.e_c" in config_error(tmp_path, "--configfile", "config/bad.yaml")


# quick_run (tests/conftest.py): the quick programme, run once end to end in the session and
# only read; the tests that run Snakemake on it do so in a copy (quick_copy)


def test_quick_programme_makes_every_product(quick_run):
    from floedem.plots import pixel_size
    from floedem.workflow.figures import made_by

    for name in made_by("fig1", "yield_curve_figure"):
        png = quick_run / "results/figures" / f"{name}.png"
        with Image.open(png) as im:
            assert im.size == pixel_size(name), name
            assert len(set(np.asarray(im.convert("L")).ravel().tolist())) > 10, f"{name} looks empty"
        assert (quick_run / "results/figures" / f"{name}.pdf").stat().st_size > 1000
    header = (quick_run / "results/tables/table1.csv").read_text().splitlines()[0]
    assert header == ("mu,sigma1_dev_normal,sigma1_dev_tangential,sigma1_dev_total,sigma1_dev_total_std,"
                      "n_runs,flagged")
    header = (quick_run / "results/tables/yield_fits.csv").read_text().splitlines()[0]
    assert header.startswith("set,curve,ellipse_P,ellipse_aspect_ratio,ellipse_aspect_ratio_std,"
                             "fit_rms,teardrop_rms,lens_rms,max_normality_deviation_deg,"
                             "mean_normality_deviation_deg,n_points,fit_n_params,")
    assert (quick_run / "results/tables/size_check.csv").exists()
    claims = pd.read_csv(quick_run / "results/tables/claims.csv")
    assert list(claims.columns[:11]) == ["claim", "paper_says", "quantity", "value", "uncertainty",
                                         "verdict", "test", "t", "p", "p_opposite", "confidence"]
    assert (claims["confidence"] == 0.95).all()
    header = (quick_run / "results/tables/table1_vs_paper.csv").read_text().splitlines()[0]
    assert header == "mu,part,paper,floedem,uncertainty,difference,relative_difference"
    assert sorted(claims["number"].unique()) == list(range(1, 18))
    # one seed: no spread, so nothing is resolved, and nothing failed to build
    assert claims["uncertainty"].isna().all() and (claims["verdict"] == "not resolved").all()
    drift = pd.read_csv(quick_run / "results/tables/kv2000_drift.csv")
    assert set(drift["ratio"]) == {1.0, 0.0, -1.0} and (drift["n_runs"] == 2).all()


def test_quick_netcdf_files_open_and_carry_units(quick_run):
    files = sorted((quick_run / "results").rglob("*.nc"))
    # 2 fills, 2 compactions, 4 relaxed samples; 6 sweep jobs x 3 rates x 2 orientations;
    # 2 divergent rates x 2; the snapshot; 4 yield curves
    assert len(files) == 8 + 36 + 4 + 1 + 4
    for path in files:
        with xr.open_dataset(path) as ds:
            for name, var in ds.data_vars.items():
                assert "units" in var.attrs, f"{path.name}: {name}"
            assert ds.attrs.get("kernel_hash"), path.name


def test_quick_outputs_carry_checksums_and_the_umask_mode(quick_run):
    """Every netCDF variable but the scalars has its Fletcher-32 checksum, and every output
    the mode open() gives under the umask of the run."""
    import netCDF4

    umask = os.umask(0)
    os.umask(umask)
    outputs = [p for p in (quick_run / "results").rglob("*") if p.is_file()]
    assert len(outputs) > 50
    for path in outputs:
        assert os.stat(path).st_mode & 0o777 == 0o666 & ~umask, path
        if path.suffix == ".nc":
            with netCDF4.Dataset(path) as nc:
                unchecked = [k for k, v in nc.variables.items()
                             if v.ndim and not v.filters()["fletcher32"]]
            assert unchecked == [], path


def test_every_job_logs_its_wall_time(quick_run):
    logs = sorted((quick_run / "logs").rglob("*.log"))
    assert logs
    for log in logs:
        assert "done: wall time" in log.read_text().splitlines()[-1], log


def test_nothing_to_do_after_a_complete_run(quick_copy):
    assert "Nothing to be done" in snakemake(quick_copy, "-n", *QUICK).stdout


def test_a_changed_parameter_reruns_only_what_it_touches(quick_copy):
    args = edited_config(quick_copy, "edit1.yaml", lambda c: c["figure1"].update(time=0.03))
    assert planned_jobs(quick_copy, *args) == dict(run_snapshot=1, fig1=1, experiment_flags=1,
                                                   all=1, total=4)

    args = edited_config(quick_copy, "edit4.yaml", lambda c: c["claims"].update(size=0.1))
    assert planned_jobs(quick_copy, *args) == dict(claims=1, all=1, total=2)

    args = edited_config(quick_copy, "edit2.yaml",
                         lambda c: c["preparation"].update(rest_speed=2e-5))
    counts = planned_jobs(quick_copy, *args)
    assert "prepare_fill" not in counts and "prepare_compact" not in counts
    assert counts["prepare_relax"] == 4

    args = edited_config(quick_copy, "edit4.yaml",
                         lambda c: c["preparation"].update(stop_pressure=0.05))
    counts = planned_jobs(quick_copy, *args)
    assert "prepare_fill" not in counts
    assert counts["prepare_compact"] == 2 and counts["prepare_relax"] == 4

    def slower_kv25(c):
        c["experiments"]["timing"][0]["safety_factor"] = 0.25

    counts = planned_jobs(quick_copy, *edited_config(quick_copy, "edit3.yaml", slower_kv25))
    assert counts["run_sweep"] == 1 and "prepare_relax" not in counts
    # the damping set alone runs kv = 25: the other sets' curves and the snapshot figure keep
    assert counts["aggregate"] == 1 and "fig1" not in counts


def test_a_killed_job_leaves_nothing_complete_and_a_rerun_recovers(quick_run, tmp_path):
    cwd = copy_workflow(tmp_path)
    sample = "results/samples/relax/mu0.5_N200_seed1.nc"
    (cwd / sample).parent.mkdir(parents=True)
    shutil.copy(quick_run / sample, cwd / sample)
    os.utime(cwd / sample)
    run_dir = "results/experiments/sweep/mu0.5_kv100_N200_seed1"
    target = f"{run_dir}/ev-0.02_y.nc"  # the last file the job writes
    proc = subprocess.Popen([*SNAKEMAKE, "-j1", target, *QUICK], cwd=cwd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while not list((cwd / run_dir).glob("ev*.nc")) and time.time() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    written = sorted(p.name for p in (cwd / run_dir).glob("ev*.nc"))
    assert 0 < len(written) < 6, written
    for p in (cwd / run_dir).glob("ev*.nc"):  # what exists is complete
        with xr.open_dataset(p) as ds:
            assert ds.sizes["interval"] == 4
    snakemake(cwd, "--unlock", *QUICK)  # a killed Snakemake leaves its lock behind
    snakemake(cwd, "-j1", target, "--rerun-incomplete", *QUICK)
    for p in sorted((quick_run / run_dir).glob("ev*.nc")):
        with xr.open_dataset(p) as ref, xr.open_dataset(cwd / run_dir / p.name) as new:
            for name in ref.data_vars:
                assert np.array_equal(ref[name].values, new[name].values), (p.name, name)


def test_report_is_built(quick_copy):
    r = snakemake(quick_copy, "--report", "results/report.html", *QUICK)
    assert "ERROR" not in r.stderr + r.stdout
    assert (quick_copy / "results/report.html").stat().st_size > 100_000
    from floedem.workflow.figures import FIGURES, made_by

    html = (quick_copy / "results/report.html").read_text(errors="replace")
    for name in made_by("fig1", "yield_curve_figure"):  # each figure's caption, from the table
        assert FIGURES[name].caption[:30] in html, name


@pytest.mark.long
def test_quick_calibration_runs_and_its_check_is_enforced_on_request(tmp_path):
    """The quick programme's calibration end to end (N = 200, one seed: reported, not
    enforced); then the same with calibration.enforce true fails naming both numbers, and
    reruns only the check."""
    cwd = copy_workflow(tmp_path)
    r = snakemake(cwd, "-j2", "calibrate", *QUICK)
    table = pd.read_csv(cwd / "results/calibration/calibration.csv")
    quick = yaml.safe_load((cwd / "config/quick.yaml").read_text())["calibration"]
    configured = yaml.safe_load((cwd / "config/config.yaml").read_text())["preparation"]["stop_pressure"]
    c = table[table.role == "confirmation"].iloc[0]
    # the configured value's own run where the config holds another value than the chosen
    assert list(table.role) == ["scan"] * len(quick["stop_pressure"]) + ["root", "confirmation"] \
        + (["configured"] if c.stop_pressure != configured else [])
    own = table[table.role == "configured"]
    # a configured value that is not the chosen one is a problem unless its run meets the tolerance
    differs = c.stop_pressure != configured and not (own.meets_tolerance.all() and own.sensible.all())
    root = table[table.role == "root"].stop_pressure.iloc[0]
    assert c.stop_pressure == float(f"{root:.{quick['significant_digits']}g}")
    # the confirmation ran at the chosen value, the defaults at the config's
    assert (cwd / f"results/calibration/variants/stop_pressure={c.stop_pressure:g}.nc").exists()
    assert c.config_stop_pressure == configured
    sensitivity = pd.read_csv(cwd / "results/tables/preparation_sensitivity.csv").set_index("variant")
    assert sensitivity.loc["compaction_mu=own", "role"] == "sensitivity"
    assert "defaults" in sensitivity.loc[f"stop_pressure={configured:g}", "role"]
    assert (cwd / "results/figures/preparation_sensitivity.png").stat().st_size > 10_000
    log = (cwd / "logs/calibration/calibrate.log").read_text()
    assert "done: wall time" in log.splitlines()[-1]
    if differs:
        assert "not enforced" in log and f"{c.stop_pressure:g}" in log

    # with calibration.enforce true only the check reruns, and fails on what it logged
    args = edited_config(cwd, "enforced.yaml", lambda cfg: cfg["calibration"].update(enforce=True))
    assert planned_jobs(cwd, "calibrate", *args) == dict(calibrate=1, total=1)
    r = snakemake(cwd, "-j1", "calibrate", *args, check=False)
    expected = [m.split("(calibration.enforce is false): ")[1] for m in log.splitlines() if "not enforced" in m]
    assert (r.returncode != 0) == bool(expected)
    for message in expected:
        assert message in (cwd / "logs/calibration/calibrate.log").read_text()
    if differs:
        assert f"stop_pressure = {configured:g}, but the calibration chose {c.stop_pressure:g}" in r.stdout + r.stderr


# --------------------------------------------------------------------------------------
# flagged runs (floedem.runs.flags)
# --------------------------------------------------------------------------------------

def experiment_files(cwd):
    return sorted((cwd / "results/experiments").rglob("*.nc"))


def run_flags(path) -> dict:
    """An experiment file's flags, read from the file itself."""
    with xr.open_dataset(path) as ds:
        return {k: int(ds.attrs[k]) for k in ("step_check_flagged", "chatter_flagged",
                                                "above_stable_limit", "flagged")}


def test_no_run_of_the_quick_programme_is_flagged(quick_run):
    files = experiment_files(quick_run)
    assert len(files) == 36 + 4 + 1
    for path in files:
        assert run_flags(path) == {"step_check_flagged": 0, "chatter_flagged": 0,
                                   "above_stable_limit": 0, "flagged": 0}, path
    tables = sorted((quick_run / "results/tables").glob("*.csv"))
    assert {t.stem for t in tables} == {"table1", "yield_fits", "size_check", "point_vs_last",
                                        "divergence_intercepts", "claims", "kv2000_drift",
                                        "experiment_flags", "table1_vs_paper"}
    for table in tables:
        if table.stem == "table1_vs_paper":  # its columns are fixed; table1.csv flags the points
            continue
        t = pd.read_csv(table)
        assert "flagged" in t.columns and not t["flagged"].any(), table.name
    listed = pd.read_csv(quick_run / "results/tables/experiment_flags.csv")
    assert sorted(listed["file"]) == [str(p.relative_to(quick_run)) for p in files]
    for name in ("friction", "damping", "divergence", "size_check"):
        with xr.open_dataset(quick_run / f"results/yield_curves/{name}.nc") as yc:
            assert not yc["flagged"].values.any()


def test_no_run_of_the_full_programme_is_flagged(dry_run_of):
    """The full programme is too slow for the test suite, so its record is checked: the flags
    of every experiment of a full run (results/published/tables/experiment_flags.csv, the
    workflow's own table). The record must cover the experiments that config/config.yaml
    plans now, at the timing it sets now, with no run flagged: a changed setting fails here
    until a full run refreshes the record."""
    from floedem.runs.checks import CHATTER_THRESHOLD

    jobs = planned_files(dry_run_of())
    planned = sorted(out for rule in ("run_sweep", "run_divergence", "run_snapshot")
                     for _, outs in jobs[rule] for out in outs)
    record = pd.read_csv(ROOT / "results/published/tables/experiment_flags.csv")
    assert sorted(record["file"]) == planned
    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    rows = [programme.timing_row(config, row.kv, kind="divergence" if "/divergence/" in row.file
                                 else "sweep") for row in record.itertuples()]
    for row, t in zip(record.itertuples(), rows):
        assert (row.duration, row.interval, row.safety_factor) == \
            (t["duration"], t["interval"], t["safety_factor"]), row.file
    # a safety factor past 1 only where the step has no stability limit (the tangentially
    # implicit variant), so never above_stable_limit
    tangent = [(t.get("solver") or {}).get("tangential") == "implicit" for t in rows]
    assert all(t["safety_factor"] <= 1 for t, free in zip(rows, tangent) if not free)
    # chatter is the explicit scheme's sign of a step past its limit, not the implicit one's
    explicit = [t.get("scheme", "explicit") == "explicit" for t in rows]
    assert (record["chatter"][explicit] <= CHATTER_THRESHOLD).all()
    assert not record["step_check_flagged"].any()
    assert not (record["chatter_flagged"].any() or record["above_stable_limit"].any()
                or record["flagged"].any())


def test_the_sf5_overlay_changes_only_the_kv2000_safety_factor():
    """... and pins the explicit scheme there (the quick programme's kv = 2000 row is
    implicit): eq. (10) at 5 times its limit."""
    from floedem.workflow.programme import SCHEME_KEYS

    quick = yaml.safe_load((ROOT / "config/quick.yaml").read_text())["experiments"]["timing"]
    sf5 = yaml.safe_load((ROOT / "tests/configs/sf5.yaml").read_text())
    assert list(sf5) == ["experiments", "sets"] and list(sf5["experiments"]) == ["timing"]
    assert sf5["sets"] == {"divergence": {"timing": {"safety_factor": 5.0, "scheme": "explicit"}}}

    def explicit_at_5(t):
        kept = {k: v for k, v in t.items() if k not in SCHEME_KEYS}
        return dict(kept, safety_factor=5.0, scheme="explicit")

    assert sf5["experiments"]["timing"] == [explicit_at_5(t) if t["kv"] == 2000 else t
                                            for t in quick]
    allowed = yaml.safe_load((ROOT / "tests/configs/allow_flagged.yaml").read_text())
    assert allowed == {"experiments": {"allow_flagged": True}}


# the sets whose runs the sf5 overlay leaves alone (no kv = 2000 run in them)
UNTOUCHED = ("friction", "size_check")


def untouched_products() -> list:
    """The yield curves of the untouched sets and the figures drawn from them alone: what the
    sf5 programme would make again as the quick programme made it."""
    from floedem.workflow.figures import FIGURES, made_by

    figures = [name for name in made_by("fig1", "yield_curve_figure")
               if set(FIGURES[name].sets) <= set(UNTOUCHED)]
    return ([f"results/yield_curves/{name}.nc" for name in UNTOUCHED]
            + [f"results/figures/{name}.{ext}" for name in figures for ext in ("png", "pdf")])


@pytest.fixture(scope="module")
def sf5_run(quick_run, tmp_path_factory):
    """The sf5 programme from the quick programme's samples, experiments and untouched
    products (only the kv = 2000 runs change), once in the session: first as configured, then
    with the opt-in. The aggregation logs and the products of the first run are noted before
    the second overwrites them. Only read."""
    def make(cwd):
        copy_run(quick_run, cwd, ("results/samples", "results/experiments", ".snakemake/metadata",
                                  *untouched_products()))
        refused = snakemake(cwd, "-j2", *SF5, check=False)
        logs = {p.stem: p.read_text() for p in (cwd / "logs/aggregation").glob("*.log")}
        made = sorted(str(p.relative_to(cwd)) for folder in ("yield_curves", "tables", "figures")
                      for p in (cwd / "results" / folder).glob("*"))
        allowed = snakemake(cwd, "-j2", *SF5_ALLOWED, check=False)
        (cwd / "sf5_run.json").write_text(json.dumps(dict(
            refused=recorded(refused), made=made, logs=logs, allowed=recorded(allowed))))

    cwd = shared_run(tmp_path_factory, "sf5", make)
    run = json.loads((cwd / "sf5_run.json").read_text())
    return cwd, (replayed(run["refused"]), set(run["made"])), run["logs"], replayed(run["allowed"])


# the experiment folders of each set (the layout of rules/common.smk) and a folder's curve
SET_RUNS = {
    "friction": ("sweep/mu*_kv100_N200_seed1", lambda d: f"mu={d.split('_')[0][2:]}"),
    "damping": ("sweep/mu0.5_kv*_N200_seed1", lambda d: f"kv={d.split('_')[1][2:]}"),
    "divergence": ("*/mu0.5_kv2000_N200_seed1", None),  # every run in every time curve
    "size_check": ("sweep/mu0.5_kv100_N*_seed1",
                   lambda d: "size=normal" if "_N200_" in d else "size=doubled"),
}


def expected_marks(cwd, set_name, curves) -> set:
    """The (curve, ratio) points of a set that a flagged run contributes to, from the flags
    and rates in the experiment files themselves."""
    pattern, curve_of = SET_RUNS[set_name]
    out = set()
    for path in sorted((cwd / "results/experiments").glob(f"{pattern}/*.nc")):
        if not run_flags(path)["flagged"]:
            continue
        with xr.open_dataset(path) as ds:
            ratio = round(float(ds.attrs["e_v"]) / float(ds.attrs["e_c"]), 9)
        for curve in (curves if curve_of is None else [curve_of(path.parent.name)]):
            out.add((curve, ratio))
    return out


@pytest.mark.long
def test_the_sf5_programme_stops_with_the_error_naming_the_flagged_runs(sf5_run):
    cwd, (refused, made), logs, _ = sf5_run
    assert refused.returncode != 0
    assert "flagged experiment(s)" in refused.stdout + refused.stderr
    flagged = {str(p.relative_to(cwd)): run_flags(p) for p in experiment_files(cwd)
               if run_flags(p)["flagged"]}
    assert flagged and all("_kv2000_" in f for f in flagged)
    failed = {name: text for name, text in logs.items() if "FlaggedRunsError" in text}
    assert failed and set(failed) <= {"damping", "divergence"}
    for name, text in failed.items():
        members = {str(p.relative_to(cwd)) for p in
                   (cwd / "results/experiments").glob(f"{SET_RUNS[name][0]}/*.nc")}
        listed = dict(re.findall(r"- (results/experiments/\S+\.nc): (.*)", text))
        assert set(listed) == {f for f in flagged if f in members}, name
        for f, line in listed.items():
            assert "kv = 2000" in line and "orientation" in line and "seed 1" in line
            assert "above_stable_limit = 1 (safety factor 5 > 1" in line
            assert ("step_check_flagged = 1 (the stresses changed" in line) == \
                bool(flagged[f]["step_check_flagged"])
            assert "chatter_flagged" not in line  # the half-step check ran: not a flag
        assert "experiments.timing[2].safety_factor (kv = 2000, now 5) under 1" in text
        assert "experiments.allow_flagged: true" in text
    # no product of a flagged set, and none of the tables that read them (Table 1 beside the
    # paper reads the friction set alone, which has no flagged run)
    assert not {f"results/yield_curves/{name}.nc" for name in failed} & made
    assert not {f for f in made if f.startswith("results/tables/") and
                "experiment_flags" not in f and "table1_vs_paper" not in f}, made


@pytest.mark.long
def test_the_chatter_warnings_are_in_the_experiment_jobs_logs(sf5_run):
    cwd = sf5_run[0]
    for kind in ("sweep", "divergence"):
        folder = cwd / "results/experiments" / kind / "mu0.5_kv2000_N200_seed1"
        chattered = [p for p in folder.glob("*.nc") if run_flags(p)["chatter_flagged"]]
        log = (cwd / "logs/experiments" / kind / f"{folder.name}.log").read_text()
        assert log.count("WARNING ChatterWarning: CHATTER") == len(chattered), kind
        assert chattered, kind  # a safety factor of 5 chatters


@pytest.mark.long
def test_with_the_opt_in_the_sf5_programme_marks_every_flagged_point(sf5_run, monkeypatch,
                                                                    tmp_path):
    from matplotlib.figure import Figure

    from floedem import analysis, plots
    from test_flags import marks, same_points, stress_points

    cwd, _, _, allowed = sf5_run
    assert allowed.returncode == 0, allowed.stderr[-3000:]
    assert "FlaggedRunsWarning" in (cwd / "logs/aggregation/damping.log").read_text()
    curves, points = {}, {}
    for name in SET_RUNS:
        curves[name] = analysis.load_yield_curve(cwd / f"results/yield_curves/{name}.nc")
        labels = [str(c) for c in curves[name]["curve"].values]
        points[name] = expected_marks(cwd, name, labels)
        yc = curves[name]
        got = {(labels[c], float(yc["ratio"].values[r]))
               for c, r in zip(*np.nonzero(yc["flagged"].values))}
        assert got == points[name], name
    assert points["damping"] and points["divergence"]
    assert not points["friction"] and not points["size_check"]
    tables = cwd / "results/tables"
    fits = pd.read_csv(tables / "yield_fits.csv")
    for row in fits.itertuples():
        assert row.flagged == any(c == row.curve for c, _ in points[row.set]), row.curve
    pv = pd.read_csv(tables / "point_vs_last.csv")
    for row in pv.itertuples():
        assert row.flagged == ((row.curve, row.ratio) in points[row.set]), (row.set, row.curve)
    assert not pd.read_csv(tables / "table1.csv")["flagged"].any()
    assert not pd.read_csv(tables / "size_check.csv")["flagged"].any()
    ends = pd.read_csv(tables / "divergence_intercepts.csv")
    assert dict(zip(ends["curve"], ends["flagged"])) == {
        c: any(c == x for x, _ in points["divergence"]) for c in ends["curve"]}
    drift = pd.read_csv(tables / "kv2000_drift.csv")
    assert dict(drift.groupby("ratio")["flagged"].all()) == {
        r: any(k == ("kv=2000", r) for k in points["damping"]) for r in drift["ratio"].unique()}
    claims = pd.read_csv(tables / "claims.csv").set_index("claim")
    damping_normality = claims.index.str.startswith("strain_rates_not_normal_kv")
    assert not claims.loc[(claims["number"] <= 4) & ~damping_normality, "flagged"].any()  # friction
    for label in curves["damping"]["curve"].values:  # claim 4 for the damping set, per curve
        cid = "strain_rates_not_normal_" + str(label).replace("=", "")
        assert claims.loc[cid, "flagged"] == any(c == str(label) for c, _ in points["damping"]), cid
    assert claims.loc["kv2000_near_infinite_viscosity_limit", "flagged"]
    listed = pd.read_csv(tables / "experiment_flags.csv").set_index("file")["flagged"]
    assert dict(listed) == {str(p.relative_to(cwd)): bool(run_flags(p)["flagged"])
                            for p in experiment_files(cwd)}
    for name in ("fig3", "fig4"):
        assert (cwd / f"results/figures/{name}.png").stat().st_size > 10_000
    # the figure functions draw the marker over every flagged point and its mirror
    drawn, save = [], Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: (drawn.append(self),
                                                                  save(self, *a, **k))[1])
    for draw, name in ((lambda p: plots.fig3(curves["damping"], p, n_boot=3), "damping"),
                       (lambda p: plots.fig4(curves["divergence"], p), "divergence")):
        draw(tmp_path / "figure.png")
        assert same_points(marks(drawn[-1]), stress_points(curves[name], points[name])), name
