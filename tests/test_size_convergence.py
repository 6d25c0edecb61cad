"""The size-convergence study (floedem.studies.size): its tables on yield curves of known
values, and `snakemake -j2 size` on the quick programme."""

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from floedem.studies import size

PSTAR = 1.0e4


def synthetic_curves(means: dict, spreads: dict, ratios=(0.0, -1.0), seeds=(1, 2, 3)) -> xr.Dataset:
    """Yield curves of one curve per N (``means``, ``spreads``: N -> (sigma_c, sigma_v) in
    P*/m^2 and the samples' deviation of each), two orientations per seed equal (so a
    sample's value is its orientations' mean), the samples at mean + spread * (-1, 0, 1)."""
    ns = sorted(means)
    runs = [(s, o) for s in seeds for o in "xy"]
    shape = (len(ns), len(ratios), len(runs))
    sc, sv = np.zeros(shape), np.zeros(shape)
    offsets = np.linspace(-1.0, 1.0, len(seeds))
    for c, n in enumerate(ns):
        for r, ratio in enumerate(ratios):
            for k, (s, _) in enumerate(runs):
                d = offsets[seeds.index(s)] * spreads[n]
                sc[c, r, k] = (means[n][0] * (1 + 0.1 * r) + d) * PSTAR
                sv[c, r, k] = (means[n][1] * (1 + 0.1 * r) - d) * PSTAR
    return xr.Dataset(
        {"sigma_c_raw": (("curve", "ratio", "run"), sc),
         "sigma_v_raw": (("curve", "ratio", "run"), sv),
         "n_disks": ("curve", np.array(ns, dtype=float)),
         "seed": (("curve", "run"), np.array([[s for s, _ in runs]] * len(ns))),
         "flagged": (("curve", "ratio"), np.zeros((len(ns), len(ratios)), dtype=bool))},
        coords={"curve": [f"n_disks={n}" for n in ns], "ratio": list(ratios)},
        attrs={"curve_key": "n_disks", "pstar": PSTAR})


def test_the_table_averages_orientations_then_samples():
    yc = synthetic_curves({1000: (10.0, 4.0), 4000: (10.0, 4.0)}, {1000: 0.2, 4000: 0.1})
    t = size.size_table(yc, {1000: 0.5})
    assert list(t.columns) == list(size.TABLE_COLUMNS)
    assert list(dict.fromkeys(t.point)) == ["uniaxial_convergence", "pure_shear"]
    row = t[(t.point == "uniaxial_convergence") & (t.n_disks == 1000) & (t.quantity == "sigma1_dev")].iloc[0]
    assert row["mean"] == pytest.approx(3.0) and row.mean_stress == pytest.approx(7.0)
    # sigma1' = (sc - sv)/2 moves by the full spread per sample: deviations -0.2, 0, 0.2
    assert row["std"] == pytest.approx(0.2) and row.se == pytest.approx(0.2 / math.sqrt(3))
    assert row.relative_std == pytest.approx(0.2 / 7.0) and row.n_samples == 3
    assert row.kernel_s_per_run == 0.5
    p = t[(t.point == "pure_shear") & (t.n_disks == 4000) & (t.quantity == "mean_stress")].iloc[0]
    assert p["mean"] == pytest.approx(0.5 * 1.1 * 14.0) and p["std"] == pytest.approx(0.0, abs=1e-12)
    assert math.isnan(t[t.n_disks == 4000].kernel_s_per_run.iloc[0])


def test_the_fit_recovers_a_known_spread_and_the_n_below_tolerance():
    c = 0.5   # relative spread 0.5 / sqrt(N) of sigma1', over the mean stress 7
    ns = [1000, 2000, 4000, 8000, 16000]
    yc = synthetic_curves({n: (10.0, 4.0) for n in ns}, {n: 7.0 * c / math.sqrt(n) for n in ns})
    fit = size.size_fit(size.size_table(yc), tolerance=0.01)
    assert list(fit.columns) == list(size.FIT_COLUMNS)
    row = fit[(fit.point == "uniaxial_convergence") & (fit.quantity == "sigma1_dev")].iloc[0]
    assert row.spread_coefficient == pytest.approx(c) and row.fit_rms == pytest.approx(0, abs=1e-12)
    assert row.n_below_tolerance_fit == pytest.approx((c / 0.01) ** 2)   # 2500
    assert row.n_below_tolerance_measured == 4000   # 0.5/sqrt(2000) = 1.1%, 0.5/sqrt(4000) = 0.79%
    # one mean at every N: the test finds no movement
    assert row.p == pytest.approx(1.0) and not row.mean_moves and row.dof == 4


