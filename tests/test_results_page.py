"""docs/results.md and the README's Table 1 block (floedem.workflow.results_page, rule docs): rendered
from a small hand-made tree of published files; a missing input names the command that makes
it; the README block is replaced in place, idempotently; the committed page is current."""

import json
from pathlib import Path

import pandas as pd
import pytest

from floedem.data import paper
from floedem.workflow import results_page as rp
from floedem.workflow import results_sensitivity as rs

ROOT = Path(__file__).resolve().parents[1]
TEMPLATES = ROOT / "docs" / "templates"


def _csv(root: Path, name: str, rows: list):
    path = root / "tables" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(path, index=False)


def _json(root: Path, name: str, obj: dict):
    path = root / "benchmarks" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj))


def _claim(number, claim, value, verdict, says="the paper says so", unit="P*/m^2", tol=""):
    return dict(claim=claim, paper_says=says, quantity="q", value=value, uncertainty=0.0123,
                verdict=verdict, test="paired t (2 df), one-sided", t=10.0, p=0.004,
                p_opposite=0.996, confidence=0.95, number=number, unit=unit, tolerance=tol,
                detail=f"detail of {claim}", n=3)


def write_fixture(root: Path, liggghts: bool = True):
    """Every input of the page, a few rows each, with numbers the tests look for."""
    _csv(root, "table1.csv", [
        dict(mu=0.1, sigma1_dev_normal=4.111, sigma1_dev_tangential=0.222, sigma1_dev_total=4.333,
             sigma1_dev_total_std=0.05, n_runs=6, flagged=False),
        dict(mu=0.5, sigma1_dev_normal=5.444, sigma1_dev_tangential=1.555, sigma1_dev_total=6.999,
             sigma1_dev_total_std=0.2, n_runs=6, flagged=False),
        dict(mu=1.0, sigma1_dev_normal=5.666, sigma1_dev_tangential=2.777, sigma1_dev_total=8.443,
             sigma1_dev_total_std=0.1, n_runs=6, flagged=False)])
    _csv(root, "claims.csv", [
        _claim(1, "normal_part_increases_mu0.1_0.5", 1.333, "holds"),
        _claim(7, "major_stress_nearly_constant", 0.0777, "fails", unit="1", tol=0.05),
        _claim(12, "curve_ends_at_origin_t0.01", 0.0575, "not resolved", unit="1", tol=0.05)])
    _csv(root, "yield_fits.csv", [dict(
        set="friction", curve="mu=0.5", ellipse_P=25.55, ellipse_aspect_ratio=1.777,
        ellipse_aspect_ratio_std=0.016, fit_rms=0.31, ellipse_aic=-8.1, teardrop_fit_rms=1.7,
        teardrop_fit_aic=10.4, lens_fit_rms=1.03, lens_fit_aic=4.3,
        mean_normality_deviation_deg=10.9, max_normality_deviation_deg=22.5)])
    _csv(root, "kv2000_drift.csv", [
        dict(ratio=-1, interval=i, time=0.002 * (i + 1), n_runs=6, sigma_dev=dev,
             isotropic_point=iso, failing_fraction=ff, point_sigma_dev=7.404,
             point_minus_last=0.234, point_minus_last_std=0.05)
        for i, (dev, iso, ff) in enumerate([(9.505, 28.3, 0.92), (8.0, 27.0, 0.8),
                                            (7.171, 25.7, 0.67)])])
    _csv(root, "size_check.csv", [dict(
        ratio=-1, sigma_c_normal_mean=18.84, sigma_c_normal_min=18.69, sigma_c_normal_max=19.05,
        sigma_c_doubled=19.03, sigma_c_within_spread=True, sigma_v_normal_mean=4.84,
        sigma_v_normal_min=4.82, sigma_v_normal_max=4.86, sigma_v_doubled=4.98,
        sigma_v_within_spread=False)])
    _csv(root, "experiment_flags.csv", [
        dict(kv=kv, safety_factor=sf, chatter=ch, flagged=False)
        for kv, sf, ch in [(25, 0.3, 1e-6), (100, 0.2, 2e-6), (2000, 0.3, 3.3e-3)]])
    _csv(root, "calibration.csv", [
        dict(role="scan", variant="stop_pressure=0.03", stop_pressure=0.03, dev_pure_shear=6.36,
             dev_pure_shear_std=0.28, dev_pure_shear_se=0.11, n_runs=6, fitted=6.31,
             tolerance="", meets_tolerance="", area_fraction=0.898, coordination=4.87,
             overlap_mean=0.022, overlap_max=0.074),
        dict(role="scan", variant="stop_pressure=0.05", stop_pressure=0.05, dev_pure_shear=7.47,
             dev_pure_shear_std=0.29, dev_pure_shear_se=0.12, n_runs=6, fitted=7.50,
             tolerance="", meets_tolerance="", area_fraction=0.930, coordination=5.12,
             overlap_mean=0.033, overlap_max=0.107),
        dict(role="root", stop_pressure=0.039856, fitted=6.9),
        dict(role="confirmation", variant="stop_pressure=0.0399", stop_pressure=0.0399,
             dev_pure_shear=6.999, dev_pure_shear_std=0.2, dev_pure_shear_se=0.0803, n_runs=6,
             fitted=6.9, tolerance=0.02, meets_tolerance=True, area_fraction=0.915,
             coordination=5.01, overlap_mean=0.0274, overlap_max=0.0861)])
    _csv(root, "preparation_sensitivity.csv", [
        dict(variant="stop_pressure=0.0399", role="defaults+confirmation", parameter="stop_pressure",
             dev_pure_shear=6.999, dev_pure_shear_se=0.08, dev_pure_shear_normal=5.444,
             dev_pure_shear_tangential=1.555, area_fraction=0.915, coordination=5.01),
        dict(variant="compaction_mu=own", role="sensitivity", parameter="compaction_mu",
             dev_pure_shear=3.0647, dev_pure_shear_se=0.05, dev_pure_shear_normal=2.55,
             dev_pure_shear_tangential=0.51, area_fraction=0.871, coordination=4.1)])
    _csv(root, "model_sensitivity.csv", [
        dict(variant="default", choice="default", setting="radius arm", paired=True,
             sigma1_dev_total=6.999, delta_total=0, delta_total_se=0, delta_normal=0,
             delta_tangential=0),
        dict(variant="stress_arm=branch", choice="stress arm", setting="branch vector",
             paired=True, sigma1_dev_total=6.79, delta_total=-0.2066, delta_total_se=0.0003,
             delta_normal=-0.16, delta_tangential=-0.04)])
    _csv(root, "kv_limit_claim.csv", [dict(
        claim="kv2000_at_limit", number=8, value=0.00132, uncertainty=0.0133, verdict="holds",
        tolerance=0.05, detail="distance 0.0286 P*/m^2: within the seeds' noise")])
    _csv(root, "kv_limit_fit.csv", [
        dict(ratio=-1, quantity=q, limit=12.3069, rate=0.75, method="converged",
             last_change=0.017, noise=0.04, reference_kv=2000, reference_value=12.2785,
             reference_distance=-0.0284, reference_relative=-0.00231)
        for q in ("mean_stress", "sigma_c")])
    _csv(root, "kv_limit_checks.csv", [
        dict(seed=1, kv=2000, ratio=-1, mean_stress_change=-0.0012326, sigma_dev_change=0.0005,
             kernel_s_explicit=4.3, kernel_s_implicit=0.87)])
    _csv(root, "kv2000_long.csv", [
        dict(ratio=-1, window=w, t_start=t0, t_end=t1, sigma_c=19.68, sigma_v=4.87,
             sigma_dev=7.41, change=ch, change_se=0.007, drift=dr)
        for w, t0, t1, ch, dr in [("standard", 0.002, 0.03, 0, -0.005),
                                  ("late", 0.03, 0.1, -0.0097, -0.00097)]])
    sizes = ("1000", "4000")
    _json(root, "kernel.json", dict(
        particle_steps_per_s={"1000": 1.234e7, "4000": 9.4e6},
        particle_steps_per_s_median={"1000": 7.3e6, "4000": 9.3e6},
        time_per_particle_step_ns={"1000": 81.0, "4000": 106.4},
        contact_updates_per_s={n: 2e7 for n in sizes}, contacts_per_disk={n: 3.98 for n in sizes},
        neighbour_entries_per_disk={n: 4.63 for n in sizes}, repeats={n: 3 for n in sizes},
        steps={n: 4000 for n in sizes}, particle_steps_per_s_by_path={"avx2": 9.4e6, "scalar": 7.1e6},
        simd_path="avx2", cost_ratio_largest_to_smallest=1.313, peak_rss_mb=214.7, cpu="Test CPU",
        build_flags="-O3", kv=100.0, mu=0.5, strain_rate=[0.02, -0.01], safety_factor=0.5,
        threads=1))
    if liggghts:
        per = {"floedem": 5.5e7, "floedem_same_law": 5.1e7, "liggghts": 8.8e6}
        _json(root, "liggghts.json", dict(
            ratio={"4000": 6.251}, ratio_same_law={"4000": 5.8},
            particle_steps_per_s={"4000": per}, contacts_per_disk={"4000": {k: 4.0 for k in per}},
            neighbour_builds={"4000": {"floedem": 0, "floedem_same_law": 20, "liggghts": 19}},
            dt={"4000": 9.6e-6}, liggghts_version="LIGGGHTS-PUBLIC 3.8.0",
            liggghts_contact_model="gran model hooke/stiffness", steps=4000, repeats=3, cpu="Test CPU",
            total_wall_s=30.0))
    _json(root, "implicit.json", dict(
        n_disks=1000, mu=0.5, seed=1, duration=0.03, interval=0.002,
        implicit=dict(safety_factor=0.6, solver_tolerance=0.001, solver_max_sweeps=5,
                      solver_relaxation=1.0, solver_fail_factor="inf"),
        runs=[dict(kv=2000.0, ratio=-1.0, kernel_s=1.687, cpu_s=0.3, steps=990,
                   iterations_per_step=5.0, rel_error_mean=0.002808, rel_error_dev=0.00069,
                   reference_kernel_s=102.8, reference_steps=610515,
                   reference_safety_factor=0.05)]))
    rt = []
    for ratio in (1.0, -1.0):
        for sf, err in ((0.02, 0.0), (0.2, 0.004567), (0.5, 0.0345)):
            rt.append(dict(kv=100, ratio=ratio, N=1000, safety_factor=sf, neighbour_margin=0.1,
                           wall_s=1.5 / sf, steps=int(500 / sf), rel_error_mean=err,
                           rel_error_dev=err / 2, rel_error=err, step_check_change=1e-6,
                           flagged=sf > 0.4, scheme="explicit", solver_max_sweeps="",
                           solver_relaxation="", solver_tolerance="", solver_sweeps_mean="",
                           solver_residual_max=""))
        rt.append(dict(kv=100, ratio=ratio, N=1000, safety_factor=0.7, neighbour_margin=0.1,
                       wall_s=2.0, steps=2790, rel_error_mean=0.003456, rel_error_dev=0.001,
                       rel_error=0.003456, step_check_change=1e-5, flagged=False,
                       scheme="implicit", solver_max_sweeps=3, solver_relaxation=1.0,
                       solver_tolerance=0.001, solver_sweeps_mean=2.9, solver_residual_max=0.1))
    rt.append(dict(kv=100, ratio=-1.0, N=1000, safety_factor=0.375, neighbour_margin=0.1,
                   wall_s=1.0, steps=1400, rel_error_mean=0.0101, rel_error_dev=0.005,
                   rel_error=0.0101, step_check_change=1e-3, flagged=False, scheme="explicit"))
    _csv(root, "runtime_vs_error.csv", rt)
    _csv(root, "stability.csv", [dict(
        kv=100, sf_accuracy=0.375, limiting_ratio=-1, sf_blowup_exception=0.25,
        sf_blowup_displacement=0.70, sf_blowup_energy=0.25, sf_two_disks=0.51,
        sf_recommended=0.2, sf_config=0.2, error_at_config=0.004567,
        energy_residual_stable_max=0.0006, energy_tolerance=0.2,
        chatter_threshold=3e-4, chatter_quiet_max=0.02, chatter_high_min=4.1e-4,
        chatter_false_flags_failing_min=0.022,
        flag_threshold=5e-3, flag_quiet_max=0.014, flag_high_min=7.0e-3,
        flag_false_flags_failing_min=0.044)])
    _csv(root, "flag_quality.csv", [
        dict(indicator="flagged", threshold=t, missed=m, false_flags=f, n_high=69, n_quiet=111,
             own=o, scheme="explicit")
        for t, m, f, o in [(1e-3, 0, 40, 0), (5e-3, 0, 13, 1), (1e-2, 3, 7, 0)]])


