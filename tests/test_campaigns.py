"""Campaigns as data (floedem.workflow.campaigns, workflow/rules/campaigns.smk): a tiny
campaign with a set the paper has not runs end to end from its config file alone; a
meaningless campaign is refused naming the key; the shipped campaigns plan without error; the
paper's programme as a campaign's sets finds its sets by role; the per-sample fits against
fits of each sample's points made here."""

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from floedem import analysis as an
from floedem.data import io
from floedem.workflow import campaigns, config_file
from floedem.workflow.programme import check_programme
from workflow_runs import ROOT, copy_workflow, merged_config, planned_jobs, snakemake
from test_cf_compliance import cf_errors
from yield_data import ellipse_set

TINY = "tests/configs/tiny_campaign.yaml"


def _campaign(**set_changes) -> dict:
    """The tiny campaign's first set over config/config.yaml, changed (no concentration)."""
    override = yaml.safe_load((ROOT / TINY).read_text())
    del override["campaign"]["concentration"]
    override["campaign"]["sets"] = override["campaign"]["sets"][:1]
    override["campaign"]["sets"][0].update(set_changes)
    return merged_config(override)


def _series() -> dict:
    """The tiny campaign whole, its concentration series included."""
    return merged_config(yaml.safe_load((ROOT / TINY).read_text()))


def _check(config: dict) -> None:
    config_file.validate(config)
    check_programme(config)
    campaigns.check_campaign(config)


@pytest.mark.long
def test_a_tiny_campaign_runs_end_to_end_from_its_file_alone(tmp_path):
    copy_workflow(tmp_path)
    snakemake(tmp_path, "-j2", "campaign", "--configfile", TINY)
    out = tmp_path / "results/campaigns/tiny"
    run = out / "experiments/pl2.5r3-sp0.0399_mu0.7_kv500_N60_normal_seed1"
    assert sorted(p.name for p in run.iterdir()) == ["ev-0.02_x.nc", "ev0.02_x.nc", "ev0_x.nc"]
    sample = io.read_sample(out / "samples/relax/pl2.5r3-sp0.0399_mu0.7_N60_seed1.nc")
    r = sample.state.radius
    assert sample.attrs["prep_size_distribution"] == "power_law" and 2 < r.max() / r.min() <= 3
    ds = io.open_dataset(run / "ev-0.02_x.nc")
    assert (ds.attrs["mu"], ds.attrs["kv"], ds.attrs["duration"]) == (0.7, 500.0, 0.004)
    yc = an.load_yield_curve(out / "yield_curves/stiff.nc")
    assert list(yc["curve"].values) == ["mu=0.7"] and yc.sizes["ratio"] == 3
    fits = pd.read_csv(out / "fits.csv")
    assert list(fits.columns[:5]) == ["set", "role", "size_distribution", "stop_pressure",
                                      "sample_area_fraction"]
    assert list(fits.columns[5:]) == [*an.FITS_COLUMNS[1:], "in_atlas"]
    row = fits.iloc[0]
    assert row["size_distribution"] == "pl2.5r3" and row["n_samples"] == 1
    assert row["sample_area_fraction"] == pytest.approx(sample.attrs["area_fraction"], rel=1e-5)
    pure = yc.sel(ratio=-1.0).isel(curve=0)
    expected = 0.5 * (float(pure["sigma_c"]) - float(pure["sigma_v"])) / float(yc.attrs["pstar"])
    assert row["pure_shear_strength"] == pytest.approx(expected, rel=1e-5)
    assert np.isfinite(row["ellipse_e"]) and math.isnan(row["ellipse_e_se"])  # one sample
    for figure in ("stiff", "all_sets"):
        assert (out / f"figures/{figure}.png").stat().st_size > 10_000
    assert list(fits["set"]) == ["stiff", "loose1", "loose2", "loose3"]
    assert list(fits["in_atlas"]) == [True, False, False, False]
    atlas = io.open_dataset(out / "yield_atlas.nc")
    assert atlas["ellipse_aspect_ratio"].sel(mu=0.7, kv=500.0) == row["ellipse_e"]
    assert atlas.sizes == {"mu": 1, "kv": 1}  # the atlas's set alone
    assert cf_errors(out / "yield_atlas.nc", tmp_path) == []
    assert (out / "yield_atlas.png").stat().st_size > 10_000
    # the strength against concentration: four densities, the loosest the least dense
    densities = pd.read_csv(out / "concentration.csv")
    assert list(densities.columns) == list(an.concentration.DENSITY_COLUMNS)
    iso = densities[densities["point"] == "isotropic"]
    assert list(iso["set"]) == ["loose1", "loose2", "loose3", "stiff"]
    at = yc.sel(ratio=1.0).isel(curve=0)
    assert iso.loc[iso["set"] == "stiff", "strength"].item() == pytest.approx(
        0.5 * float(at["sigma_c"] + at["sigma_v"]) / float(yc.attrs["pstar"]), rel=1e-5)
    fit = pd.read_csv(out / "concentration_fit.csv").set_index(["point", "quantity"])
    assert np.isfinite(fit.loc[("isotropic", "d_ln_P_dA_area_fraction"), "value"])
    assert 0.8 < fit.loc[("preparation", "jamming_A_J"), "value"] < 0.9
    assert (out / "concentration.png").stat().st_size > 10_000


