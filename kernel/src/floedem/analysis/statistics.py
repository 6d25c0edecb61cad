"""Statistics over samples, written once for the claims and the studies: the mean and its
standard error, paired and unpaired differences, the delete-one jackknife, and Richardson
extrapolation through three points.

Each function keeps the floating-point operations, in their order, that the published
tables were made with: a change here changes numbers in ``results/``.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple, Sequence

import numpy as np
import pandas as pd
from scipy.optimize import brentq


class Estimate(NamedTuple):
    """A value, its standard error (NaN where unknown) and the number of values behind it."""

    value: float
    se: float
    n: int


def mean_se(values, finite_only: bool = True) -> Estimate:
    """The mean of ``values`` and its standard error, ``np.std(x, ddof=1) / sqrt(n)`` (the
    sample standard deviation over sqrt(n)), NaN with fewer than two values; ``n`` the number
    of values. With ``finite_only`` NaN and infinite values are left out first; without, they
    are kept (and make the mean or the standard error NaN)."""
    x = np.asarray(values, float).ravel()
    if finite_only:
        x = x[np.isfinite(x)]
    if x.size == 0:
        return Estimate(math.nan, math.nan, 0)
    se = float(np.std(x, ddof=1) / math.sqrt(x.size)) if x.size > 1 else math.nan
    return Estimate(float(np.mean(x)), se, int(x.size))


def paired(a, b, finite_only: bool = True) -> Estimate:
    """The mean change from ``a`` to ``b`` over paired samples: :func:`mean_se` of the
    differences ``b - a``. Two ``pandas.Series`` pair by their index (the seeds both have:
    a seed that one lacks drops out); arrays pair by position."""
    d = b - a
    if isinstance(d, pd.Series):
        d = d.dropna()
    return mean_se(d, finite_only)


def unpaired(a: Estimate, b: Estimate) -> Estimate:
    """The difference ``b - a`` of two independent estimates (two means of different
    samples, e.g. from :func:`mean_se`), their standard errors added in quadrature,
    hypot(se_a, se_b); ``n`` counts the values of both."""
    return Estimate(b.value - a.value, math.hypot(a.se, b.se), a.n + b.n)


def jackknife(stat: Callable[[Sequence], float], samples: Sequence) -> Estimate:
    """``stat`` of all ``samples`` with its delete-one jackknife standard error,
    sqrt((n - 1)/n sum_i (t_i - mean t)^2), t_i the statistic without sample i (for a mean
    this is the standard error of the mean). NaN below two samples or when a leave-one-out
    value is NaN."""
    samples = list(samples)
    value = float(stat(samples)) if samples else math.nan
    n = len(samples)
    if n < 2:
        return Estimate(value, math.nan, n)
    loo = np.array([stat([s for s in samples if s != k]) for k in samples], float)
    if not np.all(np.isfinite(loo)):
        return Estimate(value, math.nan, n)
    se = math.sqrt((n - 1) / n * float(np.sum((loo - loo.mean()) ** 2)))
    return Estimate(value, se, n)


class Richardson(NamedTuple):
    """Three points extrapolated to the limit: ``limit`` s_lim, the ``order`` p and the
    ``error`` of the point nearest the limit, s_n - s_lim (NaN where no order fits)."""

    limit: float
    order: float
    error: float


FORMS = ("successive", "from_nearest")
SOLVERS = ("bisection", "brentq")


def richardson(x, s, orders, toward: str = "zero", form: str = "successive",
               solver: str = "bisection") -> Richardson:
    """Richardson extrapolation of s(x) = s_lim + A t(x) with t = x^p (``toward="zero"``,
    the limit x -> 0) or t = x^-p (``"infinity"``), through the points (x_i, s_i), x
    increasing: the point n nearest the limit (the first toward zero, the last toward
    infinity), its neighbour m and the farthest f.

    ``orders``: the range (lo, hi) searched for p, which needs three points whose two
    changes (s_m - s_n, s_f - s_m) are non-zero and of one sign (else NaN); or p itself,
    a number, with two points or three.

    The equation for p and the error of point n (then s_lim = s_n - error) in one of two
    spellings, the same algebra rounded differently (each caller keeps the one its numbers
    were made with):

    - ``successive``: (t_f - t_m)/(t_m - t_n) = (s_f - s_m)/(s_m - s_n);
      error = ((s_n - s_m)/(t_n - t_m)) t_n;
    - ``from_nearest``: (t_f - t_n)/(t_m - t_n) = (s_f - s_n)/(s_m - s_n);
      error = (s_m - s_n) t_n / (t_m - t_n).

    ``solver``: ``bisection`` (100 halvings of the range; an end where the equation holds
    exactly counts as a sign change) or ``brentq`` (scipy's Brent, xtol = 1e-15; needs a
    strict sign change).
    """
    x, s = np.asarray(x, float), np.asarray(s, float)
    known = np.ndim(orders) == 0
    if x.size != s.size or not (x.size == 3 or (known and x.size == 2)):
        raise ValueError(f"richardson: needs three points (two with a known order), "
                         f"got {x.size} x and {s.size} values")
    if toward not in ("zero", "infinity") or form not in FORMS or solver not in SOLVERS:
        raise ValueError(f"richardson: toward must be 'zero' or 'infinity', form one of "
                         f"{FORMS}, solver one of {SOLVERS}; got {toward!r}, {form!r}, "
                         f"{solver!r}")
    n, m, f = (0, 1, 2) if toward == "zero" else (x.size - 1, x.size - 2, x.size - 3)

    def t(p):  # Python's float power (the C library's pow): NumPy's array power may take a
        # SIMD path on some CPUs that rounds differently, and the results must not depend on it
        e = p if toward == "zero" else -p
        return np.array([xi ** e for xi in x.tolist()])

    if known:
        p = float(orders)
    else:
        p = _order(t, s, (n, m, f), orders, form, solver)
        if not math.isfinite(p):
            return Richardson(math.nan, math.nan, math.nan)
    tp = t(p)
    if form == "successive":
        error = (s[n] - s[m]) / (tp[n] - tp[m]) * tp[n]
    else:
        error = (s[m] - s[n]) * tp[n] / (tp[m] - tp[n])
    return Richardson(float(s[n] - error), p, float(error))


def _order(t, s, nmf, orders, form, solver) -> float:
    """The order p of :func:`richardson` in the range ``orders``, or NaN."""
    n, m, f = nmf
    if not np.all(np.isfinite(s)):
        return math.nan
    d_near, d_far = s[m] - s[n], s[f] - s[m]
    if d_near == 0 or d_far == 0 or d_near * d_far < 0:
        return math.nan
    measured = d_far / d_near if form == "successive" else (s[f] - s[n]) / d_near

    def g(p):  # the model's ratio of the changes minus the measured one
        tp = t(p)
        if form == "successive":
            return (tp[f] - tp[m]) / (tp[m] - tp[n]) - measured
        return (tp[f] - tp[n]) / (tp[m] - tp[n]) - measured

    lo, hi = float(orders[0]), float(orders[1])
    if solver == "brentq":
        return float(brentq(g, lo, hi, xtol=1e-15)) if g(lo) * g(hi) < 0 else math.nan
    if g(lo) * g(hi) > 0:
        return math.nan
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(lo) * g(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)