def test_a_mean_that_moves_with_n_is_found():
    ns = [1000, 4000, 16000]
    yc = synthetic_curves({1000: (10.0, 4.0), 4000: (11.0, 4.0), 16000: (12.0, 4.0)},
                          {n: 0.2 for n in ns})
    fit = size.size_fit(size.size_table(yc))
    row = fit[(fit.point == "pure_shear") & (fit.quantity == "sigma1_dev")].iloc[0]
    assert row.mean_moves and row.p < 1e-6
    assert row.mean_change == pytest.approx((1.1 * 1.0) / (0.5 * 1.1 * 16.0))
    # a spread that never falls below the tolerance: no measured N
    assert math.isnan(row.n_below_tolerance_measured)


@pytest.mark.parametrize("kw", [dict(tolerance=0.0), dict(tolerance=1.5), dict(confidence=1.0)])
def test_bad_settings_are_refused(kw):
    yc = synthetic_curves({1000: (10.0, 4.0), 4000: (10.0, 4.0)}, {1000: 0.2, 4000: 0.1})
    with pytest.raises(ValueError, match=next(iter(kw))):
        size.size_fit(size.size_table(yc), **kw)


def test_sigma1_dev_is_left_out_at_isotropic_convergence():
    yc = synthetic_curves({1000: (10.0, 4.0), 4000: (10.0, 4.0)}, {1000: 0.2, 4000: 0.1},
                          ratios=(1.0, -1.0))
    t = size.size_table(yc)
    assert set(t[t.point == "isotropic_convergence"].quantity) == {"mean_stress"}
    assert set(t[t.point == "pure_shear"].quantity) == {"mean_stress", "sigma1_dev"}


def test_curves_of_another_key_are_refused():
    yc = synthetic_curves({1000: (10.0, 4.0), 4000: (10.0, 4.0)}, {1000: 0.2, 4000: 0.1})
    yc.attrs["curve_key"] = "mu"
    with pytest.raises(ValueError, match="n_disks"):
        size.size_table(yc)


def test_a_bad_size_section_is_refused_before_the_first_job(tmp_path):
    from workflow_runs import config_error, copy_workflow, edited_config

    cwd = copy_workflow(tmp_path)

    def no_timing(c):
        c["size_convergence"]["kv"] = 500

    assert "size_convergence.kv = 500 has no row" in config_error(
        cwd, *edited_config(cwd, "bad.yaml", no_timing))


@pytest.mark.long
def test_the_size_target_runs_on_the_quick_programme(quick_copy):
    """`snakemake -j2 size` on the quick run: its N = 200 seed-1 sample is the programme's, and
    its experiments there are the programme's sweep runs, bit for bit."""
    from floedem.data import io
    from workflow_runs import QUICK, snakemake

    snakemake(quick_copy, "-j2", "size", *QUICK)
    t = pd.read_csv(quick_copy / "results/tables/size_convergence.csv")
    assert list(t.columns) == list(size.TABLE_COLUMNS)
    assert sorted(set(t.n_disks)) == [100, 200] and set(t.n_samples) == {2}
    assert set(t.point) == {"isotropic_convergence", "uniaxial_convergence", "pure_shear"}
    assert (t.kernel_s_per_run > 0).all() and np.isfinite(t["mean"]).all()
    fit = pd.read_csv(quick_copy / "results/tables/size_convergence_fit.csv")
    assert len(fit) == 1 + 2 * 2 and (fit.spread_coefficient > 0).all()  # isotropic: p alone
    assert (quick_copy / "results/figures/size_convergence.png").stat().st_size > 10_000
    ours = io.open_dataset(quick_copy / "results/experiments/size/mu0.5_kv100_N200_seed1/ev-0.02_x.nc")
    sweep = io.open_dataset(quick_copy / "results/experiments/sweep/mu0.5_kv100_N200_seed1/ev-0.02_x.nc")
    assert np.array_equal(ours["stress"].values, sweep["stress"].values)
    yc = io.open_dataset(quick_copy / "results/size/yield_curves.nc")
    assert yc.attrs["curve_key"] == "n_disks" and yc["sigma_c"].attrs["units"] == "N m-1"
    # nothing to do a second time
    assert "Nothing to be done" in snakemake(quick_copy, "-n", "size", *QUICK).stdout