MEANINGLESS = {
    "two sets of one name": (dict(), "campaign.sets[1].name"),
    "a role twice": (dict(role="friction"), "campaign.sets[1].role"),
    "mu and kv both lists": (dict(mu=[0.3, 0.7], kv=[100, 500]), "campaign.sets[0].kv"),
    "a friction set with several kv": (dict(role="friction", kv=[100, 500]),
                                       "campaign.sets[0].kv"),
    "a divergence set without times": (dict(role="divergence"), "campaign.sets[0].role"),
    "times between interval ends": (dict(times=[0.0015]), "campaign.sets[0].times[0]"),
    "times beyond the run": (dict(times=[0.005]), "campaign.sets[0].times[0]"),
    "two ratios naming one file": (dict(ratios=[-1.0, -1.0000001]), "campaign.sets[0].ratios[1]"),
    "a ratio past the bound": (dict(sizes={"distribution": "power_law", "ratio": 12}),
                               "campaign.sets[0].sizes.ratio"),
    "a cell past memory": (dict(n_disks=10**9), "campaign.sets[0].n_disks"),
    "a stop pressure naming another's file": (dict(stop_pressure=0.03990001),
                                              "campaign.sets[1]"),
    "an unknown key": (dict(colour="blue"), "campaign.sets[0]"),
    "a timing row's interval that does not divide": (None, "campaign.timing[0].interval"),
}


@pytest.mark.parametrize("case", MEANINGLESS)
def test_a_meaningless_campaign_is_refused_naming_the_key(case):
    changes, key = MEANINGLESS[case]
    config = _campaign()
    first = config["campaign"]["sets"][0]
    if case in ("two sets of one name", "a role twice", "a stop pressure naming another's file"):
        first.update(role="friction") if case == "a role twice" else None
        second = {**first, **changes}
        if case != "two sets of one name":
            second["name"] = "other"
        if case == "a stop pressure naming another's file":
            first["stop_pressure"] = 0.0399
        config["campaign"]["sets"].append(second)
    elif changes is None:
        config["campaign"]["timing"][0]["interval"] = 0.0015
    else:
        first.update(changes)
    with pytest.raises(ValueError) as e:
        _check(config)
    message = str(e.value)
    assert key in message and "\n" not in message, message


SERIES_REFUSED = {
    "a set it has not": (lambda c: c["concentration"]["sets"].__setitem__(0, "nosuch"),
                         r"campaign.concentration.sets\[0\] = 'nosuch' is no set"),
    "three densities": (lambda c: c["concentration"]["sets"].pop(0),
                        "campaign.concentration.sets has 3 densities"),
    "another mu": (lambda c: c["concentration"].update(mu=0.5),
                   r"campaign.concentration.sets\[0\] \('loose1'\) runs mu \[0.7\]"),
    "no pure-shear point": (lambda c: c["sets"][1].update(ratios=[1.0, 0.0]),
                            r"\('loose1'\) has no ratio \[-1.0\]"),
    "another distribution": (lambda c: c["sets"][2].pop("sizes"),
                             r"\('loose2'\): sizes eq9, N = 60, against pl2.5r3"),
    "one density twice": (lambda c: c["sets"][2].update(stop_pressure=0.005),
                          r"\('loose2'\): stop_pressure 0.005 is an earlier set's"),
    "an atlas set it has not": (lambda c: c.update(atlas=["stiff", "nosuch"]),
                                r"campaign.atlas\[1\] = 'nosuch' is no set"),
    "an atlas with a point twice": (lambda c: c.update(atlas=True),
                                    r"campaign.sets\[1\] \('loose1'\) runs mu = 0.7, kv = 500 "
                                    r"as campaign.sets\[0\] does"),
}


