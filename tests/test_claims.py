"""The claims table (floedem.claims): for every claim a synthetic case where it holds and one
where it fails (and not resolved where natural), built from known differences; the expected
values come from the generating numbers, not from the code under test."""

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from floedem import analysis as an
from floedem import claims as cl
from yield_data import make_experiment

PSTAR = 0.00625
E_C = 0.02
SEEDS = (1, 2, 3)
# per-seed scale of a sample (a denser sample is stronger everywhere) and a small per-seed
# jitter of an effect, so that a paired effect is far tighter than the spread of the means
SCALE = {1: 0.9, 2: 1.0, 3: 1.12, 4: 0.95, 5: 1.05, 6: 1.08}
JITTER = {1: -0.02, 2: 0.03, 3: -0.01, 4: 0.01, 5: -0.03, 6: 0.02}
# six samples: a sign-flip test (a maximum over ratios) can resolve (p down to 1/64; 1/8 at three)
SIX = (1, 2, 3, 4, 5, 6)


def yield_curves(set_name, key, curves, ratios, seeds=SEEDS, orientations=("x", "y"),
                 kv=100.0, mu=0.5, mean_diameter=0.05):
    """A yield-curve dataset in the layout of analysis.assemble: ``curves`` maps a curve value
    to f(seed, orientation, ratio) -> {name: value} (stresses in P*/m^2, stored in N m-1);
    means over runs, ``<name>_raw`` (curve, ratio, run), seed and orientation (curve, run),
    rates, K, mu and kv per curve."""
    runs = [(s, o) for s in seeds for o in orientations]
    values = list(curves)
    shape = (len(values), len(ratios), len(runs))
    raw = {}
    for c, v in enumerate(values):
        for r, ratio in enumerate(ratios):
            for k, (s, o) in enumerate(runs):
                for name, x in curves[v](s, o, ratio).items():
                    a = raw.setdefault(name, np.full(shape, np.nan))
                    a[c, r, k] = x * (PSTAR if name.startswith("sigma") else 1.0)
    ds = xr.Dataset(coords={
        "curve": ("curve", [an.curve_label(key, v) for v in values]),
        "ratio": ("ratio", np.array(ratios, float)),
        "run": ("run", np.arange(len(runs))),
        "curve_value": ("curve", np.array(values, dtype=object if key == "size" else float)),
    })
    for name, a in raw.items():
        ds[f"{name}_raw"] = (("curve", "ratio", "run"), a)
        with np.errstate(all="ignore"):
            ds[name] = (("curve", "ratio"), np.nanmean(a, axis=-1))
    ds["n_runs"] = (("curve", "ratio"), np.sum(np.isfinite(raw["sigma_c"]), axis=-1))
    ds["seed"] = (("curve", "run"), np.array([[s for s, _ in runs]] * len(values)))
    ds["orientation"] = (("curve", "run"), np.array([[o for _, o in runs]] * len(values), dtype=object))
    ds["e_c"] = (("curve", "ratio"), np.full(shape[:2], E_C))
    ds["e_v"] = (("curve", "ratio"), E_C * np.array([ratios] * len(values), float))
    kvs = np.array([float(v) if key == "kv" else kv for v in values])
    ds["kv"] = ("curve", kvs)
    ds["mu"] = ("curve", np.array([float(v) if key == "mu" else mu for v in values]))
    ds["K"] = (("curve", "ratio"), mean_diameter * E_C * kvs[:, None] / PSTAR * np.ones(shape[:2]))
    ds.attrs.update(set=set_name, curve_key=key, pstar=PSTAR)
    return ds


def row(table, claim):
    hit = table[table["claim"] == claim]
    assert len(hit) == 1, (claim, list(table["claim"]))
    return hit.iloc[0]


def rows(row_list):
    return pd.DataFrame([r.as_dict() for r in row_list], columns=list(cl.CLAIMS_COLUMNS))


def orient(o, x, d=0.05):
    """The two orientations of a sample differ by +-d; their mean is x."""
    return x + (d if o == "x" else -d)


# --------------------------------------------------------------------------------------
# the verdict rule
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("value, se, direction, ref, tol, expect", [
    (1.0, 0.3, "increase", 0.0, math.nan, "holds"),          # t = 3.33 > 2.92 (2 df, one-sided)
    (1.0, 0.4, "increase", 0.0, math.nan, "not resolved"),   # t = 2.5: two se, not 95%
    (-1.0, 0.3, "increase", 0.0, math.nan, "fails"),
    (-1.0, 0.3, "decrease", 0.0, math.nan, "holds"),
    (2.5, 0.1, "increase", 3.0, math.nan, "fails"),          # below the reference
    (0.01, 0.01, "within", 0.0, 0.05, "holds"),              # (0.05 - 0.01) / 0.01 = 4
    (0.04, 0.01, "within", 0.0, 0.05, "not resolved"),
    (-0.09, 0.01, "within", 0.0, 0.05, "fails"),
    (2.1, 0.02, "within", 2.0, 0.2, "holds"),
    (1.0, math.nan, "increase", 0.0, math.nan, "not resolved"),
    (math.nan, 0.1, "increase", 0.0, math.nan, "not resolved"),
    (1.0, 0.0, "increase", 0.0, math.nan, "holds"),
])
def test_verdict_rule(value, se, direction, ref, tol, expect):
    assert cl.verdict(value, se, direction, ref, tol, df=2) == expect


def test_verdict_of_a_normal_effect_and_at_another_confidence():
    assert cl.verdict(1.0, 0.5, "increase") == "holds"               # z = 2 > 1.645
    assert cl.verdict(1.0, 0.5, "increase", confidence=0.99) == "not resolved"
    assert cl.verdict(1.0, 0.4, "increase", df=2, confidence=0.9) == "holds"   # t = 2.5 > 1.89


def test_verdict_refuses_bad_input():
    with pytest.raises(ValueError, match="direction"):
        cl.verdict(1.0, 0.1, "up")
    with pytest.raises(ValueError, match="tolerance"):
        cl.verdict(1.0, 0.1, "within")
    with pytest.raises(ValueError, match="uncertainty"):
        cl.verdict(1.0, -0.1, "increase")
    with pytest.raises(ValueError, match="coordination"):
        cl.Tolerances(coordination=0.0)
    with pytest.raises(ValueError, match="unknown"):
        cl.Tolerances.from_config({"colour": 1.0})
    assert cl.Tolerances.from_config({"size": 0.1}).size == 0.1


