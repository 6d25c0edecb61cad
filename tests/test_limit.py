"""The infinite-viscosity limit (floedem.studies.limit, `snakemake -j2 limit`): the
extrapolation in 1/kv and claim 8's verdict on synthetic data with a known limit, the
study's input checks, a small real sweep, and the workflow target on the quick config."""

import math

import numpy as np
import pandas as pd
import pytest

from floedem.runs import samples
from floedem.claims import verdict
from floedem.studies import limit
from floedem.studies.limit import LimitStudy, extrapolate
from floedem.core import SolverSettings
from floedem.workflow import limit as limit_workflow

KV = np.array([1e3, 1e4, 1e5, 1e6])


@pytest.mark.parametrize("s_inf, amp, p", [(10.0, 5000.0, 1.0), (4.0, -3.0, 0.5),
                                           (-2.0, 40.0, 0.7)])
def test_richardson_finds_a_known_limit_and_rate(s_inf, amp, p):
    e = extrapolate(KV, s_inf + amp * KV ** -p, noise=1e-14)
    assert e.method == "richardson"
    assert e.limit == pytest.approx(s_inf, abs=1e-9 * abs(amp))
    assert e.rate == pytest.approx(p, rel=1e-6)


def test_richardson_on_an_uneven_kv_grid():
    kv = np.array([250.0, 1000.0, 2000.0, 1e4])
    e = extrapolate(kv, 7.0 - 300.0 / kv, noise=1e-14)
    assert e.limit == pytest.approx(7.0, abs=1e-9) and e.rate == pytest.approx(1.0, rel=1e-6)


def test_a_sweep_converged_to_its_noise_takes_the_last_kv_and_the_slope_above_it():
    v = 10.0 + 5000.0 / KV
    e = extrapolate(KV, v, noise=0.1)   # the last change, 0.0045, is noise
    assert e.method == "converged" and e.limit == v[-1]
    assert e.rate == pytest.approx(1.0, abs=0.01)  # from kv 1e3, 1e4 (above the noise)
    assert e.last_change == pytest.approx(v[-1] - v[-2])


def test_a_sweep_that_neither_converges_nor_shrinks_has_no_limit():
    e = extrapolate(KV, [1.0, 2.0, 1.0, 2.0], noise=0.01)
    assert e.method == "not converged" and math.isnan(e.limit)


@pytest.mark.parametrize("kv, value, noise", [
    ([1e3, 1e4], [1.0, 2.0], 0.0),                 # two points
    ([1e3, 1e3, 1e4], [1.0, 2.0, 3.0], 0.0),       # not increasing
    ([1e3, math.nan, 1e5], [1.0, 2.0, 3.0], 0.0),  # NaN kv
    ([-1e3, 1e4, 1e5], [1.0, 2.0, 3.0], 0.0),      # negative kv
    ([1e3, 1e4, 1e5], [1.0, math.inf, 3.0], 0.0),  # non-finite value
    ([1e3, 1e4, 1e5], [1.0, 2.0, 3.0], -1.0),      # negative noise
])
def test_extrapolate_refuses_bad_input(kv, value, noise):
    with pytest.raises(ValueError, match="extrapolate"):
        extrapolate(kv, value, noise)


# --------------------------------------------------------------------------------------
# claim 8's verdict
# --------------------------------------------------------------------------------------


def synthetic_table(offset: float, se: float) -> pd.DataFrame:
    """kv = 2000 points ``offset`` (P*/m^2, on sigma_c and sigma_v) from a limit of known
    value, with seed standard errors ``se``."""
    rows = []
    for ratio, c, v in ((1.0, 25.0, 26.0), (0.0, 27.0, 16.0), (-1.0, 19.0, 5.0)):
        for kv, scheme, d in ((2000.0, "implicit", offset), (math.inf, "limit", 0.0)):
            rows.append(dict(kv=kv, ratio=ratio, sigma_c=c + d, sigma_v=v + d,
                             sigma_dev=0.5 * (c - v), n_runs=3, scheme=scheme, flagged=0,
                             sigma_c_se=se, sigma_v_se=se, sigma_dev_se=se))
    return pd.DataFrame(rows)[limit.TABLE_COLUMNS]


