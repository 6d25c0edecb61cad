"""The statistics over samples (floedem.analysis.statistics): mean and standard error, paired
and unpaired differences, the jackknife and Richardson extrapolation. The expected values are
worked out by hand or taken from scipy.stats, not from the code under test."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from floedem.analysis import Estimate, jackknife, mean_se, paired, richardson, unpaired


def test_mean_and_standard_error_of_the_finite_values():
    # 1, 2, 4: mean 7/3, sample variance 7/3 (ddof = 1), standard error sqrt(7/3 / 3) = sqrt(7)/3
    m, se, n = mean_se([1.0, 2.0, 4.0, math.nan, math.inf])
    assert (m, n) == (pytest.approx(7 / 3), 3)
    assert se == pytest.approx(math.sqrt(7) / 3)
    assert se == pytest.approx(stats.sem([1.0, 2.0, 4.0]))
    x = np.random.default_rng(1).normal(3.0, 2.0, 17)
    assert mean_se(x) == (pytest.approx(x.mean()), pytest.approx(stats.sem(x)), 17)


def test_mean_se_with_one_value_none_or_nan_kept():
    assert mean_se([3.0]).value == 3.0 and math.isnan(mean_se([3.0]).se)
    e = mean_se([])
    assert math.isnan(e.value) and math.isnan(e.se) and e.n == 0
    kept = mean_se([1.0, math.nan, 4.0], finite_only=False)
    assert math.isnan(kept.value) and math.isnan(kept.se) and kept.n == 3
    assert mean_se(pd.Series([1.0, 2.0, 4.0]), finite_only=False) == mean_se([1.0, 2.0, 4.0])


def test_paired_differences_over_the_seeds_both_have():
    a = pd.Series({1: 10.0, 2: 20.0, 3: 30.0})
    b = pd.Series({1: 11.0, 2: 22.0, 4: 50.0})
    d = paired(a, b)          # seeds 1, 2: differences 1, 2
    assert d == (pytest.approx(1.5), pytest.approx(0.5), 2)
    # arrays pair by position: differences 1, 2, 6, mean 3, variance 7, se sqrt(7/3)
    d = paired(np.array([1.0, 2.0, 3.0]), np.array([2.0, 4.0, 9.0]))
    assert d == (pytest.approx(3.0), pytest.approx(math.sqrt(7 / 3)), 3)
    # the standard error of a paired difference is the one the paired t test divides by
    x, y = np.random.default_rng(2).normal(0.0, 1.0, (2, 9))
    t = stats.ttest_rel(y, x).statistic
    e = paired(x, y)
    assert e.value / e.se == pytest.approx(t)


def test_unpaired_difference_adds_the_standard_errors_in_quadrature():
    e = unpaired(Estimate(1.0, 0.3, 4), Estimate(3.0, 0.4, 5))
    assert e == (pytest.approx(2.0), pytest.approx(0.5), 9)
    assert math.isnan(unpaired(Estimate(1.0, math.nan, 1), Estimate(3.0, 0.4, 5)).se)


def test_jackknife():
    # the jackknife of a mean is the standard error of the mean
    x = {1: 1.0, 2: 2.0, 3: 4.0, 4: 8.0}
    v, se, n = jackknife(lambda s: np.mean([x[k] for k in s]), list(x))
    assert v == pytest.approx(3.75) and n == 4
    assert se == pytest.approx(stats.sem(list(x.values())))
    # the largest value: leave-one-out 8, 8, 8, 4 (mean 7), se sqrt(3/4 (1 + 1 + 1 + 9)) = 3
    v, se, n = jackknife(lambda s: max(x[k] for k in s), list(x))
    assert (v, se, n) == (8.0, pytest.approx(3.0), 4)
    assert math.isnan(jackknife(lambda s: 1.0, [1]).se)
    assert math.isnan(jackknife(lambda s: math.nan if 2 not in s else 1.0, list(x)).se)
    assert jackknife(lambda s: 1.0, []).n == 0


@pytest.mark.parametrize("form", ["successive", "from_nearest"])
@pytest.mark.parametrize("solver", ["bisection", "brentq"])
def test_richardson_recovers_a_known_limit(form, solver):
    # toward infinity: s = 7 - 300 / kv, order 1; the largest kv is 0.03 from the limit
    kv = [1000.0, 2000.0, 1e4]
    r = richardson(kv, [7 - 300 / k for k in kv], (0.01, 10.0), toward="infinity", form=form,
                   solver=solver)
    assert r.limit == pytest.approx(7.0, abs=1e-9) and r.order == pytest.approx(1.0, rel=1e-9)
    assert r.error == pytest.approx(-0.03, rel=1e-6)
    # toward zero: s = 2 + 5 h^2, order 2; the smallest h is 5 * 0.1^2 from the limit
    h = [0.1, 0.2, 0.4]
    r = richardson(h, [2 + 5 * x ** 2 for x in h], (0.25, 4.0), form=form, solver=solver)
    assert r.limit == pytest.approx(2.0, abs=1e-9) and r.order == pytest.approx(2.0, rel=1e-9)
    assert r.error == pytest.approx(0.05, rel=1e-6)


def test_richardson_at_a_known_order_needs_two_points():
    r = richardson([0.1, 0.2], [2.5, 3.0], 1.0)   # s = 2 + 5 h
    assert r == (pytest.approx(2.0), 1.0, pytest.approx(0.5))
    r = richardson([100.0, 400.0], [5.0, 8.0], 1.0, toward="infinity")   # s = 9 - 400 / kv
    assert r.limit == pytest.approx(9.0) and r.error == pytest.approx(-1.0)


@pytest.mark.parametrize("s", [
    [1.0, 2.0, 1.0],        # changes of opposite sign
    [1.0, 1.0, 2.0],        # a zero change
    [1.0, math.nan, 3.0],   # not a number
    [0.0, 1.0, 1.001],      # no order in the range fits
])
def test_richardson_without_an_order_in_range_is_nan(s):
    r = richardson([1.0, 2.0, 3.0], s, (0.25, 4.0))
    assert all(math.isnan(v) for v in r)


def test_richardson_refuses_bad_arguments():
    with pytest.raises(ValueError, match="three points"):
        richardson([1.0, 2.0], [1.0, 2.0], (0.25, 4.0))
    with pytest.raises(ValueError, match="three points"):
        richardson([1.0, 2.0, 3.0], [1.0, 2.0], 1.0)
    with pytest.raises(ValueError, match="toward"):
        richardson([1.0, 2.0, 3.0], [1.0, 2.0, 2.5], (0.25, 4.0), toward="up")
    with pytest.raises(ValueError, match="form"):
        richardson([1.0, 2.0, 3.0], [1.0, 2.0, 2.5], (0.25, 4.0), form="other")