def test_per_seed_averages_orientations_first():
    yc = yield_curves("friction", "mu", {0.5: lambda s, o, r: {
        "sigma_c": orient(o, 10 * s + r, d=0.3), "sigma_v": 1.0}}, [1.0, -1.0])
    df = cl.per_seed(yc, "mu=0.5", "sigma_c")
    assert list(df.columns) == [1, 2, 3]
    assert df.loc[-1.0].tolist() == pytest.approx([9.0, 19.0, 29.0])


# --------------------------------------------------------------------------------------
# claims 1-4: the friction set
# --------------------------------------------------------------------------------------


def friction_parts_set(normal_step, tangential_step, seeds=SEEDS):
    """sigma_dev_normal and _tangential at pure shear: a large per-seed offset (the sample),
    a per-mu step and a small per-seed jitter of the step."""
    def curve(k):
        def f(s, o, r):
            base = 3.0 * SCALE[s]
            c, v = {1.0: (20.0, 20.0), 0.0: (19.0, 12.0), -1.0: (12.0, 5.0)}[r]
            return {"sigma_c": c * SCALE[s], "sigma_v": v * SCALE[s],
                    "sigma_dev_normal": orient(o, base + k * (normal_step + JITTER[s])),
                    "sigma_dev_tangential": orient(o, 0.5 * base + k * (tangential_step - JITTER[s]))}
        return f
    return yield_curves("friction", "mu", {0.1: curve(0), 0.5: curve(1), 1.0: curve(2)},
                        [1.0, 0.0, -1.0], seeds=seeds)


@pytest.mark.parametrize("normal_step, tangential_step, normal, tangential", [
    (0.4, 0.3, "holds", "holds"),
    (-0.4, 0.3, "fails", "holds"),
    (0.4, -0.3, "holds", "fails"),
    (0.0, 0.0, "not resolved", "not resolved"),
])
def test_normal_and_tangential_parts(normal_step, tangential_step, normal, tangential):
    t = rows(cl.friction_parts(friction_parts_set(normal_step, tangential_step)))
    assert len(t) == 6
    for a, b, k in ((0.1, 0.5, 1), (0.5, 1, 1), (0.1, 1, 2)):
        n = row(t, f"normal_part_increases_mu{a:g}_{b:g}")
        d = [k * (normal_step + JITTER[s]) for s in SEEDS]
        assert n["value"] == pytest.approx(np.mean(d))
        assert n["uncertainty"] == pytest.approx(np.std(d, ddof=1) / math.sqrt(3))
        assert n["verdict"] == normal and n["n"] == 3 and n["unit"] == "P*/m^2"
        assert row(t, f"tangential_part_increases_mu{a:g}_{b:g}")["verdict"] == tangential


def test_friction_parts_are_paired_not_compared_as_means():
    """The step 0.1 is hidden by the per-seed offsets (0.9 ... 1.12 x 3) in a comparison of
    means, but it holds per seed."""
    t = rows(cl.friction_parts(friction_parts_set(0.1, 0.1)))
    r = row(t, "normal_part_increases_mu0.1_0.5")
    assert r["verdict"] == "holds"
    unpaired = math.hypot(*(np.std([3 * SCALE[s] + k * 0.1 for s in SEEDS], ddof=1) / math.sqrt(3)
                            for k in (0, 1)))
    assert r["uncertainty"] < 0.1 * unpaired


def test_one_seed_gives_not_resolved_everywhere():
    t = rows(cl.friction_parts(friction_parts_set(0.4, 0.3, seeds=(1,))))
    assert t["uncertainty"].isna().all() and (t["verdict"] == "not resolved").all()
    assert t["value"].notna().all()


def breadth_experiments(widths, seeds=SIX):
    """Experiments (analysis.assemble's input) whose points at ratios 1, 0, -1 are
    (P, P), (P, P - w), (P - w/2, P - 2 w) per seed scale; w per mu."""
    exps = []
    for mu, w in widths.items():
        for s in seeds:
            f = SCALE[s]
            pts = {1.0: (20.0, 20.0), 0.0: (20.0, 20.0 - w - JITTER[s]),
                   -1.0: (20.0 - w / 2, 20.0 - 2 * w)}
            for r, (c, v) in pts.items():
                for o in ("x", "y"):
                    exps.append(make_experiment(c * f * PSTAR, v * f * PSTAR, ratio=r, orientation=o,
                                                seed=s, mu=mu))
    return an.assemble(exps, "friction", "mu")


@pytest.mark.parametrize("widths, expect", [
    ({0.1: 4.0, 0.5: 5.0, 1.0: 6.0}, "holds"),
    ({0.1: 6.0, 0.5: 5.0, 1.0: 4.0}, "fails"),
])
def test_breadth_with_friction(widths, expect):
    """Through analysis.assemble: the half-breadth is max(|c - v|)/sqrt(2) = 1.5 w f / sqrt(2)
    (at ratio -1) per seed; a maximum over ratios, so the sign-flip test: with six samples
    of one sign p = 1/64, with three 1/8 (never resolved at 95%)."""
    t = rows(cl.friction_breadth(breadth_experiments(widths)))
    for a, b in ((0.1, 0.5), (0.5, 1.0), (0.1, 1.0)):
        r = row(t, f"breadth_increases_mu{a:g}_{b:g}")
        d = [1.5 * (widths[b] - widths[a]) * SCALE[s] / math.sqrt(2) for s in SIX]
        assert r["value"] == pytest.approx(np.mean(d), rel=1e-6)
        assert r["uncertainty"] == pytest.approx(np.std(d, ddof=1) / math.sqrt(6), rel=1e-6)
        assert r["verdict"] == expect and math.isnan(r["t"])
        assert r["test"].startswith(cl.SIGN_FLIP)
        assert min(r["p"], r["p_opposite"]) == pytest.approx(1 / 64)
    three = rows(cl.friction_breadth(breadth_experiments(widths, seeds=SEEDS)))
    assert (three["verdict"] == "not resolved").all()
    assert three["p"].min() == pytest.approx(1 / 8) or three["p_opposite"].min() == pytest.approx(1 / 8)


