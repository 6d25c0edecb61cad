"""Floe-size distributions (floedem.runs.sizes): the drawn diameters against each
distribution written out here from its definition (Kolmogorov-Smirnov on many draws, a test
that must also fail against a wrong distribution), the mean d^2 of each exactly <d>^2 (by
quadrature of the density written here), the bounds, eq. (9) drawn bit for bit as before,
and the preparation's record of the distribution."""

import math

import numpy as np
import pytest
from scipy import integrate, stats

from floedem.runs import samples
from floedem.runs.sizes import MAX_RATIO, SizeDistribution

D = 0.05
N = 20_000


def power_law(alpha, q):
    """(d_min, cdf, pdf) of the number density d^-alpha on [d_min, q d_min] whose mean d^2
    is D^2, from the integrals of x^p written out (alpha = 1 and 3 by their logarithms)."""
    def integral(p):  # of x^p over [1, q]
        return math.log(q) if p == -1 else (q ** (p + 1) - 1) / (p + 1)
    d_min = D / math.sqrt(integral(2 - alpha) / integral(-alpha))
    norm = d_min ** (1 - alpha) * integral(-alpha)

    def pdf(d):
        return d ** -alpha / norm

    def cdf(d):
        d = np.clip(d, d_min, q * d_min)
        if alpha == 1:
            return np.log(d / d_min) / math.log(q)
        return (d ** (1 - alpha) - d_min ** (1 - alpha)) / (norm * (1 - alpha))
    return d_min, cdf, pdf


def lognormal(sigma, q):
    """(d_min, cdf, pdf) of a lognormal with log-spread sigma truncated to [d_min, q d_min]
    about its median sqrt(q) d_min, d_min found by quadrature so that the mean d^2 is D^2."""
    def moment2(d_min):
        base = stats.lognorm(sigma, scale=math.sqrt(q) * d_min)
        mass = base.cdf(q * d_min) - base.cdf(d_min)
        return integrate.quad(lambda d: d * d * base.pdf(d), d_min, q * d_min,
                              epsabs=0, epsrel=1e-13)[0] / mass
    # mean d^2 scales as d_min^2
    d_min = D / math.sqrt(moment2(1.0))
    base = stats.lognorm(sigma, scale=math.sqrt(q) * d_min)
    lo, hi = base.cdf(d_min), base.cdf(q * d_min)
    return (d_min, lambda d: (base.cdf(np.clip(d, d_min, q * d_min)) - lo) / (hi - lo),
            lambda d: base.pdf(d) / (hi - lo))


def eq9():
    """(d_min, cdf, pdf) of eq. (9): d^2 / D^2 = 1.5 - R uniform on [0.5, 1.5]."""
    lo, hi = D / math.sqrt(2), D * math.sqrt(1.5)
    return lo, lambda d: np.clip(d, lo, hi) ** 2 / D**2 - 0.5, lambda d: 2 * d / D**2


CASES = {
    "eq9": (SizeDistribution(), eq9()),
    "power law 2.5, 5": (SizeDistribution("power_law", ratio=5, alpha=2.5), power_law(2.5, 5)),
    "power law 3, 8 (log moment)": (SizeDistribution("power_law", ratio=8, alpha=3.0),
                                    power_law(3.0, 8)),
    "power law 1, 3 (log norm)": (SizeDistribution("power_law", ratio=3, alpha=1.0),
                                  power_law(1.0, 3)),
    "lognormal 0.5, 5": (SizeDistribution("lognormal", ratio=5, sigma=0.5), lognormal(0.5, 5)),
    "lognormal 0.2, 10": (SizeDistribution("lognormal", ratio=10, sigma=0.2), lognormal(0.2, 10)),
}


@pytest.mark.parametrize("case", CASES)
def test_draws_follow_the_distribution(case):
    dist, (d_min, cdf, _) = CASES[case]
    d = dist.draw(N, D, np.random.default_rng(7))
    assert stats.kstest(d, cdf).pvalue > 1e-3
    lo, hi = dist.bounds(D)
    ratio = math.sqrt(3) if dist.kind == "eq9" else dist.ratio
    assert lo == pytest.approx(d_min, rel=1e-10) and hi / lo == pytest.approx(ratio)
    assert d.min() >= lo * (1 - 1e-12) and d.max() <= hi * (1 + 1e-12)
    # the sample's mean d^2 within four standard errors of <d>^2
    assert abs(np.mean(d**2) - D**2) < 4 * np.std(d**2) / math.sqrt(N)


