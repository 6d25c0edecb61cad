"""Hibler's ellipse and its fit (floedem.analysis.ellipse) on points with known answers."""

import math

import numpy as np
import pytest

from floedem import analysis as an
from yield_data import RATIOS, ellipse_set


# --------------------------------------------------------------------------------------
# Hibler's ellipse
# --------------------------------------------------------------------------------------


def test_ellipse_point_lies_on_ellipse_with_normal_along_strain_rate():
    P, e = 7.0, 1.7
    r = np.linspace(-5, 1, 13)
    c, v = an.hibler_ellipse_point(P, e, r)
    assert np.allclose((c + v - P) ** 2 + e ** 2 * (c - v) ** 2, P ** 2)
    n_c, n_v = an.ellipse_normal(c, v, P, e)
    assert np.allclose(n_v / n_c, r)
    assert np.allclose(an.ellipse_closest(c, v, P, e)[2], 0.0, atol=1e-12)


@pytest.mark.parametrize("e", [0.7, 1.0, 2.0, 3.0])
def test_orthogonal_distance(e):
    """The signed distance equals the distance to a densely drawn ellipse."""
    P = 5.0
    rng = np.random.default_rng(1)
    pts = rng.uniform(-2, 8, size=(200, 2))
    pts = np.vstack([pts, [[2.5, 2.5], [0.0, 0.0], [4.0, 4.0], [1.0, 4.0]]])
    *_, d = an.ellipse_closest(pts[:, 0], pts[:, 1], P, e)
    c1, c2 = an.ellipse_curve(P, e, n=20001)
    dense = an.polyline_distance(pts[:, 0], pts[:, 1], c1, c2)
    # chords of the drawn ellipse lie inside it by at most (arc/20000)^2 / (8 r_min) ~ 1e-6
    assert np.allclose(np.abs(d), dense, atol=1e-5)
    inside = (pts[:, 0] + pts[:, 1] - P) ** 2 + e ** 2 * (pts[:, 0] - pts[:, 1]) ** 2 < P ** 2
    assert np.all((d < 0) == inside)


def test_ellipse_fit_exact_points():
    for P, e in ((10.0, 2.0), (3.0, 1.0), (8.0, 0.8), (5.0, 3.5)):
        c, v = an.hibler_ellipse_point(P, e, np.array(RATIOS))
        fit = an.fit_hibler_ellipse(c, v)
        assert fit.converged
        assert (fit.P, fit.e) == pytest.approx((P, e), rel=1e-8)
        assert fit.rms < 1e-9 * P
        # the mirrored curve gives the same fit
        s1, s2, _ = an.mirrored(c, v, np.array(RATIOS))
        fit2 = an.fit_hibler_ellipse(s1, s2)
        assert (fit2.P, fit2.e) == pytest.approx((P, e), rel=1e-8)


def test_ellipse_fit_is_at_the_least_squares_minimum():
    """Noisy points: no step of P or e by 1e-6 lowers the sum of squared distances, and the
    fit starts from nowhere near the answer (the algebraic start is off)."""
    rng = np.random.default_rng(7)
    r = np.array(RATIOS)
    c, v = an.hibler_ellipse_point(10.0, 2.0, r)
    c, v = c + rng.normal(0, 0.3, r.size), v + rng.normal(0, 0.3, r.size)
    fit = an.fit_hibler_ellipse(c, v)
    assert fit.converged and fit.iterations > 1

    def cost(P, e):
        return float(np.sum(an.ellipse_closest(c, v, P, e)[2] ** 2))

    best = cost(fit.P, fit.e)
    assert best == pytest.approx(float(np.sum(fit.residuals ** 2)), rel=1e-12)
    for dP, de in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1)):
        assert cost(fit.P * (1 + 1e-6 * dP), fit.e * (1 + 1e-6 * de)) >= best