def write_strong_fixture(root: Path):
    """The ten-samples claims, Table 1 beside the paper and the size convergence, a few rows
    each."""
    _csv(root, "size_convergence.csv", [
        dict(point="pure_shear", ratio=-1.0, n_disks=n, quantity="sigma1_dev", mean=7.0, std=0.05,
             se=0.03, relative_std=0.004, mean_stress=11.9, n_samples=3, kernel_s_per_run=1.0,
             flagged=False) for n in (1000, 16000)])
    _csv(root, "size_convergence_fit.csv", [dict(
        point="pure_shear", ratio=-1.0, quantity="sigma1_dev", spread_coefficient=0.2345,
        fit_rms=0.001, n_below_tolerance_fit=550.0, n_below_tolerance_measured=1000.0,
        tolerance=0.01, mean_first=7.013, mean_last=6.951, mean_change=-0.0052, chi2=37.0, dof=4,
        p=1.8e-7, confidence=0.95, mean_moves=True)])
    _csv(root, "claims_10_samples.csv", [claim_row("a_holds", "holds", 1e-5, 10),
                                         claim_row("b_unresolved", "holds", 0.00987, 10)])
    _csv(root, "table1_vs_paper.csv", [
        dict(mu=0.5, part=part, paper=paper_value, floedem=ours, uncertainty=se,
             difference=ours - paper_value, relative_difference=(ours - paper_value) / paper_value)
        for part, paper_value, ours, se in (("normal", 6.05, 5.641, 0.029),
                                            ("tangential", 0.84, 0.853, 0.04),
                                            ("total", 6.9, 7.013, 0.057))])