def test_the_verdict_measures_the_distance_in_standard_errors():
    v = limit.limit_verdict(synthetic_table(0.03, 0.1))
    assert v.distance == pytest.approx(0.03 * math.sqrt(2))
    assert v.standard_error == pytest.approx(0.1 * math.sqrt(2))
    assert v.z == pytest.approx(0.3) and v.verdict == "within the seeds' noise"
    p = np.array([25.53, 21.53, 12.03])   # mean stresses of the kv = 2000 points
    assert v.relative == pytest.approx(0.03 * math.sqrt(2) / math.sqrt(np.mean(p ** 2)))
    assert v.n_ratios == 3
    far = limit.limit_verdict(synthetic_table(1.0, 0.1))
    assert far.z == pytest.approx(10.0) and far.verdict == "resolved"
    one_seed = limit.limit_verdict(synthetic_table(0.03, math.nan))
    assert one_seed.verdict == "not resolved"


def test_the_claim_row_holds_near_the_limit_and_fails_far_from_it():
    near = limit.claim_row(synthetic_table(0.03, 0.05), tolerance=0.05)
    assert near.number == 8 and near.direction == "within" and near.verdict == "holds"
    far = limit.claim_row(synthetic_table(5.0, 0.05), tolerance=0.05)
    assert far.verdict == "fails"
    assert far.verdict == verdict(far.value, far.uncertainty, "within", 0.0, 0.05)
    assert not near.flagged
    t = synthetic_table(0.03, 0.05)
    t.loc[(t["scheme"] == "implicit") & (t["ratio"] == 0.0), "flagged"] = 1
    assert limit.claim_row(t, tolerance=0.05).flagged
    assert limit.claim_row(t, tolerance=0.2).tolerance == 0.2


def test_the_verdict_needs_the_kv_and_the_limit_rows():
    t = synthetic_table(0.0, 0.1)
    with pytest.raises(ValueError, match="kv = 100"):
        limit.limit_verdict(t, kv=100.0)
    with pytest.raises(ValueError, match="limit row"):
        limit.limit_verdict(t[t["scheme"] != "limit"])


def test_fit_and_limit_tables_recover_a_synthetic_limit():
    """Seed points s(kv) = s_inf + A / kv plus a seed offset: the tables' limit rows are the
    known limit, and the rows carry the six columns of the issue first."""
    study = LimitStudy(ratios=(1.0, -1.0), seeds=(1, 2, 3), kv=(1e3, 1e4, 1e5, 1e6),
                       reference_kv=1e3, noise_floor=0.0)
    rows = []
    for seed in study.seeds:
        for kv in study.kv:
            for ratio, (c, v) in zip(study.ratios, ((25.0, 26.0), (19.0, 5.0))):
                c_kv, v_kv = c - 500.0 / kv + 0.01 * seed, v - 2000.0 / kv + 0.01 * seed
                rows.append(dict(scheme="implicit", seed=seed, kv=kv, ratio=ratio, sigma_c=c_kv,
                                 sigma_v=v_kv, sigma_dev=0.5 * (c_kv - v_kv),
                                 mean_stress=0.5 * (c_kv + v_kv), flagged=0))
    pts = pd.DataFrame(rows)
    fits = limit.fit_table(pts, study)
    assert set(fits["method"]) == {"richardson"}
    assert np.allclose(fits["rate"], 1.0)
    table = limit.limit_table(pts, fits, study)
    assert list(table.columns[:6]) == ["kv", "ratio", "sigma_c", "sigma_v", "sigma_dev", "n_runs"]
    lim = table[table["scheme"] == "limit"].set_index("ratio")
    assert lim.loc[1.0, "sigma_c"] == pytest.approx(25.02, abs=1e-9)
    assert lim.loc[-1.0, "sigma_v"] == pytest.approx(5.02, abs=1e-9)
    assert math.isinf(lim["kv"].iloc[0]) and (lim["n_runs"] == 3).all()
    ref = fits[(fits["ratio"] == -1.0) & (fits["quantity"] == "sigma_v")].iloc[0]
    assert ref["reference_distance"] == pytest.approx(-2.0, abs=1e-9)


