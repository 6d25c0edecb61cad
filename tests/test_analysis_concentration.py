"""Strength against concentration (floedem.analysis.concentration): each run's point and area
fraction over the yield point's window, the means over samples, the exponential and power-law
fits against laws they must recover, and the jamming point of the preparation."""

import math

import numpy as np
import pandas as pd
import pytest

from floedem import analysis as an
from yield_data import PSTAR, make_experiment

SEEDS = (1, 2, 3)


def density_runs(strength, area, *, sample_area=None, seeds=SEEDS, jitter=0.0, first=0.5):
    """The runs of one density at e_v = +-e_c (and one at 0, to be left out): the isotropic
    point's p and the pure-shear point's q equal ``strength(A)`` (P*/m^2) at area fraction A
    (``area`` + a per-seed offset ``jitter``), the first interval's A ``first`` (left out of
    the window)."""
    out = []
    for k, s in enumerate(seeds):
        a = area + jitter * (k - 1)
        p = strength(a) * PSTAR
        for o in ("x", "y"):
            for ratio, (c, v) in ((1.0, (p, p)), (-1.0, (1.5 * p, -0.5 * p)), (0.0, (p, 0.1))):
                ds = make_experiment(c, v, ratio=ratio, orientation=o, seed=s)
                n = ds.sizes["interval"]
                ds["area_fraction"] = ("interval", np.r_[first, np.full(n - 1, a)])
                ds["open_area_fraction"] = ("interval", np.r_[0.5, np.full(n - 1, 1.02 - a)])
                ds.attrs.update(sample_area_fraction=(sample_area if sample_area is not None
                                                      else a - 0.001), flagged=0)
                out.append(ds)
    return out


def test_a_runs_values_come_from_its_window():
    ds = density_runs(lambda a: 3.0, 0.9)[0]
    v = an.run_values(ds)
    assert v["point"] == "isotropic" and v["seed"] == 1
    assert v["strength"] == pytest.approx(3.0)
    assert v["area_fraction"] == pytest.approx(0.9)  # not the first interval's 0.5
    assert v["covered_fraction"] == pytest.approx(1 - (1.02 - 0.9))
    shear = next(d for d in density_runs(lambda a: 3.0, 0.9) if d.attrs["ratio"] == -1.0)
    assert an.run_values(shear)["strength"] == pytest.approx(3.0)  # (1.5 p + 0.5 p) / 2
    other = next(d for d in density_runs(lambda a: 3.0, 0.9) if d.attrs["ratio"] == 0.0)
    assert an.run_values(other) is None


def series(strength, areas=(0.85, 0.86, 0.88, 0.90, 0.92), jitter=0.002, stop=None):
    stop = stop or {f"d{k}": 0.01 * (k + 1) for k in range(len(areas))}
    runs = {name: density_runs(strength, a, jitter=jitter,
                               sample_area=0.84 + 2.0 * sp)
            for (name, sp), a in zip(stop.items(), areas)}
    return an.sample_values(runs, stop)


def fit(fits, point, quantity):
    row = fits[(fits["point"] == point) & (fits["quantity"] == quantity)].iloc[0]
    return row["value"], row["se"]


def test_an_exponential_law_gives_its_slope():
    """ln P = a + b A exactly: the slope over the range is b, with no error."""
    samples = series(lambda a: 2.0 * math.exp(20.0 * (a - 0.9)))
    densities, fits, _ = an.concentration_fits(samples)
    for point in an.concentration.POINTS:
        slope, se = fit(fits, point, "d_ln_P_dA_area_fraction")
        assert slope == pytest.approx(20.0, rel=1e-9) and se == pytest.approx(0.0, abs=1e-6)
        assert fit(fits, point, "exponential_rms_ln_P")[0] < 1e-9
    assert list(densities.columns) == list(an.concentration.DENSITY_COLUMNS)
    assert len(densities) == 10 and (densities["n_samples"] == 3).all()
    iso = densities[densities["point"] == "isotropic"]
    assert iso["area_fraction"].is_monotonic_increasing
    assert iso["area_fraction_se"].iloc[0] == pytest.approx(0.002 / math.sqrt(3))
    assert fit(fits, "isotropic", "hibler_C")[0] == an.HIBLER_C