@pytest.fixture
def published(tmp_path):
    root = tmp_path / "published"
    write_fixture(root)
    write_strong_fixture(root)
    return root


def test_page_shows_the_fixture_numbers(published):
    out = rp.render(published, TEMPLATES)
    page = out["results"]
    for text in ("4.11 / 5.98", "**7.00**", "8.44", "1.333", "0.0777", "1.78 +- 0.02",
                 "9.51 -> 7.17", "12.307", "| 0.12% |", "1.23e7", "**6.25**", "LIGGGHTS-PUBLIC 3.8.0",
                 "610515", "0.46 / 0.23", "0.375 (-1)", "5e-3: 0, 13 (12%)", "4.1e-4", "Test CPU",
                 "3.06 (0.05)", "-0.21 (0.00) **beyond 2 se**", "-3.0%", "0.0399", "+1.43%"):
        assert text in page, text
    # the paper's values come from floedem.data.paper, in the page and in the block
    for row in paper.TABLE1:
        assert f"{row.total:.2f}" in out["table1"]
    assert out["table1"] in page or out["table1"].strip() in page
    # the disagreements are stated from the numbers
    assert "below the paper's at every" in out["table1"]
    assert "beyond" not in out["table1"] or "two standard errors" in out["table1"]


def reading_row(reading, mu, tangential, total, recalibrated=False, contradicts="", **kw):
    row = dict(variant=f"reading={reading}" + ("_recalibrated" if recalibrated else ""),
               choice=reading, setting=reading, paired=not recalibrated, mu=mu,
               reading=reading, recalibrated=recalibrated, contradicts=contradicts,
               stop_pressure=0.0399, sigma1_dev_normal=total - tangential,
               sigma1_dev_tangential=tangential, sigma1_dev_tangential_se=0.01,
               sigma1_dev_total=total, sigma1_dev_total_se=0.05, delta_total=0.0,
               delta_total_se=0.0, delta_normal=0.0, delta_tangential=0.0,
               tangential_share=tangential / total,
               paper_tangential_share=paper.table1_row(mu).tangential / paper.table1_row(mu).total,
               ellipse_aspect_ratio=1.7, delta_aspect_ratio=0.0, kernel_seconds=100.0,
               cpu_seconds=20.0, steps_per_run=430, flagged=False)
    row.update(kw)
    return row


