"""Analysis of the yield curves (floedem.analysis) on synthetic data with known answers."""

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from floedem import analysis as an

PSTAR = 0.00625
E_C = 0.02


def rotation(deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def role_tensor(sigma_c, sigma_v, orientation, angle=0.0):
    """A symmetric tensor with principal stress sigma_c on the e_c axis (x or y), rotated
    by ``angle`` degrees."""
    d = np.diag([sigma_c, sigma_v] if orientation == "x" else [sigma_v, sigma_c])
    R = rotation(angle)
    return R @ d @ R.T


def make_experiment(sigma_c, sigma_v, *, ratio=-1.0, orientation="x", seed=0, mu=0.5,
                    kv=100.0, set_name="friction", size="normal", n_intervals=5,
                    interval=0.02, angle=0.0, tangential_fraction=0.2, transient=0.5,
                    drift=None, spin=1e-4):
    """One experiment dataset in the runner's layout. Intervals after the first have
    principal stresses (sigma_c, sigma_v) (or ``drift(t)`` -> (sigma_c, sigma_v)); the first
    is a start-up transient at ``transient`` times those. The tangential part is not
    symmetric (an antisymmetric part ``spin``), the normal part symmetric."""
    time = interval * np.arange(1, n_intervals + 1)
    total, normal = [], []
    rng = np.random.default_rng(seed + 1000)
    for k, t in enumerate(time):
        c, v = drift(t) if drift is not None else (sigma_c, sigma_v)
        if k == 0 and drift is None:
            c, v = transient * c, transient * v
        s = role_tensor(c, v, orientation, angle)
        w = np.array([[0.0, spin], [-spin, 0.0]])
        total.append(s + w)
        noise = rng.normal(0, 1e-4, (2, 2))
        normal.append((1 - tangential_fraction) * s + 0.5 * (noise + noise.T))
    total, normal = np.array(total), np.array(normal)
    tang = total - normal
    dims = ("interval", "i", "j")
    n = n_intervals
    ds = xr.Dataset(
        {
            "time": ("interval", time, {"units": "s"}),
            "stress": (dims, total, {"units": "N m-1"}),
            "stress_normal": (dims, normal, {"units": "N m-1"}),
            "stress_tangential": (dims, tang, {"units": "N m-1"}),
            "contacts": ("interval", np.full(n, 2000.0)),
            "coordination": ("interval", np.linspace(4.0, 3.8, n)),
            "failing_fraction": ("interval", np.linspace(0.1, 0.3, n) * (kv / 100.0) ** 0.3),
            "chatter": ("interval", np.zeros(n)),
            "chatter_fraction": ("interval", np.zeros(n)),
            "kinetic_energy": ("interval", np.full(n, 1e-9)),
            "area_fraction": ("interval", np.full(n, 0.85)),
            "cell": (("interval", "axis"), np.full((n, 2), 1.5)),
        },
        coords={"i": ["x", "y"], "j": ["x", "y"], "axis": ["x", "y"]},
    )
    ds.attrs.update({
        "set": set_name, "mu": mu, "kv": kv, "ks": 2.5e5, "pstar": PSTAR, "e_c": E_C,
        "e_v": ratio * E_C, "ratio": ratio, "orientation": orientation, "seed": seed,
        "n_disks": 1000 if size == "normal" else 2000, "size": size, "mean_diameter": 0.05,
        "duration": float(time[-1]), "interval": interval, "dt": 1e-5, "steps": 1000,
        "safety_factor": 0.2, "sample_file": f"samples/mu{mu}_s{seed}_{size}.nc",
        "kernel_hash": "deadbeef", "wall_time_s": 1.0,
    })
    return ds


RATIOS = (1.0, 0.5, 0.25, 0.0, -0.5, -1.0)


def ellipse_set(P, e, *, ratios=RATIOS, seeds=(0, 1, 2), key_value=None, key="mu",
                noise=0.0, set_name="friction", rng=None, size="normal", kv=100.0, mu=0.5,
                seed_offsets=None, **kw):
    """A sweep whose yield points lie on a Hibler ellipse (stresses in N m-1 = P x P*), both
    orientations, several seeds, with optional noise per run."""
    rng = rng or np.random.default_rng(0)
    out = []
    for r in ratios:
        c, v = an.hibler_ellipse_point(P, e, r)
        for s in seeds:
            off = 0.0 if seed_offsets is None else seed_offsets[s]
            for o in ("x", "y"):
                dc, dv = (rng.normal(0, noise, 2) if noise else (0.0, 0.0))
                out.append(make_experiment((c + off + dc) * PSTAR, (v + off + dv) * PSTAR,
                                           ratio=r, orientation=o, seed=s, mu=mu, kv=kv,
                                           set_name=set_name, size=size, **kw))
    return out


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


# --------------------------------------------------------------------------------------
# assembly
# --------------------------------------------------------------------------------------


def test_assembly_puts_stresses_on_their_axes():
    """Orientation x has sigma_c on x, y on y: the assembly must match them by role."""
    exps = []
    truth = {}
    for s, (c, v) in enumerate([(6.0, 2.0), (6.6, 2.4), (5.4, 1.8)]):
        for o, extra in (("x", 0.0), ("y", 0.3)):
            truth[(s, o)] = (c + extra, v - extra)
            exps.append(make_experiment((c + extra) * PSTAR, (v - extra) * PSTAR,
                                        orientation=o, seed=s, angle=3.0 if o == "x" else -2.0))
    yc = an.assemble(exps, "friction", "mu")
    cur = yc.sel(curve="mu=0.5", ratio=-1.0)
    assert int(cur["n_runs"]) == 6
    raw_c = cur["sigma_c_raw"].values / PSTAR
    raw_v = cur["sigma_v_raw"].values / PSTAR
    for k in range(6):
        key = (int(yc["seed"].values[0, k]), str(yc["orientation"].values[0, k]))
        assert (raw_c[k], raw_v[k]) == pytest.approx(truth[key])
    c_all = np.array([truth[k][0] for k in truth])
    v_all = np.array([truth[k][1] for k in truth])
    assert float(cur["sigma_c"]) / PSTAR == pytest.approx(c_all.mean())
    assert float(cur["sigma_v"]) / PSTAR == pytest.approx(v_all.mean())
    assert float(cur["sigma_c_std"]) / PSTAR == pytest.approx(c_all.std(ddof=1))
    assert float(cur["sigma_c_min"]) / PSTAR == pytest.approx(c_all.min())
    assert float(cur["sigma_v_max"]) / PSTAR == pytest.approx(v_all.max())
    assert float(cur["sigma_dev"]) / PSTAR == pytest.approx((c_all - v_all).mean() / 2)
    assert float(cur["K"]) == pytest.approx(0.05 * E_C * 100 / PSTAR)


def test_assembly_layout_units_and_round_trip(tmp_path):
    exps = ellipse_set(10.0, 2.0, seeds=(0, 1), mu=0.1) + ellipse_set(12.0, 1.8, seeds=(0,), mu=1.0,
                                                                      ratios=(1.0, 0.0, -1.0))
    yc = an.assemble(exps, "friction", "mu")
    assert list(yc["curve"].values) == ["mu=0.1", "mu=1"]
    assert list(yc["ratio"].values) == sorted(RATIOS)
    assert yc.sizes["run"] == 4
    assert list(yc["curve_value"].values) == [0.1, 1.0]
    assert yc.attrs["pstar"] == PSTAR and yc.attrs["set"] == "friction"
    assert yc.attrs["curve_key"] == "mu"
    for name, var in yc.variables.items():
        if name not in ("curve",):
            assert "units" in var.attrs, name
        assert "long_name" in var.attrs, name
    # absent runs and ratios are NaN, with no run metadata
    mu1 = yc.sel(curve="mu=1")
    assert int(mu1["n_runs"].sel(ratio=0.5)) == 0
    assert np.isnan(float(mu1["sigma_c"].sel(ratio=0.5)))
    assert list(mu1["seed"].values) == [0, 0, -1, -1]
    assert np.sum(np.isfinite(mu1["sigma_c_raw"].sel(ratio=0.0).values)) == 2
    path = tmp_path / "yield_curves" / "friction.nc"
    path.parent.mkdir()
    yc.to_netcdf(path)
    back = an.load_yield_curve(path)
    names = ["sigma_c", "sigma_v", "n_runs"]
    xr.testing.assert_allclose(back[names], yc[names])
    assert list(back["orientation"].values[0]) == list(yc["orientation"].values[0])


def test_assembly_refuses_mixed_sets():
    exps = ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0), kv=100.0)
    exps += ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0), kv=2000.0)
    with pytest.raises(ValueError, match="several values of kv|two experiments"):
        an.assemble(exps, "friction", "mu")
    with pytest.raises(ValueError, match="curve_key"):
        an.assemble(exps, "friction", "colour")


