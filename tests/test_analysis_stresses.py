"""Principal stresses by role and the yield-curve point of one experiment
(floedem.analysis.stresses, .points) on synthetic data with known answers."""

import numpy as np
import pytest

from floedem import analysis as an
from yield_data import PSTAR, ellipse_set, make_experiment, role_tensor


# --------------------------------------------------------------------------------------
# principal stresses
# --------------------------------------------------------------------------------------


def test_principal_stresses_of_known_tensors():
    s1, s2, th = an.principal_stresses(np.diag([3.0, 1.0]))
    assert (s1, s2, th) == (3.0, 1.0, 0.0)
    s1, s2, th = an.principal_stresses(np.array([[2.0, 1.0], [1.0, 2.0]]))
    assert np.allclose([s1, s2, th], [3.0, 1.0, 45.0])
    # asymmetric: only the symmetric part counts
    s1, s2, th = an.principal_stresses(np.array([[2.0, 1.5], [0.5, 2.0]]))
    assert np.allclose([s1, s2, th], [3.0, 1.0, 45.0])
    # a rotated tensor, stacked
    t = np.stack([role_tensor(5.0, 2.0, "x", a) for a in (-30.0, 10.0, 80.0)])
    s1, s2, th = an.principal_stresses(t)
    assert np.allclose(s1, 5.0) and np.allclose(s2, 2.0)
    assert np.allclose(th, [-30.0, 10.0, 80.0])


@pytest.mark.parametrize("orientation", ["x", "y"])
@pytest.mark.parametrize("angle", [0.0, 7.0, -12.0])
@pytest.mark.parametrize("c,v", [(6.0, 2.0), (2.0, 6.0), (3.0, -1.0)])
def test_roles_follow_orientation(orientation, angle, c, v):
    r = an.role_stresses(role_tensor(c, v, orientation, angle), orientation)
    assert r["sigma_c"] == pytest.approx(c)
    assert r["sigma_v"] == pytest.approx(v)
    assert r["sigma_dev"] == pytest.approx((c - v) / 2)
    assert r["angle"] == pytest.approx(angle)


def test_parts_sum_to_total():
    rng = np.random.default_rng(3)
    total = rng.normal(size=(20, 2, 2))        # not symmetric
    normal = rng.normal(size=(20, 2, 2))
    normal = 0.5 * (normal + np.swapaxes(normal, 1, 2))
    tang = total - normal
    for o in ("x", "y"):
        r = an.role_stresses(total, o, normal, tang)
        for what in ("sigma_c", "sigma_v", "sigma_dev"):
            assert np.allclose(r[f"{what}_normal"] + r[f"{what}_tangential"], r[what])


def test_principal_angle_within_45():
    t = np.stack([role_tensor(4.0, 1.0, "x", a) for a in np.linspace(-44, 44, 9)])
    _, _, angle = an.principal_axes(t)
    assert np.allclose(angle, np.linspace(-44, 44, 9))
    # the major stress near y: the angle is still measured from the x/y axes
    sx, sy, angle = an.principal_axes(role_tensor(1.0, 4.0, "x", 20.0))
    assert (sx, sy) == pytest.approx((1.0, 4.0)) and angle == pytest.approx(20.0)


# --------------------------------------------------------------------------------------
# the point of one experiment
# --------------------------------------------------------------------------------------


def test_yield_point_skips_first_interval_and_reports_last():
    ds = make_experiment(6 * PSTAR, 2 * PSTAR, transient=0.1)
    p = an.yield_point(ds)
    assert p["sigma_c"] == pytest.approx(6 * PSTAR)
    assert p["sigma_v"] == pytest.approx(2 * PSTAR)
    assert p["n_intervals"] == 4 and p["t_start"] == pytest.approx(0.02)
    assert p["sigma_c_last"] == pytest.approx(6 * PSTAR)
    assert p["failing_fraction"] == pytest.approx(ds["failing_fraction"].values[1:].mean())
    assert p["sigma_dev_normal"] + p["sigma_dev_tangential"] == pytest.approx(p["sigma_dev"])
    assert p["sigma_dev_normal"] == pytest.approx(0.8 * 2 * PSTAR, rel=0.05)


def test_yield_point_at_time():
    ds = make_experiment(0, 0, n_intervals=15, interval=0.002,
                         drift=lambda t: (100 * t, 50 * t))
    p = an.yield_point(ds, at_time=0.01)
    assert p["sigma_c"] == pytest.approx(1.0) and p["sigma_v"] == pytest.approx(0.5)
    assert p["n_intervals"] == 1
    assert p["sigma_c_last"] == pytest.approx(3.0)
    with pytest.raises(an.NoIntervalError):
        an.yield_point(ds, at_time=0.011)
    with pytest.raises(an.NoIntervalError):
        an.yield_point(ds, at_time=0.05)


def test_point_vs_last_and_experiment_principal(tmp_path):
    exps = ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0), transient=0.5)
    ds = exps[0]
    per = an.experiment_principal(ds)
    assert per.sizes["interval"] == 5 and per["sigma_c"].attrs["units"] == "N m-1"
    assert float(per["sigma_c"][0]) == pytest.approx(0.5 * float(per["sigma_c"][1]))
    yc = an.assemble(exps, "friction", "mu")
    df = an.point_vs_last(yc)
    assert np.allclose(df["sigma_c_minus_last"], 0.0, atol=1e-9)
    an.write_point_vs_last(yc, tmp_path / "p.csv")
    assert (tmp_path / "p.csv").stat().st_size > 0
