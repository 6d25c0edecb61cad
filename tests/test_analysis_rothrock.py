"""The Rothrock-type curves and Akaike's criterion (floedem.analysis.rothrock)."""

import math

import numpy as np
import pytest

from floedem import analysis as an
from yield_data import RATIOS


# --------------------------------------------------------------------------------------
# Rothrock-type curves
# --------------------------------------------------------------------------------------


def test_zhang_rothrock_curves():
    P = 4.0
    p = np.linspace(0, P, 9)
    assert np.allclose(an.zr_q(p, P, "teardrop"), p * np.sqrt(1 - p / P))
    assert np.allclose(an.zr_q(p, P, "lens"), p * (1 - p / P))
    e = 2.0
    q = an.zr_q(p, P, "ellipse", e)
    # the Z&R ellipse is Hibler's ellipse: s1, s2 = p +- q lie on it
    assert np.allclose((2 * p - P) ** 2 + e ** 2 * (2 * q) ** 2, P ** 2)
    # points on the lens: zero lens misfit, positive teardrop misfit
    pp = np.array([0.5, 1.0, 2.0, 3.0, 3.9])
    qq = pp * (1 - pp / P)
    assert an.zr_misfit(pp + qq, pp - qq, P, "lens") < 1e-5
    assert an.zr_misfit(pp + qq, pp - qq, P, "teardrop") > 0.1
    # points on the ellipse: the ellipse misfit vanishes
    c, v = an.hibler_ellipse_point(P, e, np.array(RATIOS))
    assert an.zr_misfit(c, v, P, "ellipse", e) < 1e-5
    assert an.isotropic_strength(c, v, np.array(RATIOS)) == pytest.approx(P)


@pytest.mark.parametrize("kind", ["teardrop", "lens"])
def test_rothrock_size_fit_recovers_a_drawn_curve(kind):
    """Points drawn exactly from a teardrop or lens of size P = 12.3, on both branches: the
    fitted size is P, from below or above, and the other shape fits worse."""
    P = 12.3
    p = np.array([0.6, 2.0, 4.5, 6.0, 8.0, 10.0, 11.6, 12.2])
    q = p * np.sqrt(1 - p / P) if kind == "teardrop" else p * (1 - p / P)
    sign = np.where(np.arange(p.size) % 2 == 0, 1.0, -1.0)
    s_c, s_v = p + sign * q, p - sign * q
    for P0 in (None, 2 * P, 0.5 * P):
        f = an.fit_zr_size(s_c, s_v, kind, P0=P0)
        assert f.converged and f.n_params == 1 and f.n_points == p.size
        assert f.P == pytest.approx(P, rel=1e-5)
        assert f.rms < 1e-5 * P
    other = an.fit_zr_size(s_c, s_v, "lens" if kind == "teardrop" else "teardrop")
    assert other.rms > 0.05
    # inside the curve the distance is negative, outside positive
    d = an.zr_signed_distance([6.0, 6.0], [6.0 - 0.0, 6.0 - 8.0], P, kind)
    assert d[0] < 0 < d[1]
    with pytest.raises(ValueError, match="ellipse"):
        an.fit_zr_size(s_c, s_v, "ellipse")


def test_aic_weighs_misfit_against_parameters():
    # n ln(rms^2) + 2 (k + 1): halving the rms on 6 points is worth 6 ln 4 = 8.3 > 2 per parameter
    assert an.aic(0.2, 6, 2) - an.aic(0.4, 6, 1) == pytest.approx(6 * math.log(0.25) + 2)
    assert math.isfinite(an.aic(0.0, 6, 2))
    assert math.isnan(an.aic(0.1, 0, 1))