def test_the_readings_are_judged_against_the_papers_share(tmp_path):
    """A reading whose share is closer to the paper's than the default's by more than two
    standard errors is "toward"; the page names it with its cost elsewhere."""
    root = tmp_path / "published"
    write_fixture(root)
    write_strong_fixture(root)
    path = root / "tables" / "model_sensitivity.csv"
    rows = pd.read_csv(path).to_dict("records") + [
        reading_row("default", 0.5, 1.37, 7.01), reading_row("default", 1.0, 2.48, 8.11),
        reading_row("ut_no_space", 0.5, 0.90, 6.50, contradicts="eq. (3)", delta_total=-0.51,
                    delta_aspect_ratio=0.12, cpu_seconds=30.0),
        reading_row("ut_no_space", 1.0, 2.45, 8.00, delta_total=-0.11, flagged=True),
        reading_row("ut_no_space", 0.5, 0.95, 6.90, recalibrated=True, stop_pressure=0.045),
        reading_row("ut_no_space", 1.0, 1.60, 8.5, recalibrated=True, stop_pressure=0.045)]
    pd.DataFrame(rows).to_csv(path, index=False)
    page = rp.render(root, TEMPLATES)["results"]
    assert "| ut_no_space *contradicts eq. (3) as printed* | 0.5 |" in page
    assert "13.8% (12.2%) **toward**" in page  # 0.90 / 6.50 against 0.84 / 6.90
    assert "ut_no_space (recalibrated, stop_pressure 0.045) | 1 |" in page
    assert ("ut_no_space (mu = 0.5; runs flagged at mu = 1.0; its total moves by up to -0.51 "
            "P*/m^2, its aspect ratio by up to +0.12, at 1.50 times the default's CPU "
            "time)") in page
    assert "| ut_no_space *contradicts eq. (3) as printed* | 1 (flagged) |" in page
    assert "not in the published table yet" not in page
    ctx = rs.readings_context(pd.DataFrame(rows[-6:]))
    assert [v["toward"] for v in ctx["variants"]] == [[], [0.5], [0.5, 1.0]]