def test_a_power_law_in_the_distance_from_jamming_is_recovered():
    p0, beta, a_j = 30.0, 0.8, 0.842
    samples = series(lambda a: p0 * (a - a_j) ** beta)
    densities, fits, laws = an.concentration_fits(samples)
    for point in an.concentration.POINTS:
        assert fit(fits, point, "power_law_A_J")[0] == pytest.approx(a_j, abs=1e-6)
        assert fit(fits, point, "power_law_beta")[0] == pytest.approx(beta, rel=1e-5)
        assert fit(fits, point, "power_law_P0")[0] == pytest.approx(p0, rel=1e-4)
        assert fit(fits, point, "power_law_rms_ln_P")[0] < 1e-8
        assert fit(fits, point, "exponential_rms_ln_P")[0] > 0.01  # a power law is no exponential
        loosest, _ = fit(fits, point, "local_slope_loosest")
        assert loosest == pytest.approx(beta / (0.848 - a_j), rel=1e-4)  # the loosest sample
        assert laws[point].local_slope(0.9)[0] == pytest.approx(beta / (0.9 - a_j), rel=1e-5)
    # the local slope falls with A, so the densities' column does too
    iso = densities[densities["point"] == "isotropic"]
    assert iso["local_slope"].is_monotonic_decreasing


def test_the_preparations_jamming_point_is_the_intercept():
    samples = series(lambda a: 10 * a)
    _, fits, _ = an.concentration_fits(samples)
    assert fit(fits, "preparation", "jamming_A_J")[0] == pytest.approx(0.84, abs=1e-9)
    assert fit(fits, "preparation", "dA_d_stop_pressure")[0] == pytest.approx(2.0, rel=1e-9)


def test_a_jamming_law_at_the_preparations_jamming_point():
    """A law that vanishes at the preparation's A_J (0.84 in :func:`series`) is fitted with
    A_J held there; one that does not vanish there misses it."""
    _, fits, _ = an.concentration_fits(series(lambda a: 5.0 * (a - 0.84) ** 0.7))
    assert fit(fits, "isotropic", "jamming_law_beta")[0] == pytest.approx(0.7, rel=1e-9)
    assert fit(fits, "isotropic", "jamming_law_rms_ln_P")[0] < 1e-9
    _, fits, _ = an.concentration_fits(series(lambda a: 5.0 * (a - 0.80) ** 0.7))
    assert fit(fits, "isotropic", "jamming_law_rms_ln_P")[0] > 0.01
    assert fit(fits, "isotropic", "power_law_A_J")[0] == pytest.approx(0.80, abs=1e-6)


def test_noise_gives_a_standard_error_that_covers_the_truth():
    rng = np.random.default_rng(5)
    noise = iter(rng.normal(0.0, 0.02, 1000))
    samples = series(lambda a: 2.0 * math.exp(20.0 * (a - 0.9)))
    samples["strength"] *= np.exp([next(noise) for _ in range(len(samples))])
    _, fits, _ = an.concentration_fits(samples)
    slope, se = fit(fits, "isotropic", "d_ln_P_dA_area_fraction")
    assert 0 < se < 5 and abs(slope - 20.0) < 4 * se


def test_too_few_densities_or_no_positive_strength_is_refused():
    with pytest.raises(ValueError, match="3 densities: the concentration fit needs four"):
        an.concentration_fits(series(lambda a: a, areas=(0.85, 0.87, 0.9)))
    with pytest.raises(ValueError, match="isotropic strength is not positive"):
        an.concentration_fits(series(lambda a: a - 0.87))
    with pytest.raises(ValueError, match="no run at e_v = e_c"):
        an.sample_values({"d": [d for d in density_runs(lambda a: 1.0, 0.9)
                                if d.attrs["ratio"] == 0.0]}, {"d": 0.01})


def test_a_flag_of_any_run_marks_its_density():
    runs = {f"d{k}": density_runs(lambda a: 10 * a, a) for k, a in enumerate((0.85, 0.86, 0.88, 0.9))}
    runs["d2"][0].attrs["flagged"] = 1
    samples = an.sample_values(runs, {f"d{k}": 0.01 * (k + 1) for k in range(4)})
    densities, _, _ = an.concentration_fits(samples)
    flagged = densities[densities["flagged"]]
    assert list(zip(flagged["point"], flagged["set"])) == [("isotropic", "d2")]
    assert isinstance(samples, pd.DataFrame)


def test_a_power_law_that_does_not_converge_leaves_the_exponential_law(monkeypatch, caplog):
    def fail(*args, **kw):
        raise RuntimeError("Optimal parameters not found")

    monkeypatch.setattr(an.concentration.optimize, "curve_fit", fail)
    densities, fits, _ = an.concentration_fits(series(lambda a: 2.0 * math.exp(20.0 * (a - 0.9))))
    assert fit(fits, "isotropic", "d_ln_P_dA_area_fraction")[0] == pytest.approx(20.0)
    assert math.isnan(fit(fits, "isotropic", "power_law_beta")[0])
    assert densities["local_slope"].isna().all()
    assert "did not converge" in caplog.text
