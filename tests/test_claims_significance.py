"""The tests behind the verdicts (floedem.claims.significance, docs/claims.md "The verdict"):
for each kind of test a synthetic case that holds and one that fails, the p values checked
against scipy's own tests on the raw values (or counted by hand for the permutations)."""

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from floedem import claims as cl
from floedem.analysis import mean_se, unpaired
from floedem.claims.significance import ONE_SAMPLE_T, PAIRED_T, WELCH_T


def t_row(values, direction="increase", reference=0.0, tolerance=math.nan, source=cl.PAIRED,
          **kw):
    e = mean_se(values)
    return cl.Row("c", 1, "says", "q", value=e.value, uncertainty=e.se, n=e.n,
                  direction=direction, reference=reference, tolerance=tolerance,
                  uncertainty_from=source, **kw)


@pytest.mark.parametrize("values, expect", [
    ([0.9, 1.0, 1.1], "holds"),          # t = 17.3 at 2 df
    ([-0.9, -1.0, -1.1], "fails"),
    ([0.5, 1.5, 2.5], "not resolved"),   # t = 2.6 < 2.92: beyond two standard errors, not 95%
])
def test_paired_t_one_sided(values, expect):
    r = t_row(values)
    ref = stats.ttest_1samp(values, 0.0, alternative="greater")
    assert r.test_used.name == PAIRED_T and r.test_used.df == 2
    assert r.t == pytest.approx(ref.statistic) and r.p_values()[0] == pytest.approx(ref.pvalue)
    assert r.verdict == expect
    d = r.as_dict()
    assert d["test"] == "paired t (2 df), one-sided" and d["p"] == pytest.approx(ref.pvalue)
    assert d["p_opposite"] == pytest.approx(1 - ref.pvalue) and d["confidence"] == 0.95


def test_one_sample_t_decrease_and_the_confidence():
    values = [-0.5, -1.5, -2.5]                          # t = 2.6 toward the claim
    r = t_row(values, direction="decrease", source=cl.SEEDS)
    assert r.test_used.name == ONE_SAMPLE_T
    ref = stats.ttest_1samp(values, 0.0, alternative="less")
    assert r.p_values()[0] == pytest.approx(ref.pvalue)
    assert r.verdict == "not resolved"
    assert r.at_confidence(0.9).verdict == "holds"      # p = 0.061 < 0.1


@pytest.mark.parametrize("values, expect", [
    ([0.01, 0.012, 0.011], "holds"),     # far inside 0.05
    ([0.09, 0.1, 0.11], "fails"),        # far outside
    ([0.04, 0.05, 0.06], "not resolved"),
])
def test_tost_within_a_tolerance(values, expect):
    r = t_row(values, direction="within", tolerance=0.05, source=cl.SEEDS)
    lower = stats.ttest_1samp(values, -0.05, alternative="greater").pvalue
    upper = stats.ttest_1samp(values, 0.05, alternative="less").pvalue
    assert r.p_values()[0] == pytest.approx(max(lower, upper))
    assert r.verdict == expect and r.as_dict()["test"].endswith("TOST")


def test_jackknife_t_takes_n_minus_one_df():
    r = cl.Row("c", 4, "s", "q", value=3.0, uncertainty=0.5, n=3,
               uncertainty_from=cl.JACKKNIFE)
    assert r.t == 6.0 and r.p_values()[0] == pytest.approx(stats.t.sf(6.0, 2))
    assert r.verdict == "holds"


@pytest.mark.parametrize("shift, expect", [(0.0, "holds"), (0.2, "fails")])
def test_welch_tost_of_two_groups(shift, expect):
    normal = np.array([0.0, 0.01, -0.01, 0.005])
    doubled = np.array([0.002, -0.004, 0.006]) + shift
    a, b = mean_se(normal), mean_se(doubled)
    d = unpaired(a, b)
    r = cl.Row("c", 13, "s", "q", value=d.value, uncertainty=d.se, n=d.n, direction="within",
               tolerance=0.05, uncertainty_from="seeds (two samples)",
               test=cl.Test(WELCH_T, df=cl.welch_df(a.se, a.n, b.se, b.n)))
    ref = stats.ttest_ind(doubled, normal + 0.05, equal_var=False,
                          alternative="less" if shift == 0 else "greater")
    assert r.test_used.df == pytest.approx(ref.df)
    assert r.verdict == expect
    # the binding side's p is scipy's Welch p against the nearer edge
    assert (r.p_values()[0] if shift == 0 else r.p_values()[1]) == pytest.approx(ref.pvalue)