def test_the_size_convergence_is_shown(published):
    page = rp.render(published, TEMPLATES)["results"]
    assert "| pure shear | sigma1' | 7.013 / 6.951 | -0.52% | 0.234 | 550 / 1000 | yes (1.8e-7) |" in page


def test_liggghts_may_be_absent(tmp_path):
    root = tmp_path / "published"
    write_fixture(root, liggghts=False)
    write_strong_fixture(root)
    page = rp.render(root, TEMPLATES)["results"]
    assert "Side by side with LIGGGHTS: not measured" in page
    assert "make liggghts && snakemake -j2 benchmarks" in page


def claim_row(claim, verdict, p, n=3):
    return dict(claim=claim, paper_says="says", quantity="q", value=1.0, uncertainty=0.1,
                verdict=verdict, test=f"paired t ({n - 1} df), one-sided", t=10.0, p=p,
                p_opposite=1 - p, confidence=0.95, number=1, unit="1", tolerance="",
                detail="", n=n)


def test_the_tests_table1_beside_the_paper_and_the_verdicts_that_change(published):
    _csv(published, "claims.csv", [claim_row("a_holds", "holds", 0.004),
                                   claim_row("b_unresolved", "not resolved", 0.0613)])
    page = rp.render(published, TEMPLATES)["results"]
    assert "below 0.05 (a confidence of\n95%)" in page
    assert "| 0.5 | total (calibrated) | 6.90 | 7.01 (0.06) | +0.11 | +2% |" in page
    assert "Of the 2 predictions, 1 differ" in page and "the normal at mu = 0.5 (-7%, -14 se)" in page
    assert "At 10 samples against 3" in page
    assert "`b_unresolved`: not resolved -> **holds** (p 0.061 -> 0.0099" in page
    assert "`a_holds`" not in page.split("The verdicts that change:")[1].split("**Read")[0]


@pytest.mark.parametrize("name, command", [("benchmarks/kernel.json", "snakemake -j2 benchmarks"),
                                           ("tables/table1.csv", "snakemake -j2"),
                                           ("tables/kv_limit_fit.csv", "snakemake -j2 limit"),
                                           ("tables/calibration.csv", "snakemake -j2 calibrate"),
                                           ("tables/claims_10_samples.csv", "snakemake -j2 strong")])