def test_assembly_by_time_combines_divergence_with_kv2000_sweep():
    drift = lambda c, v: (lambda t: (c * t / 0.03, v * t / 0.03))  # noqa: E731
    common = dict(n_intervals=15, interval=0.002, kv=2000.0, mu=0.5)
    exps = [make_experiment(0, 0, ratio=r, orientation=o, seed=0, set_name="damping",
                            drift=drift(3.0 * (1 + r / 4), 3.0 * (1 + r) / 2), **common)
            for r in (1.0, 0.0, -1.0) for o in ("x", "y")]
    exps += [make_experiment(0, 0, ratio=r, orientation=o, seed=0, set_name="divergence",
                             drift=drift(3.0 * (1 + r / 4), 0.0), **common)
             for r in (-2.0, -5.0) for o in ("x", "y")]
    # another kv of the damping set: left out
    exps += [make_experiment(1.0, 1.0, ratio=1.0, orientation="x", seed=0, set_name="damping",
                             kv=25.0, mu=0.5)]
    yc = an.assemble(exps, "divergence", "time", times=[0.01, 0.02, 0.03])
    assert list(yc["curve"].values) == ["t=0.01", "t=0.02", "t=0.03"]
    assert list(yc["ratio"].values) == [-5.0, -2.0, -1.0, 0.0, 1.0]
    assert np.all(yc["n_runs"].values == 2)
    got = yc["sigma_c"].sel(curve="t=0.02", ratio=-2.0).item()
    assert got == pytest.approx(3.0 * 0.5 * (2 / 3))
    with pytest.raises(ValueError, match="t = "):
        an.assemble(exps, "divergence", "time", times=[0.5])
    with pytest.raises(ValueError, match="times"):
        an.assemble(exps, "divergence", "time")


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


