"""The normal flow rule (floedem.analysis.normality)."""

import numpy as np
import pytest

from floedem import analysis as an
from yield_data import E_C, RATIOS, rotation


# --------------------------------------------------------------------------------------
# the normal flow rule
# --------------------------------------------------------------------------------------


def test_normality_zero_for_normal_strain_rates():
    P, e = 10.0, 2.0
    r = np.linspace(1, -1, 21)
    c, v = an.hibler_ellipse_point(P, e, r)
    e_c, e_v = E_C * np.ones_like(r), E_C * r
    exact = an.normality_angles(c, v, e_c, e_v, r, method="ellipse")
    assert np.allclose(exact, 0.0, atol=1e-9)
    # neighbouring points, second order: small on a dense curve
    neigh = an.normality_angles(c, v, e_c, e_v, r)
    assert np.max(np.abs(neigh)) < 0.5
    assert neigh[0] == pytest.approx(0.0, abs=1e-9)  # the isotropic point, by symmetry
    # on a circle (e = 1) sampled evenly the three-point estimate is exact at interior points
    c1, v1 = an.hibler_ellipse_point(P, 1.0, r)
    assert np.max(np.abs(an.normality_angles(c1, v1, e_c, e_v, r)[:-1])) < 0.1


@pytest.mark.parametrize("method", ["ellipse", "neighbours"])
@pytest.mark.parametrize("deg", [10.0, -25.0, 90.0])
def test_normality_angle_of_rotated_strain_rates(method, deg):
    P, e = 10.0, 2.0
    r = np.linspace(1, -1, 41)
    c, v = an.hibler_ellipse_point(P, e, r)
    vec = np.stack([np.ones_like(r), r], axis=1) @ rotation(deg).T
    ang = an.normality_angles(c, v, vec[:, 0], vec[:, 1], r, method=method,
                              fit=an.fit_hibler_ellipse(c, v))
    tol = 1e-9 if method == "ellipse" else 0.2
    assert np.allclose(ang, deg, atol=tol)


def test_normality_independent_of_point_order():
    r = np.array(RATIOS)
    c, v = an.hibler_ellipse_point(10.0, 2.0, r)
    k = np.array([3, 0, 5, 1, 4, 2])
    a = an.normality_angles(c, v, E_C, E_C * r, r)
    b = an.normality_angles(c[k], v[k], E_C, E_C * r[k], r[k])
    assert np.allclose(a[k], b)