def normality_set(rotation_deg=0.0, along_estimate=False):
    """mu = 1: points on a Hibler ellipse (P 20, e 2), scaled per seed (angles do not change
    with scale). ``rotation_deg``: the point of strain-rate ratio r sits where the normal is
    the strain-rate vector rotated by that angle. ``along_estimate``: the strain-rate ratios are
    those of the neighbour-estimated normals of the points, so the measured angle is zero."""
    base = np.array([1.0, 0.5, 0.25, 0.0, -0.5, -1.0])
    if along_estimate:
        c, v = an.hibler_ellipse_point(20.0, 2.0, base)
        n_c, n_v = an.outward_normals(c, v, base)
        ratios = n_v / n_c
    else:
        ratios = base
        pos = np.tan(np.arctan(base) + np.radians(rotation_deg) * (base < 1))
        c, v = an.hibler_ellipse_point(20.0, 2.0, pos)
    pts = {round(float(r), 12): (cc, vv) for r, cc, vv in zip(ratios, c, v)}
    noise = {1: 1.0, 2: 1.0 + 1e-4, 3: 1.0 - 1e-4}

    def f(s, o, r):
        cc, vv = pts[round(float(r), 12)]
        return {"sigma_c": SCALE[s] * cc, "sigma_v": SCALE[s] * vv * (noise[s] if r < 1 else 1)}
    return yield_curves("friction", "mu", {1.0: f}, list(ratios)), ratios, (c, v)


def test_strain_rates_not_normal_holds_for_rotated_vectors():
    yc, ratios, _ = normality_set(rotation_deg=15.0)
    r = row(rows(cl.normality(yc)), "strain_rates_not_normal_mu1")
    # 15 degrees at the five points below isotropic, 0 there (symmetry): 12.5 on average,
    # less the estimator's error and floor (a few degrees)
    assert 8.0 < r["value"] < 14.0
    assert r["verdict"] == "holds" and r["unit"] == "degree" and r["n"] == 3


def test_strain_rates_not_normal_fails_when_angles_are_below_the_floor():
    """Strain rates along the estimated normals: every measured angle is 0, below the
    estimator's floor on the fitted ellipse."""
    yc, ratios, (c, v) = normality_set(along_estimate=True)
    floor = an.normality_floor(an.fit_hibler_ellipse(c, v), ratios)
    r = row(rows(cl.normality(yc)), "strain_rates_not_normal_mu1")
    assert r["value"] == pytest.approx(-np.mean(np.abs(floor)), abs=0.01)
    assert r["value"] < -0.5
    assert r["verdict"] == "fails"


# --------------------------------------------------------------------------------------
# claims 5-9: the damping set
# --------------------------------------------------------------------------------------

P_ISO = 20.0
RATIOS_KV = [1.0, 0.5, 0.0, -0.5, -1.0]
THETA0 = {0.5: 40.0, 0.0: 70.0, -0.5: 90.0, -1.0: 105.0}


def point_at(theta_deg, radius=8.0, P=P_ISO):
    """(sigma_c, sigma_v) at position angle theta about (P/2, P/2), from the isotropic-point
    direction: along = R cos(theta), across = R sin(theta)."""
    t = math.radians(theta_deg)
    c = P / 2 + radius / math.sqrt(2) * (math.cos(t) + math.sin(t))
    v = P / 2 + radius / math.sqrt(2) * (math.cos(t) - math.sin(t))
    return c, v


def damping_set(shift, kvs=(25.0, 100.0, 2000.0), extra=None):
    """Per kv index k, the point of ratio r at angle THETA0[r] + k * (shift[r] + jitter), the
    isotropic point at (P, P), all scaled per seed (angles do not change)."""
    def curve(k):
        def f(s, o, r):
            if r == 1.0:
                c, v = P_ISO, P_ISO
            else:
                c, v = point_at(THETA0[r] + k * (shift[r] + 0.1 * JITTER[s] * (1 + r)))
            out = {"sigma_c": SCALE[s] * c, "sigma_v": SCALE[s] * v}
            if extra:
                out.update(extra(k, s, r))
            return out
        return f
    return yield_curves("damping", "kv", {kv: curve(k) for k, kv in enumerate(kvs)}, RATIOS_KV)


def expected_shift(shift, r, k):
    d = [k * (shift[r] + 0.1 * JITTER[s] * (1 + r)) for s in SEEDS]
    return np.mean(d), np.std(d, ddof=1) / math.sqrt(3)


@pytest.mark.parametrize("sign, expect", [(-1.0, "holds"), (1.0, "fails"), (0.0, "not resolved")])
def test_kv_moves_points_toward_convergence(sign, expect):
    shift = {0.5: 2.0 * sign, 0.0: 5.0 * sign, -0.5: 3.0 * sign, -1.0: 1.0 * sign}
    t = rows(cl.kv_moves_toward_convergence(damping_set(shift)))
    assert len(t) == 3 * 4   # pairs 25-100, 100-2000, 25-2000 x ratios without 1
    for (a, b, k) in ((25, 100, 1), (100, 2000, 1), (25, 2000, 2)):
        for r in THETA0:
            x = row(t, f"kv_moves_toward_convergence_kv{a}_{b}_ratio{r:g}")
            m, se = expected_shift(shift, r, k)
            assert x["value"] == pytest.approx(m, abs=1e-9)
            assert x["uncertainty"] == pytest.approx(se, abs=1e-9)
            assert x["direction"] == "decrease"
            if sign == 0.0 and r == -1.0:
                continue  # the jitter vanishes at pure shear: no spread, no resolution
            assert x["verdict"] == expect


@pytest.mark.parametrize("at_minus1, expect_minus1", [(1.0, "holds"), (8.0, "fails")])
def test_largest_kv_shift_at_uniaxial(at_minus1, expect_minus1):
    shift = {0.5: -2.0, 0.0: -5.0, -0.5: -3.0, -1.0: -at_minus1}
    t = rows(cl.largest_shift_at_uniaxial(damping_set(shift)))
    assert set(t["claim"]) == {f"largest_kv_shift_at_uniaxial_kv25_2000_vs_ratio{r:g}"
                               for r in (0.5, -0.5, -1.0)}
    for r in (0.5, -0.5, -1.0):
        x = row(t, f"largest_kv_shift_at_uniaxial_kv25_2000_vs_ratio{r:g}")
        # shift toward convergence from kv index 0 to 2 at 0 minus at r
        d = [-2 * (shift[0.0] + 0.1 * JITTER[s]) + 2 * (shift[r] + 0.1 * JITTER[s] * (1 + r))
             for s in SEEDS]
        assert x["value"] == pytest.approx(np.mean(d), abs=1e-9)
        assert x["verdict"] == ("holds" if r != -1.0 else expect_minus1)