@pytest.mark.parametrize("case", SERIES_REFUSED)
def test_a_meaningless_concentration_series_is_refused_naming_the_key(case):
    config = _series()
    _check(config)  # as shipped: a series of four densities
    change, message = SERIES_REFUSED[case]
    change(config["campaign"])
    with pytest.raises(ValueError, match=message) as e:
        _check(config)
    assert "\n" not in str(e.value)


def test_the_series_takes_each_densitys_isotropic_and_pure_shear_runs():
    config = _series()
    inputs = campaigns.concentration_inputs(config)
    assert list(inputs) == ["loose1", "loose2", "loose3", "stiff"]
    assert inputs["loose1"] == [
        f"results/campaigns/tiny/experiments/pl2.5r3-sp0.005_mu0.7_kv500_N60_normal_seed1/"
        f"ev{e}_x.nc" for e in ("0.02", "-0.02")]
    assert [p.rpartition("/")[2] for p in inputs["stiff"]] == ["ev0.02_x.nc", "ev-0.02_x.nc"]
    assert campaigns.concentration_params(config)["stop_pressure"] == {
        "loose1": 0.005, "loose2": 0.01, "loose3": 0.02, "stiff": 0.0399}
    assert set(campaigns.concentration_files(config).values()) <= set(campaigns.products(config))


def _job(config, **wildcards):
    from types import SimpleNamespace

    w = dict(prep="pl2.5r3-sp0.0399", mu="0.7", kv="500", n="60", size="normal", seed="1",
             ev="-0.02", o="x")
    job, = campaigns.experiment_job(config, SimpleNamespace(**{**w, **wildcards}))
    return job


def test_a_sets_own_timing_times_its_runs_alone():
    """A set's ``timing`` over its kv's row (as sets.divergence.timing): its runs take it, a
    set of the same kv without one keeps the row; a scheme named comes with its own solver."""
    config = _campaign(timing={"safety_factor": 1.5})
    config["campaign"]["sets"].append({**config["campaign"]["sets"][0], "name": "other",
                                       "mu": 0.3, "timing": {"scheme": "explicit",
                                                             "safety_factor": 0.2}})
    del config["campaign"]["sets"][1]["timing"]
    _check(config)
    own = _job(config)
    assert own["safety_factor"] == 1.5 and own["scheme"] == "implicit"
    assert own["solver"]["max_sweeps"] == 10  # the row's solver block
    assert own["duration"] == 0.004
    assert _job(config, mu="0.3")["safety_factor"] == 3  # the row's
    config["campaign"]["sets"][1]["timing"] = {"scheme": "explicit", "safety_factor": 0.2}
    other = _job(config, mu="0.3")
    assert other["safety_factor"] == 0.2 and "scheme" not in other  # explicit: the defaults
    with pytest.raises(ValueError, match="no set of the campaign runs pl2.5r3-sp0.0399, mu 0.5"):
        _job(config, mu="0.5")


def test_two_sets_that_share_a_run_must_time_it_alike():
    config = _campaign()
    config["campaign"]["sets"].append({**config["campaign"]["sets"][0], "name": "again",
                                       "timing": {"safety_factor": 1.0}})
    with pytest.raises(ValueError, match=r"campaign.sets\[1\] \('again'\) runs results/campaigns/"
                                         r"tiny/experiments/pl2.5r3-sp0.0399_mu0.7_kv500_N60_"
                                         r"normal_seed1/ev0.02_x.nc as campaign.sets\[0\] \('stiff'\) "
                                         r"does, with another timing"):
        _check(config)
    config["campaign"]["sets"][1]["timing"] = {"safety_factor": 1e-9}
    config["campaign"]["sets"][1]["mu"] = 0.3
    _check(config)  # no run in common: any timing
    config["campaign"]["sets"][1]["timing"] = {"scheme": "explicit", "safety_factor": 1e-6}
    with pytest.raises(ValueError, match=r"campaign.sets\[1\].timing.kv = 500 needs about "
                                         r".* explicit steps.*set campaign.sets\[1\].timing."
                                         r"scheme: implicit"):
        _check(config)  # a step no run can take