def test_a_row_without_a_t_test_must_name_one():
    r = cl.Row("c", 13, "s", "q", value=0.1, uncertainty=0.1, n=3,
               uncertainty_from="seeds (two samples)")
    with pytest.raises(ValueError, match="no test"):
        r.verdict


def brute_sign_flip(d):
    means = [np.mean(np.array(s) * d) for s in itertools.product((1, -1), repeat=len(d))]
    obs = np.mean(d)
    return np.mean([m >= obs - 1e-15 for m in means]), np.mean([m <= obs + 1e-15 for m in means])


@pytest.mark.parametrize("d, expect", [
    ([0.5, 0.7, 0.4, 0.6, 0.8, 0.5], "holds"),        # p = 1/64
    ([-0.5, -0.7, -0.4, -0.6, -0.8, -0.5], "fails"),
    ([0.5, 0.7, 0.4], "not resolved"),               # the smallest p of three samples: 1/8
    ([0.5, -0.7, 0.4, -0.6, 0.8, 0.1], "not resolved"),
])
def test_sign_flip(d, expect):
    test = cl.sign_flip(d)
    p, q = brute_sign_flip(np.array(d))
    assert (test.p, test.p_opposite) == pytest.approx((p, q))
    assert test.permutations == 2 ** len(d)
    r = cl.Row("c", 3, "s", "q", value=float(np.mean(d)), uncertainty=0.1, n=len(d), test=test)
    assert r.verdict == expect and math.isnan(r.t)
    assert r.as_dict()["test"] == f"{cl.SIGN_FLIP} ({2 ** len(d)} permutations), one-sided"


def test_sign_flip_draws_past_the_exact_limit_and_needs_two_values():
    test = cl.sign_flip(np.full(20, 0.3))
    assert test.permutations == 20000 and test.p == pytest.approx(1 / 20000, abs=2e-4)
    assert math.isnan(cl.sign_flip([1.0]).p)


def share(a, b):
    lo, hi = a.min(axis=0), a.max(axis=0)
    return float(((b >= lo) & (b <= hi)).mean())


@pytest.mark.parametrize("n_normal, n_doubled, offset, expect", [
    (8, 4, 0.0, "holds"),          # doubled samples tight at the centre: inside every range
    (8, 4, 5.0, "fails"),          # doubled samples far outside the normal range
    (3, 3, 0.0, "not resolved"),   # 3 + 3 samples: no split is rare enough
])
def test_label_permutation(n_normal, n_doubled, offset, expect):
    rng = np.random.default_rng(3)
    normal = rng.normal(0, 1, (n_normal, 12))
    doubled = rng.normal(offset, 0.01, (n_doubled, 12))
    test = cl.label_permutation(share, normal, doubled)
    pooled = np.vstack([normal, doubled])
    values = []
    for pick in itertools.combinations(range(len(pooled)), n_doubled):
        mask = np.zeros(len(pooled), bool)
        mask[list(pick)] = True
        values.append(share(pooled[~mask], pooled[mask]))
    obs = share(normal, doubled)
    assert test.permutations == math.comb(len(pooled), n_doubled)
    assert test.p == pytest.approx(np.mean(np.array(values) >= obs - 1e-12))
    assert test.p_opposite == pytest.approx(np.mean(np.array(values) <= obs + 1e-12))
    r = cl.Row("c", 13, "s", "q", value=obs, uncertainty=0.1, n=n_doubled, test=test)
    assert r.verdict == expect


def test_decide_and_the_settings():
    assert cl.decide(0.01, 0.99) == "holds" and cl.decide(0.99, 0.01) == "fails"
    assert cl.decide(math.nan, math.nan) == "not resolved"
    assert cl.decide(0.04, 0.96, confidence=0.99) == "not resolved"
    with pytest.raises(ValueError, match="confidence"):
        cl.decide(0.1, 0.9, confidence=1.0)
    s = cl.Settings.from_config({"confidence": 0.9, "stress_floor": 1e-2, "size": 0.1})
    assert (s.confidence, s.stress_floor, s.tolerances.size) == (0.9, 1e-2, 0.1)
    with pytest.raises(ValueError, match="confidence"):
        cl.Settings(confidence=1.5)
    with pytest.raises(ValueError, match="stress_floor"):
        cl.Settings(stress_floor=0.0)