def uniaxial_set(c_lo, v_lo, c_hi, v_hi):
    def curve(c, v):
        return lambda s, o, r: {"sigma_c": SCALE[s] * (c + JITTER[s]) if r == 0 else 20.0,
                                "sigma_v": SCALE[s] * (v - JITTER[s]) if r == 0 else 20.0}
    return yield_curves("damping", "kv", {25.0: curve(c_lo, v_lo), 2000.0: curve(c_hi, v_hi)},
                        [1.0, 0.0])


@pytest.mark.parametrize("c_hi, v_hi, expect", [
    (19.2, 14.0, ("holds", "holds", "holds")),     # sigma_c +1%, sigma_v +2
    (23.0, 10.0, ("fails", "fails", "fails")),     # sigma_c +21%, sigma_v -2
])
def test_minor_stress_rises_major_nearly_constant(c_hi, v_hi, expect):
    t = rows(cl.uniaxial_stresses(uniaxial_set(19.0, 12.0, c_hi, v_hi), cl.Tolerances()))
    tag = "ratio0_kv25_2000"
    rises = row(t, f"minor_stress_rises_{tag}")
    dv = [SCALE[s] * (v_hi - 12.0) for s in SEEDS]
    assert rises["value"] == pytest.approx(np.mean(dv))
    const = row(t, f"major_stress_nearly_constant_{tag}")
    rel = [(c_hi - 19.0) / (19.0 + JITTER[s]) for s in SEEDS]
    assert const["value"] == pytest.approx(np.mean(rel))
    assert const["tolerance"] == 0.05 and const["direction"] == "within"
    exceeds = row(t, f"minor_change_exceeds_major_{tag}")
    dc = [SCALE[s] * (c_hi - 19.0) for s in SEEDS]
    assert exceeds["value"] == pytest.approx(np.mean(np.subtract(dv, np.abs(dc))))
    assert (rises["verdict"], const["verdict"], exceeds["verdict"]) == expect


def offset_set(steps):
    """Three kv; every point of curve k shifted by sum(steps[:k]) (plus a jitter) along
    (1, 1): the rms distance between curves k-1 and k is sqrt(2) x step."""
    def curve(k):
        def f(s, o, r):
            d = sum(steps[:k]) + (k > 0) * 0.05 * JITTER[s] * k
            return {"sigma_c": SCALE[s] * 15 + d + r, "sigma_v": SCALE[s] * 10 + d - r}
        return f
    return yield_curves("damping", "kv", {kv: curve(k) for k, kv in enumerate((25.0, 100.0, 2000.0))},
                        [1.0, 0.0, -1.0])


@pytest.mark.parametrize("steps, expect", [((1.0, 0.2), "holds"), ((0.2, 1.0), "fails")])
def test_kv2000_near_infinite_viscosity(steps, expect):
    t = rows(cl.near_infinite_viscosity(offset_set(steps)))
    x = row(t, "kv2000_near_infinite_viscosity_limit")
    d = [math.sqrt(2) * ((steps[0] + 0.05 * JITTER[s]) - (steps[1] + 0.05 * JITTER[s]))
         for s in SEEDS]
    assert x["value"] == pytest.approx(np.mean(d))
    assert x["verdict"] == expect
    assert "kv = infinity" in x["paper_says"] and "kv_limit_claim.csv" in x["detail"]


@pytest.mark.parametrize("step, expect", [(0.05, "holds"), (-0.05, "fails")])
def test_failing_fraction_increases_with_K(step, expect):
    yc = damping_set({r: -1.0 for r in THETA0}, extra=lambda k, s, r: {
        "failing_fraction": 0.2 * SCALE[s] + k * (step + 0.1 * JITTER[s]) + 0.01 * r})
    t = rows(cl.failing_fraction_with_K(yc))
    for a, b, k in ((25, 100, 1), (100, 2000, 1), (25, 2000, 2)):
        x = row(t, f"failing_fraction_increases_with_K_kv{a}_{b}")
        assert x["value"] == pytest.approx(np.mean([k * (step + 0.1 * JITTER[s]) for s in SEEDS]))
        assert x["verdict"] == expect
    assert "K 4 -> 16" in row(t, "failing_fraction_increases_with_K_kv25_100")["detail"]


# --------------------------------------------------------------------------------------
# claims 10-11: the experiments
# --------------------------------------------------------------------------------------


def experiment(ratio, orientation, seed, *, kv=100.0, mu=0.5, coordination=None, n=5,
               interval=0.02, diagnostics=None, **kw):
    ds = make_experiment(10 * PSTAR, 4 * PSTAR, ratio=ratio, orientation=orientation, seed=seed,
                         kv=kv, mu=mu, n_intervals=n, interval=interval, **kw)
    if coordination is not None:
        ds["coordination"] = ("interval", np.asarray(coordination, float), {"units": "1"})
    for name, values in (diagnostics or {}).items():
        ds[name] = ("interval", np.asarray(values, float), {"units": "1"})
    return ds


@pytest.mark.parametrize("drop_at_shear, seeds, expect", [
    (0.01, SIX, "holds"), (0.2, SIX, "fails"), (0.01, SEEDS, "not resolved")])
def test_contact_network_nearly_constant(drop_at_shear, seeds, expect):
    """The largest change over the ratios per seed: the sign-flip test of the margins to the
    tolerance (three samples cannot resolve it at 95%)."""
    exps = []
    for s in seeds:
        for r in (1.0, 0.0, -1.0):
            rel = (drop_at_shear if r == -1.0 else 0.005) * (1 + JITTER[s])
            for o in ("x", "y"):
                z0 = 4.2 * SCALE[s]
                exps.append(experiment(r, o, s, coordination=np.linspace(z0, z0 * (1 - rel), 5)))
    t = rows(cl.contact_network(cl.interval_table(exps), cl.Tolerances()))
    x = row(t, "contact_network_nearly_constant_mu0.5_kv100")
    worst = [drop_at_shear * (1 + JITTER[s]) for s in seeds]
    assert x["value"] == pytest.approx(np.mean(worst))
    assert x["tolerance"] == 0.05 and x["verdict"] == expect
    assert x["test"] == f"{cl.SIGN_FLIP} ({2 ** len(seeds)} permutations), TOST"


