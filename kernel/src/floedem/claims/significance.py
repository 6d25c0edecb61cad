"""The test behind each verdict (docs/claims.md, "The verdict"): which test a row of the
claims table takes (:class:`Test`), its statistic and p values, and the verdict at a stated
confidence (:func:`decide`).

Every p value is one-sided in the claimed direction: the probability, were the effect zero
(for a ``within`` claim: were the value on the tolerance's edge), of an effect at least as
large as the one measured. ``p_opposite`` is the same in the opposite direction. A claim
**holds** where ``p`` is below 1 - confidence, **fails** where ``p_opposite`` is, and is
**not resolved** otherwise.

- The t tests (paired, one-sample, jackknife, Welch): t = effect / standard error, with
  n_samples - 1 degrees of freedom (the sample, its orientations averaged, is the
  replicate) or Welch's; for a ``within`` claim t = (tolerance - |value - reference|) / se,
  the smaller of the two one-sided t of the two one-sided tests (TOST), so ``p`` is the TOST
  p value.
- The sign-flip permutation test, for a per-sample statistic that is a maximum over ratios
  (not near Gaussian): the mean of the per-sample values against all 2^n sign patterns,
  exact (the smallest p is 2^-n: 1/8 with three samples).
- The label permutation test, for a share of points inside the range of other samples (the
  points of a sample are not independent draws, and the samples share the range, so no
  binomial is exact): the statistic over every split of the pooled samples into groups of
  the sizes measured.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy import stats

PAIRED_T = "paired t"
ONE_SAMPLE_T = "one-sample t"
JACKKNIFE_T = "jackknife t"
WELCH_T = "Welch t"
SIGN_FLIP = "sign-flip permutation over samples"
LABEL_PERMUTATION = "label permutation over samples"
T_TESTS = (PAIRED_T, ONE_SAMPLE_T, JACKKNIFE_T, WELCH_T)
TESTS = (*T_TESTS, SIGN_FLIP, LABEL_PERMUTATION)

DEFAULT_CONFIDENCE = 0.95

# above this many sign patterns or splits a permutation test draws this many at random
EXACT_LIMIT = 2 ** 16
DRAWS = 20000


@dataclass(frozen=True)
class Test:
    """A row's test: its name (one of :data:`TESTS`); for a t test its degrees of freedom;
    for a permutation test its p values (one-sided, in and against the claimed direction)
    and the number of permutations behind them."""

    name: str
    df: float = math.nan
    p: float = math.nan
    p_opposite: float = math.nan
    permutations: int = 0

    def __post_init__(self):
        if self.name not in TESTS:
            raise ValueError(f"test must be one of {TESTS}, got {self.name!r}")

    @property
    def uses_t(self) -> bool:
        return self.name in T_TESTS

    def label(self, direction: str) -> str:
        """The ``test`` column: the test, its degrees of freedom or permutations, and
        ``one-sided`` or, for a ``within`` claim, ``TOST``."""
        size = (f" ({self.df:.3g} df)" if self.uses_t
                else f" ({self.permutations} permutations)")
        return f"{self.name}{size}, " + ("TOST" if direction == "within" else "one-sided")


def t_statistic(effect: float, se: float) -> float:
    """effect / se; infinite for a non-zero effect without spread, NaN where undefined."""
    if not (math.isfinite(effect) and math.isfinite(se)):
        return math.nan
    if se < 0:
        raise ValueError(f"an uncertainty must be >= 0, got {se}")
    if se == 0:
        return math.copysign(math.inf, effect) if effect != 0 else math.nan
    return effect / se


def t_p(t: float, df: float) -> tuple:
    """(p, p_opposite) of a t statistic: P(T >= t) and P(T <= t), T ~ t(df) (infinite df:
    the normal distribution); NaN where t or df (below 1) is undefined."""
    if not df >= 1 or math.isnan(t):
        return math.nan, math.nan
    return float(stats.t.sf(t, df)), float(stats.t.cdf(t, df))


def welch_df(se_a: float, n_a: int, se_b: float, n_b: int) -> float:
    """The Welch-Satterthwaite degrees of freedom of a difference of two means with
    standard errors ``se_a``, ``se_b`` from ``n_a``, ``n_b`` values."""
    if n_a < 2 or n_b < 2 or not (math.isfinite(se_a) and math.isfinite(se_b)):
        return math.nan
    den = se_a ** 4 / (n_a - 1) + se_b ** 4 / (n_b - 1)
    return (se_a ** 2 + se_b ** 2) ** 2 / den if den > 0 else math.nan


def sign_flip(d: Sequence[float]) -> Test:
    """The sign-flip test of per-sample values ``d`` (the effect per sample, claimed
    positive): the share of sign patterns s whose mean(s d) is at least (``p``) or at most
    (``p_opposite``) the measured mean; every pattern up to :data:`EXACT_LIMIT`, else
    :data:`DRAWS` seeded draws. NaN below two values."""
    d = np.asarray(d, float)
    d = d[np.isfinite(d)]
    if d.size < 2:
        return Test(SIGN_FLIP)
    if 2 ** d.size <= EXACT_LIMIT:
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=d.size)))
    else:
        signs = np.random.default_rng(0).choice((1.0, -1.0), size=(DRAWS, d.size))
        signs[0] = 1.0
    means = signs @ d / d.size
    observed = float(d.mean())
    tie = 1e-12 * max(float(np.abs(d).max()), 1e-300)
    return Test(SIGN_FLIP, p=float(np.mean(means >= observed - tie)),
                p_opposite=float(np.mean(means <= observed + tie)), permutations=len(signs))


def label_permutation(statistic: Callable[[np.ndarray, np.ndarray], float], first: np.ndarray,
                      second: np.ndarray) -> Test:
    """The permutation test of ``statistic(first, second)`` (rows the samples of each group,
    claimed large): over every split of the pooled rows into groups of the same sizes (up
    to :data:`EXACT_LIMIT`, else :data:`DRAWS` seeded draws), the share of splits whose
    statistic is at least (``p``) or at most (``p_opposite``) the measured one. NaN where
    a group has fewer than one sample or the statistic is NaN."""
    first, second = np.asarray(first, float), np.asarray(second, float)
    n, m = len(first), len(second)
    if n < 1 or m < 1:
        return Test(LABEL_PERMUTATION)
    pooled = np.concatenate([first, second])
    observed = float(statistic(first, second))
    if not math.isfinite(observed):
        return Test(LABEL_PERMUTATION)
    if math.comb(n + m, m) <= EXACT_LIMIT:
        splits = [list(c) for c in itertools.combinations(range(n + m), m)]
    else:
        rng = np.random.default_rng(0)
        splits = [list(range(n, n + m))] + [list(rng.choice(n + m, m, replace=False))
                                            for _ in range(DRAWS - 1)]
    values = []
    for pick in splits:
        mask = np.zeros(n + m, bool)
        mask[pick] = True
        values.append(float(statistic(pooled[~mask], pooled[mask])))
    values = np.array(values)
    tie = 1e-12 * max(abs(observed), 1e-300)
    return Test(LABEL_PERMUTATION, p=float(np.mean(values >= observed - tie)),
                p_opposite=float(np.mean(values <= observed + tie)), permutations=len(splits))


def decide(p: float, p_opposite: float, confidence: float = DEFAULT_CONFIDENCE) -> str:
    """``holds`` where ``p`` < 1 - ``confidence``, ``fails`` where ``p_opposite`` is,
    ``not resolved`` otherwise (and for a NaN p value)."""
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie between 0 and 1, got {confidence!r}")
    alpha = 1 - confidence
    if math.isfinite(p) and p < alpha:
        return "holds"
    if math.isfinite(p_opposite) and p_opposite < alpha:
        return "fails"
    return "not resolved"
