"""Where a divergent curve ends (floedem.analysis.intercepts)."""

import math

import numpy as np
import pytest

from floedem import analysis as an


# --------------------------------------------------------------------------------------
# divergence
# --------------------------------------------------------------------------------------


def test_axis_intercepts():
    r = np.array([1.0, 0.0, -1.0, -2.0, -5.0])
    c = np.array([10.0, 9.0, 7.0, 5.0, 3.0])
    v = np.array([10.0, 6.0, 2.0, -2.0, -3.0])
    x = an.axis_intercepts(c, v, r)
    assert x["sigma_c_at_sigma_v_zero"] == pytest.approx(6.0)
    assert x["ratio_at_sigma_v_zero"] == pytest.approx(-1.5)
    assert math.isnan(x["sigma_v_at_sigma_c_zero"])
    assert not x["meets_origin"] and "meets the axes at 6 " in x["verdict"]
    # towards the origin
    x = an.axis_intercepts([10.0, 5.0, 2.0, 0.2], [10.0, 3.0, 1.0, 0.1], [1.0, -1.0, -2.0, -5.0])
    assert x["meets_origin"] and x["verdict"] == "ends at the origin"
    # stops short: extrapolated crossing of the last segment
    x = an.axis_intercepts([10.0, 8.0, 6.0], [10.0, 4.0, 2.0], [1.0, -1.0, -2.0])
    assert math.isnan(x["sigma_c_at_sigma_v_zero"])
    assert x["extrapolated_sigma_c_at_sigma_v_zero"] == pytest.approx(4.0)
    assert "before the axes" in x["verdict"]


def test_axis_crossing_far_out_is_not_the_origin_even_if_the_curve_comes_back():
    """sigma_v changes sign between ratios -1 and -2, at sigma_c = 7 + (2/4)(5 - 7) = 6, far
    from the origin (tolerance 0.05 x 10); the last point lies at the origin."""
    r = [1.0, 0.0, -1.0, -2.0, -5.0]
    x = an.axis_intercepts([10.0, 9.0, 7.0, 5.0, 0.1], [10.0, 6.0, 2.0, -2.0, 0.05], r)
    assert x["end_distance_to_origin"] < 0.5
    assert x["sigma_c_at_sigma_v_zero"] == pytest.approx(6.0)
    assert x["crosses_axes"] and not x["meets_origin"]
    assert x["verdict"].startswith("meets the axes at 6 ")
    # a crossing within the tolerance of the origin is the origin
    x = an.axis_intercepts([10.0, 9.0, 7.0, 0.3, 0.1], [10.0, 6.0, 2.0, 0.1, -0.01], r)
    assert not x["crosses_axes"] and x["meets_origin"]


def test_uniaxial_arching_end_against_both_stresses_to_zero():
    """A uniaxial (arching) state: sigma_v / sigma_c -> 0 with sigma_c finite ends on the
    sigma_c axis, not at the origin; both stresses -> 0 is the origin."""
    r = [1.0, 0.0, -1.0, -2.0, -5.0]
    v = [10.0, 6.0, 2.0, 0.5, 0.01]
    arch = an.axis_intercepts([10.0, 9.0, 7.0, 6.0, 5.5], v, r)
    assert not arch["meets_origin"] and not arch["crosses_axes"]
    assert arch["end_stress_ratio"] == pytest.approx(0.01 / 5.5)
    assert arch["end_distance_to_origin"] == pytest.approx(math.hypot(5.5, 0.01))
    assert arch["verdict"].startswith("ends on the sigma_c axis at 5.5 (uniaxial")
    # continuing the last segment meets the axis far out, near 5.49
    assert arch["extrapolated_sigma_c_at_sigma_v_zero"] == pytest.approx(
        5.5 + (0.01 / 0.49) * (5.5 - 6.0))
    origin = an.axis_intercepts([10.0, 9.0, 7.0, 2.0, 0.02], v, r)
    assert origin["meets_origin"] and origin["verdict"] == "ends at the origin"
    assert origin["end_stress_ratio"] == pytest.approx(0.5)