def divergence_curves(magnitudes, times=(0.01, 0.02, 0.03)):
    """The divergence set: per time, ratio -> |sigma| with sigma_v = sigma_c / 2."""
    def curve(k):
        def f(s, o, r):
            m = magnitudes[r][k] * SCALE[s] * (1 + 0.1 * JITTER[s] * k)
            return {"sigma_c": m * 2 / math.sqrt(5), "sigma_v": m / math.sqrt(5)}
        return f
    return yield_curves("divergence", "time", {t: curve(k) for k, t in enumerate(times)},
                        sorted(magnitudes))


@pytest.mark.parametrize("magnitudes, fall", [
    ({-1.0: (10, 10, 10), -2.0: (10, 5, 2), -5.0: (10, 1, 0.01)}, "holds"),
    ({-1.0: (10, 10, 10), -2.0: (10, 12, 15), -5.0: (10, 14, 20)}, "fails"),
])
def test_divergent_stresses_fall(magnitudes, fall):
    t = rows(cl.divergent_stress_fall(divergence_curves(magnitudes)))
    assert set(t["claim"]) == {"divergent_stresses_fall_ratio-2", "divergent_stresses_fall_ratio-5"}
    for r in (-2.0, -5.0):
        x = row(t, f"divergent_stresses_fall_ratio{r:g}")
        m0, m1 = magnitudes[r][0], magnitudes[r][2]
        rel = [m1 * (1 + 0.2 * JITTER[s]) / m0 - 1 for s in SEEDS]
        assert x["value"] == pytest.approx(np.mean(rel))
        assert x["verdict"] == fall


def falling_runs(rates, residue=None, seeds=SEEDS):
    """Net-divergent runs (15 intervals of 0.002 s) whose |sigma| = 10 exp(-rate t), the
    rate of the most divergent ratio times 1 + the seed's jitter; ``residue``: |sigma| at
    every interval below 1e-3 of the first (numerical residue)."""
    exps = []
    most = min(rates)
    for s in seeds:
        for r, rate in rates.items():
            k = rate * (1 + JITTER[s]) if r == most else rate

            def drift(t, k=k):
                m0 = 10 * math.exp(-k * 0.002)
                m = 10 * math.exp(-k * t)
                m = residue if residue is not None and m < 1e-3 * m0 else m
                return 2 * m / math.sqrt(5) * PSTAR, m / math.sqrt(5) * PSTAR

            for o in ("x", "y"):
                exps.append(make_experiment(0, 0, ratio=r, orientation=o, seed=s, kv=2000.0,
                                            n_intervals=15, interval=0.002, drift=drift))
    return cl.interval_table(exps)


@pytest.mark.parametrize("rates, fastest", [
    ({-2.0: 20.0, -5.0: 300.0}, "holds"),
    ({-2.0: 200.0, -5.0: 20.0}, "fails"),
])
def test_stress_fall_fastest_over_the_part_above_the_floor(rates, fastest):
    """The rate over the intervals above the floor is the exponential's own; the residue
    below the floor (1e-9, where 10 exp(-300 t) has fallen below 1e-3 of its first interval
    from t = 0.026 s) does not enter it."""
    iv = falling_runs(rates, residue=1e-9)
    x = row(rows(cl.stress_fall_fastest(iv, 1e-3)), "stress_fall_fastest_at_ratio-5_vs_ratio-2")
    expected = [rates[-5.0] * (1 + JITTER[s]) - rates[-2.0] for s in SEEDS]
    assert x["value"] == pytest.approx(np.mean(expected), rel=1e-6)
    assert x["verdict"] == fastest and x["unit"] == "s-1" and x["test"].startswith("paired t")
    per_run = cl.fall_rates(iv, 1e-3)
    fast = per_run[(per_run["ratio"] == -5.0) & (per_run["seed"] == 2)]
    if rates[-5.0] == 300.0:
        # above the floor to t = 0.024 s: 12 intervals; the rate over the whole run with the
        # residue would be ln(10 exp(-0.6 * 1.03) / 1e-9) / 0.028 = 800 1/s
        assert fast["below"].all() and (fast["intervals"] == 12).all()
        assert "runs reaching the floor: 6 at ratio -5, 0 at ratio -2" in x["detail"]
    assert fast["rate"].values == pytest.approx(rates[-5.0] * (1 + JITTER[2]))


def test_stress_fall_fastest_needs_two_ratios_and_a_rate():
    iv = falling_runs({-5.0: 300.0})
    assert row(rows(cl.stress_fall_fastest(iv, 1e-3)),
               "stress_fall_fastest_near_uniaxial_divergence")["verdict"] == "not resolved"
    # a floor above the second interval's |sigma|: no part above it, no rate
    rates = cl.fall_rates(falling_runs({-2.0: 20.0, -5.0: 300.0}), 0.9)
    assert rates.loc[rates["ratio"] == -5.0, "rate"].isna().all()


def divergence_experiments(with_diagnostics=True, void_share=0.8, unloaded_rise=0.5):
    """Net-divergent runs (ratios -2 and -5, kv 2000, 0.03 s in 0.002 s intervals): the
    coordination falls by 20%, overlapping pairs by 25% (times a per-seed jitter), the open area grows by
    ``void_share`` of the cell's opening, the mean overlap (0.03) exceeds the stretch, the
    share of unloaded overlaps grows by ``unloaded_rise``."""
    exps = []
    n, dt_int = 15, 0.002
    time = dt_int * np.arange(1, n + 1)
    for s in SEEDS:
        for r in (-1.0, -2.0, -5.0):
            for o in ("x", "y"):
                j = 1 + JITTER[s]
                diag = None
                if with_diagnostics:
                    A0 = 1.5 * 1.5
                    opening = A0 * (np.exp(-(E_C + r * E_C) * (time - time[0])) - 1)
                    overlaps = 2000 * j * np.linspace(1, 1 - 0.25 * j, n)
                    diag = {"overlaps": overlaps,
                            "unloaded_overlaps": overlaps * np.linspace(0.1, 0.1 + unloaded_rise * j, n),
                            "overlap_mean": np.linspace(0.03, 0.028, n) * j,
                            "open_area": 0.3 + void_share * j * opening}
                exps.append(experiment(r, o, s, kv=2000.0, n=n, interval=dt_int,
                                       coordination=np.linspace(4.0, 4.0 * (1 - 0.2 * j), n),
                                       diagnostics=diag))
    return exps