def test_ellipse_fit_recovers_noisy_ellipse():
    """Noise sigma on both stresses of each point is noise sigma on its orthogonal distance,
    so the linearised standard error of e is sigma sqrt((J^T J)^-1)_ee. Every fit must land
    within 4 of those (a Gaussian exceeds 4 sigma with probability 6e-5), and over many seeds
    the scatter of e must match that standard error (within 25%)."""
    P, e, sigma = 10.0, 2.0, 0.05
    r = np.array(RATIOS)
    c, v = an.hibler_ellipse_point(P, e, r)
    se = sigma * np.sqrt(np.diag(an.fit_hibler_ellipse(c, v).cov_unit))
    rng = np.random.default_rng(2024)
    es, Ps, se_fit = [], [], []
    for _ in range(100):
        fit = an.fit_hibler_ellipse(c + rng.normal(0, sigma, c.size),
                                    v + rng.normal(0, sigma, v.size))
        assert abs(fit.e - e) < 4 * se[1]
        assert abs(fit.P - P) < 4 * se[0]
        es.append(fit.e)
        Ps.append(fit.P)
        se_fit.append(fit.e_std)
    assert np.std(es) == pytest.approx(se[1], rel=0.25)
    # the residual-based standard error (4 degrees of freedom each) estimates the same number
    assert np.sqrt(np.mean(np.square(se_fit))) == pytest.approx(se[1], rel=0.25)
    assert np.std(Ps) == pytest.approx(se[0], rel=0.25)
    assert abs(np.mean(es) - e) < 4 * se[1] / math.sqrt(100)


def test_bootstrap_spread_of_aspect_ratio():
    """Per-sample offsets along the curve give a spread of e; zero spread gives zero."""
    exps = ellipse_set(10.0, 2.0, noise=0.3, rng=np.random.default_rng(5))
    yc = an.assemble(exps, "friction", "mu")
    a = an.analyse_curve(yc, "mu=0.5", n_boot=50)
    assert a.fit.e == pytest.approx(2.0, abs=0.3)
    assert 0.0 < a.e_std < 0.5
    clean = an.assemble(ellipse_set(10.0, 2.0), "friction", "mu")
    b = an.analyse_curve(clean, "mu=0.5", n_boot=20)
    assert b.e_std == pytest.approx(0.0, abs=1e-8)
    assert b.fit.rms == pytest.approx(0.0, abs=1e-8)
    one = an.assemble(ellipse_set(10.0, 2.0, seeds=(0,))[::2], "friction", "mu")
    assert math.isnan(an.analyse_curve(one, "mu=0.5", n_boot=20).e_std)


def test_closest_point_newton_on_floats_is_bitwise_numpys():
    """The closest-point Newton iteration runs on Python floats where every value is finite
    (ellipse._newton_root): the same IEEE operations as numpy's scalars, bit for bit, on points
    near the diagonal, far outside, deep inside and at extreme scales."""
    from floedem.analysis import ellipse

    rng = np.random.default_rng(3)
    compared = 0
    for trial in range(300):
        k = int(rng.integers(1, 30))
        z1 = np.abs(rng.normal(0, rng.choice([1e-17, 1.0, 1e3]), k)) + 1e-300
        n0 = np.abs(rng.normal(0, rng.choice([1e-3, 1.0, 1e3]), k)) + 1e-300
        r0 = float(np.exp(rng.normal(0, 2)) + 1.0)
        g = (n0 / r0) ** 2 + z1 ** 2 - 1
        hi = np.where(g < 0, 0.0, np.hypot(n0, z1) - 1.0)
        with np.errstate(all="ignore"):
            ref = ellipse._newton_steps(list(n0), list(z1), np.float64(r0), list(hi),
                                        np.minimum, np.maximum)
        try:
            fast = ellipse._newton_steps(n0.tolist(), z1.tolist(), r0, hi.tolist(), min, max)
        except ZeroDivisionError:  # z1 below the rounding of 1: _newton_root takes numpy's
            continue
        compared += 1
        assert np.array(fast).tobytes() == np.array(ref, dtype=float).tobytes(), trial
    assert compared > 150
