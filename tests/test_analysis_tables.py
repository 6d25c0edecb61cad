"""The tables of the yield curves (floedem.analysis.tables)."""

import numpy as np
import pandas as pd
import pytest

from floedem import analysis as an
from yield_data import PSTAR, ellipse_set, make_experiment


def test_divergence_intercepts_table(tmp_path):
    drift = lambda c, v: (lambda t: (c * t / 0.03, v * t / 0.03))  # noqa: E731
    exps = [make_experiment(0, 0, ratio=r, orientation=o, seed=0, set_name="divergence",
                            n_intervals=15, interval=0.002, kv=2000.0,
                            drift=drift((10 + r) * PSTAR, (8 + 4 * r) * PSTAR))
            for r in (1.0, 0.0, -1.0, -2.0, -5.0) for o in ("x", "y")]
    yc = an.assemble(exps, "divergence", "time", times=[0.012, 0.03])
    df = an.divergence_intercepts(yc)
    assert list(df["curve"]) == ["t=0.012", "t=0.03"]
    # sigma_v = 0 at ratio -2, where sigma_c = 8 (times t/0.03)
    assert list(df["sigma_c_at_sigma_v_zero"]) == pytest.approx([3.2, 8.0])
    assert list(df["ratio_at_sigma_v_zero"]) == pytest.approx([-2.0, -2.0])
    path = an.write_divergence_intercepts(yc, tmp_path / "divergence.csv")
    assert pd.read_csv(path).shape[0] == 2


# --------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------


def friction_yc():
    exps = []
    for mu, (P, e) in {0.1: (6.0, 2.2), 0.5: (10.0, 2.0), 1.0: (12.0, 1.8)}.items():
        exps += ellipse_set(P, e, mu=mu, noise=0.1, rng=np.random.default_rng(int(mu * 10)))
    return an.assemble(exps, "friction", "mu")


def test_table1_columns_and_values(tmp_path):
    yc = friction_yc()
    path = an.write_table1(yc, tmp_path / "tables" / "table1.csv")
    df = pd.read_csv(path)
    assert tuple(df.columns) == an.TABLE1_COLUMNS == (
        "mu", "sigma1_dev_normal", "sigma1_dev_tangential", "sigma1_dev_total",
        "sigma1_dev_total_std", "n_runs", "flagged")
    assert list(df["mu"]) == [0.1, 0.5, 1.0]
    assert list(df["n_runs"]) == [6, 6, 6]
    assert np.allclose(df["sigma1_dev_normal"] + df["sigma1_dev_tangential"],
                       df["sigma1_dev_total"], atol=1e-5)
    # pure shear on the ellipse: (sigma_c - sigma_v)/2 = P / (2 e)
    assert df["sigma1_dev_total"].iloc[1] == pytest.approx(10.0 / 4.0, abs=0.15)
    with pytest.raises(ValueError):
        an.table1(yc, kv=25.0)


def test_yield_fits_columns(tmp_path):
    yc = friction_yc()
    damping = an.assemble(ellipse_set(10.0, 2.0, kv=25.0, set_name="damping", seeds=(0,))
                          + ellipse_set(9.0, 1.5, kv=2000.0, set_name="damping", seeds=(0,)),
                          "damping", "kv")
    path = an.write_yield_fits([yc, damping], tmp_path / "yield_fits.csv", n_boot=10)
    df = pd.read_csv(path)
    assert tuple(df.columns) == an.YIELD_FITS_COLUMNS == (
        "set", "curve", "ellipse_P", "ellipse_aspect_ratio", "ellipse_aspect_ratio_std",
        "fit_rms", "teardrop_rms", "lens_rms", "max_normality_deviation_deg",
        "mean_normality_deviation_deg", "n_points", "fit_n_params", "teardrop_n_params",
        "lens_n_params", "teardrop_fit_P", "teardrop_fit_rms", "teardrop_fit_n_params",
        "lens_fit_P", "lens_fit_rms", "lens_fit_n_params", "ellipse_aic", "teardrop_fit_aic",
        "lens_fit_aic", "flagged")
    assert list(df["curve"]) == ["mu=0.1", "mu=0.5", "mu=1", "kv=25", "kv=2000"]
    assert list(df["set"]) == ["friction"] * 3 + ["damping"] * 2
    assert df["ellipse_aspect_ratio"].iloc[4] == pytest.approx(1.5, rel=1e-6)
    assert df["ellipse_P"].iloc[3] == pytest.approx(10.0, rel=1e-6)
    assert df["fit_rms"].iloc[3] < 1e-6 < df["teardrop_rms"].iloc[3]
    assert (df["max_normality_deviation_deg"] >= df["mean_normality_deviation_deg"]).all()
    assert list(df["n_points"]) == [6] * 5
    assert (df["fit_n_params"] == 2).all() and (df["teardrop_fit_n_params"] == 1).all()
    assert (df["teardrop_n_params"] == 0).all() and (df["lens_n_params"] == 0).all()
    # a fitted size can only do better than the isotropic point's
    assert (df["teardrop_fit_rms"] <= df["teardrop_rms"] + 1e-9).all()
    assert (df["lens_fit_rms"] <= df["lens_rms"] + 1e-9).all()
    # points on an ellipse: the ellipse wins on equal terms
    assert (df["ellipse_aic"].iloc[3:] < df[["teardrop_fit_aic", "lens_fit_aic"]].iloc[3:].min(axis=1)).all()


def test_size_check_table(tmp_path):
    offsets = {0: -0.3, 1: 0.0, 2: 0.4}
    normal = ellipse_set(10.0, 2.0, seeds=(0, 1, 2), seed_offsets=offsets, set_name="friction",
                         ratios=(1.0, 0.0, -1.0))
    doubled = []
    for r, shift in zip((1.0, 0.0, -1.0), (0.1, 0.35, 0.8)):
        doubled += ellipse_set(10.0 + shift * 2, 2.0, seeds=(0, 1, 2), set_name="size_check",
                               size="doubled", ratios=(r,))
    # the doubled points move off the ellipse as P grows: compare with the real values
    yc = an.assemble(normal + doubled, "size_check", "size")
    assert list(yc["curve"].values) == ["size=normal", "size=doubled"]
    path = an.write_size_check(yc, tmp_path / "size_check.csv")
    df = pd.read_csv(path)
    assert tuple(df.columns) == an.SIZE_CHECK_COLUMNS
    assert list(df["ratio"]) == [-1.0, 0.0, 1.0]
    assert list(df["n_normal_samples"]) == [3, 3, 3]
    c_dbl = yc["sigma_c"].sel(curve="size=doubled").values / PSTAR
    c_nrm = an.hibler_ellipse_point(10.0, 2.0, np.array([-1.0, 0.0, 1.0]))[0]
    assert np.allclose(df["sigma_c_doubled"], c_dbl, atol=1e-5)
    assert np.allclose(df["sigma_c_normal_min"], c_nrm - 0.3, atol=1e-5)
    assert np.allclose(df["sigma_c_normal_max"], c_nrm + 0.4, atol=1e-5)
    expect = (c_dbl >= c_nrm - 0.3) & (c_dbl <= c_nrm + 0.4)
    assert list(df["sigma_c_within_spread"]) == list(expect)
    assert "of 3 ratios" in an.size_check_verdict(df)
    # the file round trip keeps the string curve values
    yc.to_netcdf(tmp_path / "size_check.nc")
    back = an.load_yield_curve(tmp_path / "size_check.nc")
    assert list(back["curve_value"].values) == ["normal", "doubled"]
    assert an.size_check(back).equals(an.size_check(yc))