def test_a_kv_without_a_row_takes_the_nearest_configured_row():
    rows = {25.0: "a", 100.0: "b", 2000.0: "c"}
    assert [campaigns.nearest_row(rows, kv) for kv in (10, 50, 300, 500, 1e4)] == \
        ["a", "b", "b", "c", "c"]  # 50: log-halfway, the larger; 300 < sqrt(100 * 2000)
    config = _campaign(kv=[700, 5000], mu=0.7)  # the campaign's own row (500) is configured too
    rows = {float(r["kv"]): r for r in campaigns.timing_rows(config)}
    assert rows[700.0] == {**rows[500.0], "kv": 700.0}
    assert rows[5000.0] == {**rows[2000.0], "kv": 5000.0}
    assert rows[500.0]["duration"] == 0.004 and rows[2000.0]["duration"] == 0.03


def test_the_example_campaign_plans_without_error(tmp_path):
    copy_workflow(tmp_path)
    counts = planned_jobs(tmp_path, "campaign", "--configfile", "config/campaigns/example.yaml")
    # stiff_floes: 1 mu x 1 kv x 2 seeds x 5 ratios x 2 orientations; lognormal_friction: 3 mu
    # x 3 seeds x 6 ratios x 2; samples: a fill and a compaction per seed of each preparation,
    # a relaxation per mu and seed
    assert counts["campaign_experiment"] == 20 + 108
    assert (counts["campaign_fill"], counts["campaign_compact"], counts["campaign_relax"]) == \
        (2 + 3, 2 + 3, 2 + 9)
    assert (counts["campaign_curves"], counts["campaign_fits"], counts["campaign_figure"]) == \
        (2, 1, 3)


def test_the_atlas_means_something_and_makes_its_products():
    config = merged_config(yaml.safe_load((ROOT / "config/campaigns/atlas.yaml").read_text()))
    _check(config)
    sets = campaigns.campaign_sets(config)
    # the atlas's 15 curves and at mu = 0.5, kv = 100 two distributions and four densities
    assert sum(len(campaigns.set_experiments(config, s)) for s in sets) == (15 + 6) * 3 * 6 * 2
    assert len({p for s in sets for p in campaigns.set_samples(config, s)}) == (5 + 6) * 3
    assert [s.tag for s in sets] == ["eq9-sp0.0399"] * 3 + ["pl2.5r5-sp0.0399", "ln0.5r5-sp0.0399",
                                     "eq9-sp0.0025", "eq9-sp0.005", "eq9-sp0.01", "eq9-sp0.02"]
    assert all(s.n_disks == 1000 for s in sets)
    # curves, fits, figures, the atlas and its figure, the concentration's tables and figure
    assert len(campaigns.products(config)) == 9 + 1 + 9 + 1 + 2 + 3
    assert [s.name for s in campaigns.atlas_sets(config)] == ["kv25", "kv100", "kv2000"]


def test_the_programme_is_a_campaign_whose_sets_have_roles():
    from floedem.workflow import products

    config = merged_config({})
    sets = campaigns.programme_sets(config)
    assert {s.name: s.curve_key for s in sets} == products.CURVE_KEY
    assert [s.role for s in sets] == list(products.SETS)
    size = next(s for s in sets if s.role == "size_check")
    assert size.cells() == [(1000, "normal"), (2000, "doubled")]
    claims = products.claims_inputs(config, None)
    assert {k: v for k, v in claims.items() if k in products.SETS} == \
        products.curves(*products.SETS)