# --------------------------------------------------------------------------------------
# the study's settings
# --------------------------------------------------------------------------------------


BASE = dict(ratios=(1.0, -1.0), seeds=(1,))


@pytest.mark.parametrize("change, match", [
    (dict(kv=(2000.0, math.nan, 1e5)), "kv must be a positive finite"),
    (dict(kv=(2000.0, -1e4, 1e5)), "kv must be a positive finite"),
    (dict(kv=(2000.0, 1e4, math.inf)), "kv must be a positive finite"),
    (dict(kv=(2000.0, 1e4)), "at least three"),
    (dict(kv=(1e4, 2000.0, 1e5)), "kv must increase"),
    (dict(reference_kv=100.0), "reference_kv"),
    (dict(solver=dict(tolerance=-1e-4)), "implicit.solver.tolerance"),
    (dict(solver=dict(tolerance=math.nan)), "implicit.solver.tolerance"),
    (dict(solver=dict(max_sweeps=0)), "implicit.solver.max_sweeps"),
    (dict(solver=dict(max_sweeps=2.5)), "implicit.solver.max_sweeps"),
    (dict(solver=dict(relaxation=2.0)), "implicit.solver.relaxation"),
    (dict(duration=0.0), "duration"),
    (dict(long_duration=0.01), "long_duration"),
    (dict(seeds=()), "seeds"),
    (dict(ratios=(math.nan,)), "ratios"),
    (dict(orientation="z"), "orientation"),
    (dict(explicit=(limit.ExplicitCheck(kv=2000.0, seeds=(7,)),)), "seed 7"),
    (dict(explicit=(limit.ExplicitCheck(kv=2000.0, seeds=(1,), ratios=(0.3,)),)), "ratio 0.3"),
    (dict(explicit=(limit.ExplicitCheck(kv=-5.0, seeds=(1,)),)), "explicit kv"),
])
def test_the_study_refuses_bad_settings(change, match):
    with pytest.raises(ValueError, match=match):
        LimitStudy(**{**BASE, **change})


def test_the_study_reads_the_programme_config():
    import yaml

    from test_workflow import ROOT

    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    study = limit_workflow.from_programme(cfg)
    assert study.solver == SolverSettings(tolerance=1e-4, max_sweeps=1000, relaxation=1.5,
                                          fail_factor=100.0)
    assert study.ratios == (1.0, 0.5, 0.25, 0.0, -0.5, -1.0)
    assert study.kv[-1] == 1e6 and study.reference_kv == 2000.0
    assert (2000.0, 3) in study.explicit_jobs()
    assert study.explicit_runs(1e5, 1) == [(1e5, -1.0)]
    cfg["limit"]["kv"] = [2000, 1e4, -1]
    with pytest.raises(ValueError, match="kv must be"):
        limit_workflow.from_programme(cfg)
    cfg["limit"]["kv"] = [2000, 1e4, 1e5]
    cfg["limit"]["implicit"]["solver"]["sweeps"] = 5
    with pytest.raises(ValueError, match="implicit.solver.sweeps is not a solver setting"):
        limit_workflow.from_programme(cfg)
    del cfg["limit"]["implicit"]["solver"]["sweeps"]
    cfg["limit"]["bogus"] = 1
    with pytest.raises(ValueError, match="unknown key"):
        limit_workflow.from_programme(cfg)


# --------------------------------------------------------------------------------------
# a small real sweep
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_sweep():
    study = LimitStudy(ratios=(0.0, -1.0), seeds=(1,), kv=(2000.0, 1e4, 1e5),
                       duration=0.006, interval=0.002, long_duration=0.008, noise_floor=0.01,
                       explicit=(limit.ExplicitCheck(kv=2000.0, seeds=(1,), ratios=(-1.0,)),))
    sample = samples.prepare(samples.Preparation(n_disks=100), study.mu, 1)
    runs = [limit.run_set(sample, study, study.implicit_runs(), "implicit"),
            limit.run_set(sample, study, study.explicit_runs(2000.0, 1), "explicit")]
    long = limit.run_set(sample, study, [(2000.0, r) for r in study.ratios], "implicit",
                         study.long_duration)
    return study, runs, long