@pytest.mark.parametrize("case", CASES)
def test_the_mean_of_d_squared_is_that_of_eq9(case):
    dist, (d_min, _, pdf) = CASES[case]
    lo, hi = dist.bounds(D)
    mass = integrate.quad(pdf, lo, hi, epsabs=0, epsrel=1e-13)[0]
    m2 = integrate.quad(lambda d: d * d * pdf(d), lo, hi, epsabs=0, epsrel=1e-13)[0]
    assert mass == pytest.approx(1.0, rel=1e-9)
    assert m2 == pytest.approx(D**2, rel=1e-9)
    # and the draws' quantiles are the distribution's: u -> d -> cdf(d) = u
    u = np.linspace(0.001, 0.999, 101)
    dist_cdf = CASES[case][1][1]
    assert np.allclose(dist_cdf(dist.quantile(u, D)), u, atol=1e-9)


def test_the_test_fails_against_another_distribution():
    d = SizeDistribution("power_law", ratio=5, alpha=2.5).draw(N, D, np.random.default_rng(7))
    assert stats.kstest(d, power_law(2.0, 5)[1]).pvalue < 1e-6
    assert stats.kstest(d, lognormal(0.5, 5)[1]).pvalue < 1e-6


def test_eq9_is_drawn_bit_for_bit_as_before():
    """The default's draw is eq. (9) of the same generator's numbers, and a default sample's
    radii are those draws (sorted, halved)."""
    rng_a, rng_b = np.random.default_rng([3, 50]), np.random.default_rng([3, 50])
    d = SizeDistribution().draw(50, D, rng_a)
    assert d.tobytes() == (D * np.sqrt(1.5 - rng_b.random(50))).tobytes()
    state = samples.fill(samples.Preparation(n_disks=50), 3)
    expected = 0.5 * np.sort(D * np.sqrt(1.5 - np.random.default_rng([3, 50]).random(50)))
    assert np.sort(state.radius).tobytes() == expected.tobytes()


def test_a_preparation_records_its_distribution_and_the_default_records_none():
    default = samples.Preparation(n_disks=40)
    assert not any(k.startswith("size_") for k in samples.stage_parameters(default, "fill"))
    assert not any(k.startswith("size_") for k in samples.source_keys("relax", default))
    prep = samples.Preparation(n_disks=40, size_distribution="power_law", size_ratio=4,
                               size_alpha=2.0)
    fill = samples.prepare_stage("fill", prep, None, 1)
    assert fill.attrs["prep_size_distribution"] == "power_law"
    assert fill.attrs["prep_size_ratio"] == 4 and fill.attrs["prep_size_alpha"] == 2.0
    assert "prep_size_sigma" not in fill.attrs
    r = fill.state.radius
    assert r.max() / r.min() <= 4 and r.max() / r.min() > 2
    with pytest.raises(ValueError, match="size_distribution = 'power_law' in the sample"):
        samples.check_source(fill, default, None, 1, "fill")
    default_fill = samples.prepare_stage("fill", default, None, 1)
    with pytest.raises(ValueError, match="size_distribution = 'eq9' in the sample"):
        samples.check_source(default_fill, prep, None, 1, "fill")
    other = samples.Preparation(n_disks=40, size_distribution="power_law", size_ratio=4,
                                size_alpha=3.0)
    with pytest.raises(ValueError, match="size_alpha = 2 in the sample, 3 requested"):
        samples.check_source(fill, other, None, 1, "fill")


@pytest.mark.parametrize("fields, words", [
    (dict(size_distribution="power_law", size_ratio=MAX_RATIO * 1.01), "size_ratio"),
    (dict(size_distribution="lognormal", size_ratio=1.0), "size_ratio"),
    (dict(size_distribution="lognormal", size_sigma=0.0), "size_sigma"),
    (dict(size_distribution="power_law", size_alpha=math.nan), "size_alpha"),
    (dict(size_distribution="gamma"), "size_distribution"),
])
def test_a_distribution_out_of_bounds_is_refused_naming_the_key(fields, words):
    with pytest.raises(ValueError) as e:
        samples.Preparation(**fields).validate()
    assert f"preparation.{words}" in str(e.value) and "\n" not in str(e.value)