def test_per_sample_fits_and_their_standard_error():
    """Two samples on ellipses of different size and shape: each sample's fit is the fit of
    its own points (its own set, made here); the standard error is their spread over sqrt 2
    (std ddof=1 of two values over sqrt 2 = half their difference)."""
    parts = [ellipse_set(10.0, 2.0, seeds=(0,)), ellipse_set(12.0, 1.8, seeds=(1,))]
    yc = an.assemble(parts[0] + parts[1], "two", "mu")
    own = [an.assemble(p, "one", "mu") for p in parts]
    per = [an.fit_hibler_ellipse(*_points(o)) for o in own]
    row = an.set_fits(yc).iloc[0]
    assert row["n_samples"] == 2
    assert row["ellipse_P_se"] == pytest.approx(abs(per[0].P - per[1].P) / 2, rel=1e-6)
    assert row["ellipse_e_se"] == pytest.approx(abs(per[0].e - per[1].e) / 2, rel=1e-6)
    assert row["ellipse_P"] == pytest.approx(11.0, rel=0.02)
    one = an.one_sample(yc, 1)
    assert np.array_equal(one["sigma_c"].values, own[1]["sigma_c"].values)
    assert one["n_runs"].values.tolist() == own[1]["n_runs"].values.tolist()
    # the pure-shear strength: (sigma_c - sigma_v) / 2 at ratio -1 of the ellipse
    c, v = an.hibler_ellipse_point(12.0, 1.8, -1.0)
    assert an.set_fits(own[1]).iloc[0]["pure_shear_strength"] == pytest.approx(0.5 * (c - v))


def _points(yc):
    cp = an.curve_points(yc, str(yc["curve"].values[0]))
    return cp.sigma_c, cp.sigma_v


def test_the_atlas_puts_each_fit_at_its_mu_and_kv(tmp_path):
    """A fits table of three curves on a 2 x 2 grid: each value at its (mu, kv), stresses
    times P*, the fourth point NaN, the file CF-1.8; a (mu, kv) twice is refused."""
    rows = [(0.1, 25.0, 1.5), (0.5, 25.0, 1.8), (0.5, 100.0, 2.1)]
    fits = pd.DataFrame([{"mu": mu, "kv": kv, "ellipse_e": e, "ellipse_e_se": e / 10,
                          "ellipse_P": 10 * e, "ellipse_P_se": e, "pure_shear_strength": 3 * e,
                          "pure_shear_strength_se": 0.3, "flow_rule_angle_mean": 7 * e,
                          "flow_rule_angle_mean_se": 0.7, "n_samples": 3} for mu, kv, e in rows])
    atlas = an.yield_atlas(fits, pstar=2.0)
    assert atlas["ellipse_aspect_ratio"].dims == ("mu", "kv")
    for mu, kv, e in rows:
        at = atlas.sel(mu=mu, kv=kv)
        assert float(at["ellipse_aspect_ratio"]) == e
        assert float(at["ellipse_strength"]) == 2.0 * 10 * e
        assert float(at["ellipse_strength_standard_error"]) == 2.0 * e
        assert float(at["pure_shear_strength"]) == 2.0 * 3 * e
        assert float(at["flow_rule_angle"]) == 7 * e and int(at["n_samples"]) == 3
    assert math.isnan(float(atlas["ellipse_aspect_ratio"].sel(mu=0.1, kv=100.0)))
    assert int(atlas["n_samples"].sel(mu=0.1, kv=100.0)) == 0
    atlas.attrs.update(io.provenance())
    path = io.write_atomic(atlas, tmp_path / "yield_atlas.nc")
    assert cf_errors(path, tmp_path) == []
    with pytest.raises(ValueError, match=r"several curves at \[\(0.5, 25.0\)\]"):
        an.yield_atlas(pd.concat([fits, fits.iloc[[1]]]), pstar=2.0)


def test_an_atlas_with_a_point_twice_is_refused_naming_the_sets():
    config = merged_config(yaml.safe_load((ROOT / "config/campaigns/atlas.yaml").read_text()))
    config["campaign"]["sets"].append({"name": "again", "mu": 0.5, "kv": 100})
    _check(config)  # outside the atlas: the curve is in fits.csv alone
    config["campaign"]["atlas"].append("again")
    with pytest.raises(ValueError, match=r"campaign.sets\[9\] \('again'\) runs mu = 0.5, "
                                         r"kv = 100 as campaign.sets\[1\] does"):
        _check(config)