def test_the_implicit_stresses_at_kv_1e4_and_1e5_are_close(small_sweep):
    study, runs, _ = small_sweep
    pts = limit.points(runs, study.pstar)
    imp = pts[pts["scheme"] == "implicit"].set_index(["kv", "ratio"])
    for ratio in study.ratios:
        a, b = imp.loc[(1e4, ratio)], imp.loc[(1e5, ratio)]
        for q in ("sigma_c", "sigma_v"):
            assert abs(a[q] - b[q]) < 0.01 * a["mean_stress"], (ratio, q)
    checks = limit.check_table(pts)
    assert len(checks) == 1 and abs(checks["mean_stress_change"].iloc[0]) < 0.02


def test_the_products_have_their_columns_and_units(small_sweep, tmp_path):
    from floedem.data import io

    study, runs, long = small_sweep
    pts = limit.points(runs, study.pstar)
    fits = limit.fit_table(pts, study)
    table = limit.limit_table(pts, fits, study)
    assert list(table.columns) == limit.TABLE_COLUMNS
    assert set(table["scheme"]) == {"implicit", "explicit", "limit"}
    assert len(table) == 3 * 2 + 1 + 2
    assert np.isfinite(table[["sigma_c", "sigma_v", "sigma_dev"]].values).all()
    path = io.write_atomic(limit.combined(runs, study), tmp_path / "kv_limit.nc")
    ds = io.open_dataset(path)
    assert ds.sizes["run"] == 7 and ds["sigma_c"].attrs["units"] == "N m-1"
    assert ds["kv"].attrs["units"] == "N s m-1" and "kernel_hash" in ds.attrs
    lt = limit.long_table([long], study)
    assert set(lt["window"].astype(str)) == {"standard", "late", "last"}
    assert (lt["t_end"].max()) == pytest.approx(study.long_duration)
    from floedem.plots import plot_kv_limit
    png, = plot_kv_limit(table, fits, study, tmp_path / "kv_limit.png")
    assert png.stat().st_size > 10_000
    v = limit.limit_verdict(table, 2000.0)
    assert v.verdict == "not resolved" and math.isfinite(v.distance)  # one seed: no SE


@pytest.mark.long
def test_the_limit_target_runs_on_the_quick_config(tmp_path):
    """`snakemake -j2 limit` on config/quick.yaml (about 20 s)."""
    from test_workflow import QUICK, copy_workflow, snakemake

    cwd = copy_workflow(tmp_path)
    snakemake(cwd, "-j2", "limit", *QUICK)
    table = pd.read_csv(cwd / "results/tables/kv_limit.csv")
    assert list(table.columns[:6]) == ["kv", "ratio", "sigma_c", "sigma_v", "sigma_dev", "n_runs"]
    for f in ("results/tables/kv2000_long.csv", "results/tables/kv_limit_fit.csv",
              "results/limit/kv_limit.nc", "results/figures/kv_limit.png"):
        assert (cwd / f).stat().st_size > 0, f
    claim = pd.read_csv(cwd / "results/tables/kv_limit_claim.csv")
    from floedem.claims import CLAIMS_COLUMNS
    assert list(claim.columns) == list(CLAIMS_COLUMNS) and len(claim) == 1
    assert claim["number"].iloc[0] == 8
    assert claim["tolerance"].iloc[0] == pytest.approx(0.05)   # quick.yaml's limit.tolerance
    log = (cwd / "logs/limit/products.log").read_text()
    assert "from the limit" in log and "claim 8" in log and "done: wall time" in log
    assert "INFO floedem.studies.limit: implicit kv 2000" in (
        cwd / "logs/limit/implicit_seed1.log").read_text()


def test_a_bad_limit_config_is_refused_naming_the_key(tmp_path):
    from workflow_runs import config_error, copy_workflow, edited_config

    cwd = copy_workflow(tmp_path)

    def negative_kv(c):
        c["limit"]["kv"] = [2000, -1.0e+4, 1.0e+5]

    assert "limit.kv[1]" in config_error(cwd, *edited_config(cwd, "bad.yaml", negative_kv))