def test_divergence_mechanism():
    t = rows(cl.divergence_mechanism(cl.interval_table(divergence_experiments())))
    # only the net-divergent ratios
    assert {c.rsplit("_ratio", 1)[1] for c in t["claim"]} == {"-2", "-5"}
    j = np.array([1 + JITTER[s] for s in SEEDS])
    for r in (-2.0, -5.0):
        x = row(t, f"divergence_coordination_falls_ratio{r:g}")
        assert x["value"] == pytest.approx(np.mean(-0.2 * j)) and x["verdict"] == "holds"
        x = row(t, f"divergence_overlaps_lost_ratio{r:g}")
        assert x["value"] == pytest.approx(np.mean(-0.25 * j)) and x["verdict"] == "holds"
        x = row(t, f"divergence_voids_open_ratio{r:g}")
        assert x["value"] == pytest.approx(np.mean(0.8 * j)) and x["verdict"] == "holds"
        x = row(t, f"divergence_opening_exceeds_overlap_ratio{r:g}")
        stretch = math.exp(-r * E_C * 0.028) - 1
        assert x["value"] == pytest.approx(np.mean(stretch - 0.03 * j))
        assert x["verdict"] == "fails"
        x = row(t, f"divergence_unloaded_overlaps_rise_ratio{r:g}")
        assert x["value"] == pytest.approx(np.mean(0.5 * j)) and x["verdict"] == "holds"


def test_divergence_mechanism_fails_and_missing_diagnostics():
    t = rows(cl.divergence_mechanism(cl.interval_table(
        divergence_experiments(void_share=-0.5, unloaded_rise=-0.05))))
    assert row(t, "divergence_voids_open_ratio-5")["verdict"] == "fails"
    assert row(t, "divergence_unloaded_overlaps_rise_ratio-5")["verdict"] == "fails"
    # files of today's kernel: the coordination row still works, the others say why not
    t = rows(cl.divergence_mechanism(cl.interval_table(divergence_experiments(False))))
    assert row(t, "divergence_coordination_falls_ratio-5")["verdict"] == "holds"
    for name, var in (("overlaps_lost", "overlaps"), ("voids_open", "open_area"),
                      ("opening_exceeds_overlap", "overlap_mean"),
                      ("unloaded_overlaps_rise", "overlaps, unloaded_overlaps")):
        x = row(t, f"divergence_{name}_ratio-5")
        assert x["verdict"] == "not resolved" and math.isnan(x["value"])
        assert f"lack the per-interval {var}" in x["detail"]


# --------------------------------------------------------------------------------------
# claim 12: where the divergent curves end
# --------------------------------------------------------------------------------------

END_RATIOS = [1.0, 0.0, -1.0, -2.0, -5.0]


def ends_set(points):
    """The divergence set: the same curve at every time, per seed scaled (plus a jitter on
    the last point)."""
    def f(s, o, r):
        c, v = points[r]
        j = 1 + (JITTER[s] if r == -5.0 else 0.0)
        return {"sigma_c": SCALE[s] * c * j, "sigma_v": SCALE[s] * v * j}
    return yield_curves("divergence", "time", {t: f for t in (0.01, 0.03)}, END_RATIOS)


ORIGIN = {1.0: (20, 20), 0.0: (19, 12), -1.0: (12, 5), -2.0: (3, 1), -5.0: (0.01, 0.005)}
ARCH = {1.0: (20, 20), 0.0: (19, 12), -1.0: (12, 5), -2.0: (9, 1), -5.0: (8, 0.05)}
CROSS_BACK = {1.0: (20, 20), 0.0: (19, 12), -1.0: (12, 4), -2.0: (8, -4), -5.0: (0.01, 0.005)}


@pytest.mark.parametrize("points, ends, axis", [
    (ORIGIN, "holds", "holds"),
    (ARCH, "fails", "fails"),          # uniaxial: sigma_v / sigma_c -> 0, sigma_c finite
    (CROSS_BACK, "holds", "fails"),    # crosses sigma_v = 0 at 10, comes back to the origin
])
def test_divergent_curves_end_at_origin_without_crossing(points, ends, axis):
    t = rows(cl.divergent_curve_ends(ends_set(points), cl.Tolerances()))
    assert len(t) == 4
    end = row(t, "divergent_curve_ends_at_origin_t0.03")
    P = 20.0
    c, v = points[-5.0]
    expect_end = [math.hypot(c, v) * (1 + JITTER[s]) / P for s in SEEDS]
    assert end["value"] == pytest.approx(np.mean(expect_end))
    assert end["verdict"] == ends
    meet = row(t, "divergent_curve_meets_axis_only_at_origin_t0.03")
    if points is CROSS_BACK:   # linear interpolation between (12, 4) and (8, -4)
        assert meet["value"] == pytest.approx(10.0 / P)
        assert "meets the axes at 10" in meet["detail"]
    if points is ARCH:         # the last segment continued: 8 - (0.05/0.95) (9 - 8) per seed
        assert meet["value"] == pytest.approx(np.mean(
            [(8 * (1 + JITTER[s]) - 0.05 * (1 + JITTER[s]) / (1 - 0.05 * (1 + JITTER[s]))
              * (9 - 8 * (1 + JITTER[s]))) / P for s in SEEDS]))
        assert "uniaxial" in meet["detail"]
    assert meet["verdict"] == axis


# --------------------------------------------------------------------------------------
# claim 13: the doubled cell
# --------------------------------------------------------------------------------------


def size_set(normal_offsets, doubled_offsets):
    def curve(offsets):
        return lambda s, o, r: {"sigma_c": orient(o, (10 + 2 * r) * (1 + offsets[s])),
                                "sigma_v": orient(o, (10 - 3 * (1 - r)) * (1 + offsets[s]))}
    return yield_curves("size_check", "size", {"normal": curve(normal_offsets),
                                               "doubled": curve(doubled_offsets)},
                        [1.0, 0.0, -1.0], seeds=sorted(set(normal_offsets) | set(doubled_offsets)))