def test_divergence_intercepts_table(tmp_path):
    drift = lambda c, v: (lambda t: (c * t / 0.03, v * t / 0.03))  # noqa: E731
    exps = [make_experiment(0, 0, ratio=r, orientation=o, seed=0, set_name="divergence",
                            n_intervals=15, interval=0.002, kv=2000.0,
                            drift=drift((10 + r) * PSTAR, (8 + 4 * r) * PSTAR))
            for r in (1.0, 0.0, -1.0, -2.0, -5.0) for o in ("x", "y")]
    yc = an.assemble(exps, "divergence", "time", times=[0.012, 0.03])
    df = an.divergence_intercepts(yc)
    assert list(df["curve"]) == ["t=0.012", "t=0.03"]
    # sigma_v = 0 at ratio -2, where sigma_c = 8 (times t/0.03)
    assert list(df["sigma_c_at_sigma_v_zero"]) == pytest.approx([3.2, 8.0])
    assert list(df["ratio_at_sigma_v_zero"]) == pytest.approx([-2.0, -2.0])
    path = an.write_divergence_intercepts(yc, tmp_path / "divergence.csv")
    assert pd.read_csv(path).shape[0] == 2


# --------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------


def friction_yc():
    exps = []
    for mu, (P, e) in {0.1: (6.0, 2.2), 0.5: (10.0, 2.0), 1.0: (12.0, 1.8)}.items():
        exps += ellipse_set(P, e, mu=mu, noise=0.1, rng=np.random.default_rng(int(mu * 10)))
    return an.assemble(exps, "friction", "mu")


def test_table1_columns_and_values(tmp_path):
    yc = friction_yc()
    path = an.write_table1(yc, tmp_path / "tables" / "table1.csv")
    df = pd.read_csv(path)
    assert tuple(df.columns) == an.TABLE1_COLUMNS == (
        "mu", "sigma1_dev_normal", "sigma1_dev_tangential", "sigma1_dev_total",
        "sigma1_dev_total_std", "n_runs", "flagged")
    assert list(df["mu"]) == [0.1, 0.5, 1.0]
    assert list(df["n_runs"]) == [6, 6, 6]
    assert np.allclose(df["sigma1_dev_normal"] + df["sigma1_dev_tangential"],
                       df["sigma1_dev_total"], atol=1e-5)
    # pure shear on the ellipse: (sigma_c - sigma_v)/2 = P / (2 e)
    assert df["sigma1_dev_total"].iloc[1] == pytest.approx(10.0 / 4.0, abs=0.15)
    with pytest.raises(ValueError):
        an.table1(yc, kv=25.0)