def test_a_missing_input_names_its_target(published, name, command):
    (published / name).unlink()
    with pytest.raises(rp.MissingInputError) as e:
        rp.render(published, TEMPLATES)
    msg = str(e.value)
    assert f"{published / name} is missing: run `{command}` and copy" in msg
    assert msg.count("is missing") == 1


def test_the_readme_block_is_replaced_idempotently(published, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\nbefore\n\n{rp.TABLE1_BEGIN}\nold text 1.00\n{rp.TABLE1_END}\n\nafter\n")
    page = tmp_path / "docs" / "results.md"
    changed = rp.build(published, TEMPLATES, page, readme)
    assert sorted(changed) == sorted([str(page), str(readme)])
    first = readme.read_text()
    assert first.startswith(f"# title\n\nbefore\n\n{rp.TABLE1_BEGIN}\n")
    assert first.endswith(f"{rp.TABLE1_END}\n\nafter\n")
    assert "old text" not in first and "4.11 / 5.98" in first
    assert rp.build(published, TEMPLATES, page, readme) == []  # nothing changes the second time
    assert readme.read_text() == first
    assert rp.replace_block(first, rp.render(published, TEMPLATES)["table1"]) == first


def test_replace_block_needs_one_pair_of_markers():
    with pytest.raises(ValueError, match="expected one line"):
        rp.replace_block("no markers\n", "x\n")
    twice = f"{rp.TABLE1_BEGIN}\n{rp.TABLE1_END}\n" * 2
    with pytest.raises(ValueError, match="expected one line"):
        rp.replace_block(twice, "x\n")
    assert rp.replace_block(f"a\n{rp.TABLE1_BEGIN}\n{rp.TABLE1_END}\nb\n", "x") == \
        f"a\n{rp.TABLE1_BEGIN}\nx\n{rp.TABLE1_END}\nb\n"


def test_paper_table1_is_the_papers():
    assert [(r.mu, r.normal, r.tangential, r.total) for r in paper.TABLE1] == [
        (0.1, 5.98, 0.27, 6.25), (0.5, 6.05, 0.84, 6.90), (1.0, 6.60, 1.18, 7.78)]
    assert paper.table1_row(paper.CALIBRATION_MU).total == 6.90
    with pytest.raises(KeyError):
        paper.table1_row(0.3)


def test_the_committed_page_and_readme_block_are_current():
    """docs/results.md and the README block are what `snakemake -j1 docs` renders from the
    committed results/published/: run it after changing either."""
    out = rp.render(ROOT / "results" / "published", TEMPLATES)
    assert (ROOT / "docs" / "results.md").read_text() == out["results"]
    readme = (ROOT / "README.md").read_text()
    assert rp.replace_block(readme, out["table1"]) == readme


def test_the_flag_table_of_the_page_is_the_studys_not_the_programmes_part():
    import pandas as pd

    from floedem.workflow.page_runtime import flag_quality_context

    rows = [dict(indicator="flagged", threshold=t, missed=m, false_flags=f, n_high=nh,
                 n_quiet=nq, own=o, scheme="explicit", domain=d)
            for d, nh, nq, rows_ in (("study", 69, 111, [(1e-3, 0, 40, 0), (5e-3, 0, 13, 1)]),
                                     ("programme", 6, 35, [(1e-3, 0, 1, 0), (5e-3, 0, 6, 1)]))
            for t, m, f, o in rows_]
    ctx, = flag_quality_context(pd.DataFrame(rows))
    assert (ctx["n_high"], ctx["n_quiet"]) == (69, 111)
    assert ctx["own"]["false_flags"] == 13 and ctx["best"]["false_flags"] == 13


def test_the_atlas_is_shown_where_published_and_left_out_where_not(published):
    """The atlas's fits (optional input): e and P per mu and kv with their standard errors,
    a flagged curve marked; without the file the section is absent."""
    assert "The yield atlas" not in rp.render(published, TEMPLATES)["results"]
    path = published / "campaigns/atlas/fits.csv"
    path.parent.mkdir(parents=True)
    pd.DataFrame([dict(mu=mu, kv=kv, curve=f"mu={mu:g}", ellipse_e=e, ellipse_e_se=0.0123,
                       ellipse_P=P, ellipse_P_se=0.456, flagged=(mu, kv) == (1.0, 2000.0))
                  for mu, kv, e, P in [(0.1, 25.0, 2.187, 21.64), (0.1, 2000.0, 2.061, 22.31),
                                       (1.0, 25.0, 1.526, 26.61), (1.0, 2000.0, 1.479, 26.81)]]
                 ).to_csv(path, index=False)
    page = rp.render(published, TEMPLATES)["results"]
    assert "| mu | e at kv = 25 | e at kv = 2000 | P at kv = 25 | P at kv = 2000 |" in page
    assert "| 0.1 | 2.187 +- 0.012 | 2.061 +- 0.012 | 21.64 +- 0.46 | 22.31 +- 0.46 |" in page
    assert "1.479 +- 0.012 (flagged)" in page and "kv = 2000, mu=1." in page


def test_other_floe_sizes_and_the_concentration_are_shown_where_published(published):
    """Beside the atlas's curves (in_atlas) the campaign's others at the atlas's density are
    the other floe sizes; the concentration tables give the slope against Hibler's C, the
    jamming point and each density's ellipse, the reading computed from them."""
    from floedem import analysis as an
    from test_analysis_concentration import series

    folder = published / "campaigns/atlas"
    folder.mkdir(parents=True)
    samples = series(lambda a: 9.0 * (a - 0.80) ** 0.4)  # A_J 0.80, below the preparation's
    densities, fits, _ = an.concentration_fits(samples)
    densities.to_csv(folder / "concentration.csv", index=False)
    fits.to_csv(folder / "concentration_fit.csv", index=False)
    curve = dict(mu=0.5, kv=100.0, curve="mu=0.5", ellipse_e_se=0.01, ellipse_P_se=0.1,
                 pure_shear_strength=7.0, pure_shear_strength_se=0.05, isotropic_P=25.6,
                 isotropic_P_se=0.08, flow_rule_angle_mean=10.8, flow_rule_angle_mean_se=0.2,
                 flagged=False)
    rows = [dict(curve, set="kv100", size_distribution="eq9", stop_pressure=0.05,
                 sample_area_fraction=0.915, ellipse_e=1.726, ellipse_P=25.58, in_atlas=True),
            dict(curve, set="power_law", size_distribution="pl2.5r5", stop_pressure=0.05,
                 sample_area_fraction=0.926, ellipse_e=1.721, ellipse_P=26.25, in_atlas=False)]
    rows += [dict(curve, set=name, size_distribution="eq9", stop_pressure=sp,
                  sample_area_fraction=0.85, ellipse_e=2.1 - sp, ellipse_P=20.0, in_atlas=False)
             for name, sp in densities.drop_duplicates("set")[["set", "stop_pressure"]].values
             if name != "kv100"]
    pd.DataFrame(rows).to_csv(folder / "fits.csv", index=False)
    page = rp.render(published, TEMPLATES)["results"]
    assert "| mu | e at kv = 100 | P at kv = 100 |" in page  # the atlas: its own curve alone
    assert "| eq9 | 0.9150 | 1.726 +- 0.01 |" in page and "| pl2.5r5 | 0.9260 | 1.721" in page
    iso = fits[(fits["point"] == "isotropic")].set_index("quantity")["value"]
    slope = iso["d_ln_P_dA_area_fraction"]
    assert f"d ln P / dA = {slope:.1f}" in page and f"{slope / 20:.0%} of Hibler's C" in page
    assert "jamming point at A_J = 0.8400" in page
    assert "so it is no law that vanishes at jamming" in page and "(it misses the curve)" in page
    assert "| d0 | 0.01 | 0.8500 | 2.090 +- 0.01 | 20.00 +- 0.1 |" in page
    assert "e falls from 2.09 to 2.05" in page and "depends on compaction" in page
    assert "less than half as strongly as Hibler's law" in page


def test_the_kernel_benchmarks_thread_counts_read_as_one_or_a_list():
    import json

    k = json.loads((ROOT / "results/published/benchmarks/kernel.json").read_text())
    for threads, shown in ((1, 1), ([1], "1"), ([1, 2], "1, 2")):
        assert rp.kernel_context({**k, "threads": threads})["threads"] == shown