NORMAL = {1: -0.01, 2: 0.0, 3: 0.012}


@pytest.mark.parametrize("doubled, size_verdict", [
    ({1: -0.005, 2: 0.002, 3: 0.006}, "holds"),
    ({1: 0.19, 2: 0.2, 3: 0.21}, "fails"),
])
def test_doubled_cell_size_effect(doubled, size_verdict):
    # the normal and the doubled samples are different samples: give them different seeds
    d = {s + 10: x for s, x in doubled.items()}
    yc = size_set({**NORMAL, **{s: math.nan for s in d}}, {**{s: math.nan for s in NORMAL}, **d})
    t = rows(cl.doubled_cell(yc, cl.Tolerances()))
    for stress in ("sigma_c", "sigma_v"):
        x = row(t, f"doubled_cell_size_effect_{stress}")
        n = np.array(list(NORMAL.values()))
        dd = np.array(list(doubled.values()))
        # sigma / normal mean - 1 = (1 + offset) / (1 + mean offset) - 1 at every ratio
        un, ud = (1 + n) / (1 + n.mean()) - 1, (1 + dd) / (1 + n.mean()) - 1
        assert x["value"] == pytest.approx(ud.mean() - un.mean())
        assert x["uncertainty"] == pytest.approx(math.hypot(np.std(un, ddof=1) / math.sqrt(3),
                                                            np.std(ud, ddof=1) / math.sqrt(3)))
        assert x["verdict"] == size_verdict
    rng = row(t, "doubled_cell_within_normal_range")
    inside = np.mean([(min(NORMAL.values()) <= x <= max(NORMAL.values())) for x in doubled.values()])
    assert rng["value"] == pytest.approx(inside - 0.5)
    # three doubled samples: even all inside (0.5 above 1/2) is within 2 x sqrt(1/4 / 3)
    assert rng["uncertainty"] == pytest.approx(math.sqrt(0.25 / 3))
    assert rng["verdict"] == "not resolved"


@pytest.mark.parametrize("inside, expect", [(True, "holds"), (False, "fails")])
def test_range_test_resolves_with_many_doubled_samples(inside, expect):
    doubled = {20 + k: (0.001 * (k - 5) if inside else 0.05 + 0.001 * k) for k in range(10)}
    yc = size_set({**NORMAL, **{s: math.nan for s in doubled}},
                  {**{s: math.nan for s in NORMAL}, **doubled})
    x = row(rows(cl.doubled_cell(yc, cl.Tolerances())), "doubled_cell_within_normal_range")
    assert x["value"] == pytest.approx((1.0 if inside else 0.0) - 0.5)
    assert x["uncertainty"] == pytest.approx(math.sqrt(0.25 / 10)) and x["n"] == 10
    assert x["verdict"] == expect


# --------------------------------------------------------------------------------------
# claim 14: the shape
# --------------------------------------------------------------------------------------

SHAPE_RATIOS = [1.0, 0.5, 0.25, 0.0, -0.5, -1.0]


def shape_set(kind, P=20.0, e=2.0, weight=0.5):
    """mu = 0.5: points on Hibler's ellipse (``kind`` 'ellipse', at its normal-flow points),
    on q = weight q_teardrop + (1 - weight) q_lens ('mix'), or on the teardrop; scaled per
    seed with a small jitter of the shape."""
    if kind == "ellipse":
        c, v = an.hibler_ellipse_point(P, e, np.array(SHAPE_RATIOS))
    else:
        p = P * np.array([1.0, 0.85, 0.7, 0.55, 0.35, 0.2])
        x = p / P
        tear, lens = P * x * np.sqrt(1 - x), P * x * (1 - x)
        q = tear if kind == "teardrop" else weight * tear + (1 - weight) * lens
        c, v = p + q, p - q
    pts = dict(zip(SHAPE_RATIOS, zip(c, v)))

    def f(s, o, r):
        cc, vv = pts[r]
        mid, half = (cc + vv) / 2, (cc - vv) / 2 * (1 + 0.01 * JITTER[s])
        return {"sigma_c": SCALE[s] * (mid + half), "sigma_v": SCALE[s] * (mid - half)}
    return yield_curves("friction", "mu", {0.5: f}, SHAPE_RATIOS), (c, v)


@pytest.mark.parametrize("weight, expect", [(0.5, "holds"), (1.6, "fails")])
def test_shape_between_teardrop_and_lens(weight, expect):
    yc, _ = shape_set("mix", weight=weight)
    x = row(rows(cl.shape(yc, cl.Tolerances())), "shape_between_teardrop_and_lens_mu0.5")
    # q - q_lens = weight (q_tear - q_lens) (1 + jitter) + jitter q_lens: weighted index
    p = np.array([1.0, 0.85, 0.7, 0.55, 0.35, 0.2])
    tear, lens = p * np.sqrt(1 - p), p * (1 - p)
    idx = [np.sum((weight * tear + (1 - weight) * lens) * (1 + 0.01 * JITTER[s]) - lens)
           / np.sum(tear - lens) for s in SEEDS]
    assert x["value"] == pytest.approx(np.mean(idx))
    assert (x["reference"], x["tolerance"]) == (0.5, 0.5)
    assert x["verdict"] == expect


@pytest.mark.parametrize("e, expect", [(2.05, "holds"), (3.0, "fails")])
def test_shape_close_to_2to1_ellipse(e, expect):
    yc, _ = shape_set("ellipse", e=e)
    t = rows(cl.shape(yc, cl.Tolerances()))
    x = row(t, "shape_close_to_hibler_2to1_ellipse_mu0.5")
    # the half-widths of the mean curve are (1 + 0.01 mean jitter) x those of the ellipse:
    # the aspect ratio is near e, not exactly
    assert x["value"] == pytest.approx(e, rel=0.01)
    assert x["uncertainty"] > 0 and x["verdict"] == expect
    # points on an ellipse: it beats both Rothrock curves on equal terms
    for kind in ("teardrop", "lens"):
        assert row(t, f"ellipse_fits_better_than_{kind}_mu0.5")["verdict"] == "holds"


def test_teardrop_points_beat_the_ellipse():
    yc, _ = shape_set("teardrop")
    t = rows(cl.shape(yc, cl.Tolerances()))
    assert row(t, "ellipse_fits_better_than_teardrop_mu0.5")["verdict"] == "fails"
    assert row(t, "shape_between_teardrop_and_lens_mu0.5")["value"] == pytest.approx(1.0, abs=0.02)