def test_yield_fits_columns(tmp_path):
    yc = friction_yc()
    damping = an.assemble(ellipse_set(10.0, 2.0, kv=25.0, set_name="damping", seeds=(0,))
                          + ellipse_set(9.0, 1.5, kv=2000.0, set_name="damping", seeds=(0,)),
                          "damping", "kv")
    path = an.write_yield_fits([yc, damping], tmp_path / "yield_fits.csv", n_boot=10)
    df = pd.read_csv(path)
    assert tuple(df.columns) == an.YIELD_FITS_COLUMNS == (
        "set", "curve", "ellipse_P", "ellipse_aspect_ratio", "ellipse_aspect_ratio_std",
        "fit_rms", "teardrop_rms", "lens_rms", "max_normality_deviation_deg",
        "mean_normality_deviation_deg", "n_points", "fit_n_params", "teardrop_n_params",
        "lens_n_params", "teardrop_fit_P", "teardrop_fit_rms", "teardrop_fit_n_params",
        "lens_fit_P", "lens_fit_rms", "lens_fit_n_params", "ellipse_aic", "teardrop_fit_aic",
        "lens_fit_aic", "flagged")
    assert list(df["curve"]) == ["mu=0.1", "mu=0.5", "mu=1", "kv=25", "kv=2000"]
    assert list(df["set"]) == ["friction"] * 3 + ["damping"] * 2
    assert df["ellipse_aspect_ratio"].iloc[4] == pytest.approx(1.5, rel=1e-6)
    assert df["ellipse_P"].iloc[3] == pytest.approx(10.0, rel=1e-6)
    assert df["fit_rms"].iloc[3] < 1e-6 < df["teardrop_rms"].iloc[3]
    assert (df["max_normality_deviation_deg"] >= df["mean_normality_deviation_deg"]).all()
    assert list(df["n_points"]) == [6] * 5
    assert (df["fit_n_params"] == 2).all() and (df["teardrop_fit_n_params"] == 1).all()
    assert (df["teardrop_n_params"] == 0).all() and (df["lens_n_params"] == 0).all()
    # a fitted size can only do better than the isotropic point's
    assert (df["teardrop_fit_rms"] <= df["teardrop_rms"] + 1e-9).all()
    assert (df["lens_fit_rms"] <= df["lens_rms"] + 1e-9).all()
    # points on an ellipse: the ellipse wins on equal terms
    assert (df["ellipse_aic"].iloc[3:] < df[["teardrop_fit_aic", "lens_fit_aic"]].iloc[3:].min(axis=1)).all()


def test_size_check_table(tmp_path):
    offsets = {0: -0.3, 1: 0.0, 2: 0.4}
    normal = ellipse_set(10.0, 2.0, seeds=(0, 1, 2), seed_offsets=offsets, set_name="friction",
                         ratios=(1.0, 0.0, -1.0))
    doubled = []
    for r, shift in zip((1.0, 0.0, -1.0), (0.1, 0.35, 0.8)):
        doubled += ellipse_set(10.0 + shift * 2, 2.0, seeds=(0, 1, 2), set_name="size_check",
                               size="doubled", ratios=(r,))
    # the doubled points move off the ellipse as P grows: compare with the real values
    yc = an.assemble(normal + doubled, "size_check", "size")
    assert list(yc["curve"].values) == ["size=normal", "size=doubled"]
    path = an.write_size_check(yc, tmp_path / "size_check.csv")
    df = pd.read_csv(path)
    assert tuple(df.columns) == an.SIZE_CHECK_COLUMNS
    assert list(df["ratio"]) == [-1.0, 0.0, 1.0]
    assert list(df["n_normal_samples"]) == [3, 3, 3]
    c_dbl = yc["sigma_c"].sel(curve="size=doubled").values / PSTAR
    c_nrm = an.hibler_ellipse_point(10.0, 2.0, np.array([-1.0, 0.0, 1.0]))[0]
    assert np.allclose(df["sigma_c_doubled"], c_dbl, atol=1e-5)
    assert np.allclose(df["sigma_c_normal_min"], c_nrm - 0.3, atol=1e-5)
    assert np.allclose(df["sigma_c_normal_max"], c_nrm + 0.4, atol=1e-5)
    expect = (c_dbl >= c_nrm - 0.3) & (c_dbl <= c_nrm + 0.4)
    assert list(df["sigma_c_within_spread"]) == list(expect)
    assert "of 3 ratios" in an.size_check_verdict(df)
    # the file round trip keeps the string curve values
    yc.to_netcdf(tmp_path / "size_check.nc")
    back = an.load_yield_curve(tmp_path / "size_check.nc")
    assert list(back["curve_value"].values) == ["normal", "doubled"]
    assert an.size_check(back).equals(an.size_check(yc))


def test_size_assembly_keeps_only_matching_normal_runs():
    normal = ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0))
    other = ellipse_set(6.0, 2.0, seeds=(0,), ratios=(1.0, -1.0), mu=0.1)
    doubled = ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0), set_name="size_check",
                          size="doubled")
    yc = an.assemble(normal + other + doubled, "size_check", "size")
    assert list(yc["n_runs"].values.ravel()) == [2, 2, 2, 2]
    assert list(yc["mu"].values) == [0.5, 0.5]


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