# --------------------------------------------------------------------------------------
# the whole table and the drift
# --------------------------------------------------------------------------------------


def all_sets(seeds=SEEDS):
    fr = friction_parts_set(0.4, 0.3, seeds=seeds)
    dm = damping_set({0.5: -2.0, 0.0: -5.0, -0.5: -3.0, -1.0: -1.0},
                     extra=lambda k, s, r: {"failing_fraction": 0.1 * (k + 1)})
    dv = divergence_curves({-1.0: (10, 10, 10), -2.0: (10, 5, 2), -5.0: (10, 1, 0.01)})
    sz = size_set({1: -0.01, 2: 0.0, 3: 0.012, 11: math.nan, 12: math.nan},
                  {1: math.nan, 2: math.nan, 3: math.nan, 11: 0.0, 12: 0.01})
    return {"friction": fr, "damping": dm, "divergence": dv, "size_check": sz}


def test_claims_table_has_every_claim(tmp_path):
    sweeps = [experiment(r, o, s) for s in SEEDS for r in (1.0, -1.0) for o in ("x", "y")]
    div = divergence_experiments(False)
    path = cl.write_claims(all_sets(), tmp_path / "claims.csv", sweeps=sweeps, divergence=div)
    assert tuple(pd.read_csv(path).columns) == cl.CLAIMS_COLUMNS
    t = cl.claims_table(all_sets(), sweeps=sweeps, divergence=div)
    assert len(t) == len(pd.read_csv(path))
    assert tuple(t.columns[:6]) == ("claim", "paper_says", "quantity", "value", "uncertainty",
                                    "verdict")
    assert sorted(t["number"].unique()) == list(range(1, 18))
    assert t["claim"].is_unique and set(t["verdict"]) <= set(cl.VERDICTS)
    # every verdict is the rule applied to the row's own p values; a t test's from its t
    for _, x in t.iterrows():
        assert x["verdict"] == cl.decide(x["p"], x["p_opposite"], x["confidence"]), x["claim"]
        if x["test"].split(" (")[0] in cl.T_TESTS:
            df = float(x["test"].split("(")[1].split(" df")[0])
            assert x["verdict"] == cl.verdict(x["value"], x["uncertainty"], x["direction"],
                                              x["reference"], x["tolerance"], df=df), x["claim"]
    assert (t["confidence"] == 0.95).all()
    assert (cl.claims_table(all_sets(), sweeps=sweeps, divergence=div,
                            settings=cl.Settings(confidence=0.5))["confidence"] == 0.5).all()


def test_claims_table_with_one_seed_and_missing_sets():
    fr = friction_parts_set(0.4, 0.3, seeds=(1,))
    t = cl.claims_table({"friction": fr})
    assert sorted(t["number"].unique()) == list(range(1, 18))
    assert (t["verdict"] == "not resolved").all()
    assert t.loc[t["number"] == 1, "value"].notna().all()
    assert "no divergence set" in " ".join(t["detail"])


def test_kv_drift_table(tmp_path):
    """Two seeds, two orientations, two ratios; sigma_c = 10 + k t, sigma_v = 4 + k t / 2
    per interval (k per seed), failing fraction as in make_experiment."""
    k = {1: 100.0, 2: 200.0}
    exps = []
    for s in (1, 2):
        for r in (1.0, -1.0):
            for o in ("x", "y"):
                drift = (lambda t, s=s, r=r: ((10 + k[s] * t + r) * PSTAR, (4 + k[s] * t / 2) * PSTAR))
                exps.append(make_experiment(0, 0, ratio=r, orientation=o, seed=s, kv=2000.0,
                                            n_intervals=15, interval=0.002, drift=drift))
    path = cl.write_kv_drift(exps, tmp_path / "drift.csv", kv=2000.0, mu=0.5)
    d = pd.read_csv(path)
    assert tuple(d.columns) == cl.DRIFT_COLUMNS
    assert len(d) == 2 * 15 and (d["n_runs"] == 4).all()
    t = 0.002 * np.arange(1, 16)
    for r in (1.0, -1.0):
        x = d[d["ratio"] == r].sort_values("interval")
        dev = {s: (6 + r + k[s] * t / 2) / 2 for s in (1, 2)}
        assert np.allclose(x["sigma_dev"], (dev[1] + dev[2]) / 2, atol=1e-4)
        # the spread over the four runs, two orientations of each seed alike
        assert np.allclose(x["sigma_dev_std"], np.std([dev[1], dev[1], dev[2], dev[2]], axis=0, ddof=1),
                           atol=1e-4)
        assert np.allclose(x["sigma_dev_minus_last"], [np.mean([dev[s][i] - dev[s][-1] for s in (1, 2)])
                                                       for i in range(15)], atol=1e-4)
        # the yield point: the mean of the intervals after the first
        point = {s: dev[s][1:].mean() for s in (1, 2)}
        assert np.allclose(x["point_sigma_dev"], np.mean(list(point.values())), atol=1e-4)
        assert np.allclose(x["point_minus_last"], np.mean([point[s] - dev[s][-1] for s in (1, 2)]),
                           atol=1e-4)
        assert np.allclose(x["time"], t)
        iso = [np.mean([(10 + 1 + k[s] * tt + 4 + k[s] * tt / 2) / 2 for s in (1, 2)]) for tt in t]
        assert np.allclose(x["isotropic_point"], iso, atol=1e-4)
        ff = np.linspace(0.1, 0.3, 15) * 20 ** 0.3
        assert np.allclose(x["failing_fraction"], ff) and np.allclose(x["failing_fraction_std"], 0)
    with pytest.raises(ValueError, match="kv = 25"):
        cl.kv_drift(exps, kv=25.0, mu=0.5)


def test_interval_table_refuses_duplicates_and_reads_diagnostics():
    a = experiment(-1.0, "x", 1)
    with pytest.raises(ValueError, match="same"):
        cl.interval_table([a, a])
    t = cl.interval_table(divergence_experiments()[:1])
    j = 1 + JITTER[1]
    assert np.allclose(t["overlaps"], 2000 * j * np.linspace(1, 1 - 0.25 * j, 15))
    assert np.allclose(t["cell_area"], 2.25)
    assert t["open_area"].notna().all()
