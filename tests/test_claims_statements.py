"""The statements of the paper tested beyond claims 1-14 (floedem.claims): normal flow for the
damping set (claim 4), claim 9 beyond the step's error, claim 10 by the contact network with
its control, the shape across mu and kv (claims 15-16) and the failing contacts by orientation
(claim 17); each with a synthetic case where it holds and one where it fails, the expected
values from the generating numbers."""

import math

import numpy as np
import pytest

from floedem import analysis as an
from floedem import claims as cl
from floedem.claims.contacts import minor_axis_angle
from floedem.claims.similarity import GRID
from floedem.runs.experiment import _record_vars
from test_claims import (JITTER, PSTAR, SCALE, SEEDS, SIX, damping_set, experiment, row, rows,
                         yield_curves)

RATIOS = [1.0, 0.5, 0.25, 0.0, -0.5, -1.0]


# --------------------------------------------------------------------------------------
# claim 4 for the damping set
# --------------------------------------------------------------------------------------

def rotated_damping_set(rotation_deg, kvs=(25.0, 2000.0)):
    """Per kv, points on a Hibler ellipse (P 20, e 2) where the normal is the strain-rate
    vector rotated by ``rotation_deg`` (0: exactly normal flow), scaled per seed."""
    base = np.array(RATIOS)
    pos = np.tan(np.arctan(base) + np.radians(rotation_deg) * (base < 1))
    c, v = an.hibler_ellipse_point(20.0, 2.0, pos)
    pts = dict(zip(RATIOS, zip(c, v)))
    noise = {1: 1.0, 2: 1.0 + 1e-4, 3: 1.0 - 1e-4}

    def f(s, o, r):
        cc, vv = pts[r]
        return {"sigma_c": SCALE[s] * cc, "sigma_v": SCALE[s] * vv * (noise[s] if r < 1 else 1)}
    return yield_curves("damping", "kv", {kv: f for kv in kvs}, RATIOS)


@pytest.mark.parametrize("rotation, expect", [(15.0, "holds"), (0.0, "not normal-free")])
def test_normal_flow_violated_for_the_damping_set(rotation, expect):
    t = rows(cl.normality(rotated_damping_set(rotation), "kv"))
    for kv in (25, 2000):
        x = row(t, f"strain_rates_not_normal_kv{kv}")
        assert x["number"] == 4 and "damping" in x["paper_says"]
        if expect == "holds":
            # 15 degrees at the five points below isotropic: 12.5 on average, less the floor
            assert 8.0 < x["value"] < 14.0 and x["verdict"] == "holds"
        else:  # exactly normal flow: only the estimator's error is left, within its floor
            assert abs(x["value"]) < 3.0 and x["verdict"] != "holds"


def test_normal_flow_without_a_damping_set():
    x = rows(cl.normality(None, "kv")).iloc[0]
    assert x["claim"] == "strain_rates_not_normal_damping" and x["verdict"] == "not resolved"


# --------------------------------------------------------------------------------------
# claim 9 beyond the step's error
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("error, expect", [(0.02, "holds"), (1.0, "fails")])
def test_failing_rise_beyond_step_error(error, expect):
    step = 0.05
    ff = lambda k, s: 0.2 * SCALE[s] + k * (step + 0.1 * JITTER[s])  # noqa: E731 (mean over r)
    yc = damping_set({r: -1.0 for r in (0.5, 0.0, -0.5, -1.0)},
                     extra=lambda k, s, r: {"failing_fraction": ff(k, s) + 0.01 * r})
    t = rows(cl.failing_rise_beyond_step_error(yc, lambda kv: error))
    ratios = np.array([1.0, 0.5, 0.0, -0.5, -1.0])
    for a, b in ((0, 1), (1, 2), (0, 2)):
        kv = (25, 100, 2000)
        x = row(t, f"failing_fraction_rise_beyond_step_error_kv{kv[a]}_{kv[b]}")
        mean = {k: {s: ff(k, s) + 0.01 * ratios.mean() for s in SEEDS} for k in (a, b)}
        want = [mean[b][s] - mean[a][s] * (1 + error) for s in SEEDS]
        assert x["value"] == pytest.approx(np.mean(want))
        assert x["verdict"] == expect and x["number"] == 9


def test_failing_rise_without_a_configured_error():
    yc = damping_set({r: -1.0 for r in (0.5, 0.0, -0.5, -1.0)},
                     extra=lambda k, s, r: {"failing_fraction": 0.2 + 0.05 * k})
    settings = cl.Settings(failing_step_error=((25.0, 0.01), (2000.0, 0.02)))
    t = rows(cl.failing_rise_beyond_step_error(yc, settings.step_error))
    assert row(t, "failing_fraction_rise_beyond_step_error_kv25_100")["verdict"] == "holds"
    x = row(t, "failing_fraction_rise_beyond_step_error_kv100_2000")
    assert x["verdict"] == "not resolved" and "kv 100" in x["detail"]
    with pytest.raises(ValueError, match="failing_step_error"):
        cl.Settings(failing_step_error=((25.0, -0.1),))


# --------------------------------------------------------------------------------------
# claims 10 and 17: the contact records
# --------------------------------------------------------------------------------------

N_DISKS = 1000


def with_records(ds, first, last):
    """An experiment with records at its first and last interval ends: ``first``, ``last``
    are (pairs (m, 2), normal (m, 2), fn (m,))."""
    n = ds.sizes["interval"]
    recs = [dict(interval=k, time=float(ds["time"].values[k]), pairs=p, normal=nr, fn=f)
            for k, (p, nr, f) in ((0, first), (n - 1, last))]
    return ds.merge(_record_vars(recs))


def network(m, lost, made, seed, normal=None, fn=None):
    """(first, last) contact lists: m pairs (k, k + 1), the first ``lost`` gone at the end and
    ``made`` new pairs (k, k + 500) there."""
    rng = np.random.default_rng(seed)
    pairs = np.array([(k, k + 1) for k in range(m)], np.int32)
    new = np.array([(k, k + 500) for k in range(made)], np.int32).reshape(-1, 2)
    last = np.concatenate([pairs[lost:][:, ::-1], new])  # (j, i) is the same contact

    def nf(p):
        ang = rng.uniform(0, 2 * np.pi, len(p))
        return np.stack([np.cos(ang), np.sin(ang)], axis=1), np.full(len(p), 0.5 * PSTAR)
    return (pairs, *nf(pairs)), (last, *nf(last))


def test_turnover_and_the_contact_table():
    first, last = network(200, 30, 12, 0)
    assert cl.turnover(first[0], last[0], N_DISKS) == dict(n_first=200, n_last=182, kept=170,
                                                           lost=30, made=12)
    ds = with_records(experiment(-1.0, "x", 1), first, last)
    t = cl.contact_table([ds, experiment(1.0, "x", 1)], bins=3)
    assert len(t) == 1  # a file without records is left out
    x = t.iloc[0]
    assert (x["kept"], x["lost"], x["made"], x["interval_first"], x["interval_last"]) == \
        (170, 30, 12, 0, 4)
    assert x["contacts_all"] == 182 and sum(x[f"contacts_{k}"] for k in range(3)) == 182
    with pytest.raises(ValueError, match="same"):
        cl.contact_table([ds, ds])


def sweep_records(lost_share, seeds, ratios=(1.0, 0.0, -1.0), kv=100.0):
    exps = []
    for s in seeds:
        for r in ratios:
            share = (lost_share if r == -1.0 else 0.01) * (1 + JITTER[s])
            for o in ("x", "y"):
                m = 400
                first, last = network(m, int(round(share * m)), int(round(share * m / 2)), s)
                exps.append(with_records(experiment(r, o, s, kv=kv), first, last))
    return exps


@pytest.mark.parametrize("lost, seeds, expect", [
    (0.02, SIX, "holds"), (0.3, SIX, "fails"), (0.02, SEEDS, "not resolved")])
def test_contact_network_kept(lost, seeds, expect):
    ct = cl.contact_table(sweep_records(lost, seeds))
    t = rows(cl.network_kept(ct, cl.Tolerances()))
    x = row(t, "contact_network_kept_mu0.5_kv100")
    worst = [round(lost * (1 + JITTER[s]) * 400) / 400 for s in seeds]
    assert x["value"] == pytest.approx(np.mean(worst))
    assert x["tolerance"] == 0.1 and x["verdict"] == expect
    made = row(t, "contact_network_made_mu0.5_kv100")
    assert made["value"] == pytest.approx(np.mean([round(lost * (1 + JITTER[s]) * 200) / 400
                                                   for s in seeds]))


@pytest.mark.parametrize("lost, expect", [(0.4, "holds"), (0.01, "fails")])
def test_contact_network_control_under_divergence(lost, expect):
    exps = []
    for s in SEEDS:
        for o in ("x", "y"):
            share = lost * (1 + JITTER[s])
            first, last = network(400, int(round(share * 400)), 0, s)
            exps.append(with_records(experiment(-2.0, o, s, kv=2000.0), first, last))
    t = rows(cl.network_control(cl.contact_table(exps), cl.Tolerances()))
    x = row(t, "contact_network_changes_under_divergence_ratio-2")
    assert x["value"] == pytest.approx(np.mean([round(lost * (1 + JITTER[s]) * 400) / 400
                                                for s in SEEDS]))
    assert x["reference"] == 0.1 and x["verdict"] == expect


def test_network_rows_without_records():
    t = rows(cl.network_kept(cl.contact_table([experiment(-1.0, "x", 1)]), cl.Tolerances())
             + cl.network_control(cl.contact_table([]), cl.Tolerances())
             + cl.failing_by_orientation(cl.contact_table([])))
    assert (t["verdict"] == "not resolved").all() and len(t) == 4


def oriented(angles_deg, failing, orientation):
    """Contacts with normals at ``angles_deg`` from the minor (variable-rate) axis, failing
    where ``failing``: the minor axis is y for orientation x, x for y."""
    a = np.radians(np.asarray(angles_deg, float))
    along, across = np.cos(a), np.sin(a)
    normal = np.stack([across, along] if orientation == "x" else [along, across], axis=1)
    pairs = np.array([(k, k + 1) for k in range(len(a))], np.int32)
    return pairs, normal, np.where(failing, PSTAR, 0.3 * PSTAR)


def test_count_by_orientation_against_the_angles():
    angles = np.array([0.0, 10.0, 29.9, 30.1, 45.0, 59.0, 61.0, 80.0, 90.0])
    failing = np.array([1, 0, 1, 0, 1, 1, 0, 0, 1], bool)
    for o in ("x", "y"):
        _, normal, fn = oriented(angles, failing, o)
        assert np.allclose(minor_axis_angle(normal, o), angles)
        contacts, fail = cl.count_by_orientation(normal, fn, PSTAR, o, 3)
        assert contacts.tolist() == [3, 3, 3] and fail.tolist() == [2, 2, 1]


def uniaxial_records(extra_bin, seeds=SEEDS, bins=3):
    """Ratio 0, kv 25 and 2000: 90 contacts, 30 per bin of 30 degrees, 6 failing per bin at
    kv 25; at kv 2000 ``extra`` more failing in bin ``extra_bin`` and 1 more in the others
    (per seed extra = 12 + seed)."""
    exps, expect = [], {}
    for s in seeds:
        for kv in (25.0, 2000.0):
            for o in ("x", "y"):
                angles = np.concatenate([np.linspace(k * 30 + 1, k * 30 + 29, 30) for k in range(3)])
                fail = np.zeros(90, bool)
                for k in range(3):
                    n = 6 + (0 if kv == 25.0 else (12 + s if k == extra_bin else 1))
                    fail[k * 30:k * 30 + n] = True
                first = last = oriented(angles, fail, o)
                exps.append(with_records(experiment(0.0, o, s, kv=kv), first, last))
        expect[s] = [((12 + s) if k == extra_bin else 1) / 90 for k in range(bins)]
    return exps, expect


@pytest.mark.parametrize("extra_bin, expect", [(0, "holds"), (2, "fails")])
def test_failing_rise_primarily_along_the_minor_axis(extra_bin, expect):
    exps, change = uniaxial_records(extra_bin)
    t = rows(cl.failing_by_orientation(cl.contact_table(exps, bins=3)))
    tag = "mu0.5_kv25_2000"
    for k, label in enumerate(("minor0_30", "minor30_60", "minor60_90")):
        x = row(t, f"failing_rise_by_orientation_{tag}_{label}")
        assert x["value"] == pytest.approx(np.mean([change[s][k] for s in SEEDS]))
        assert x["verdict"] == "holds" and x["number"] == 17
    for k, label in ((1, "minor30_60"), (2, "minor60_90")):
        x = row(t, f"failing_rise_primarily_minor_axis_{tag}_vs_{label}")
        assert x["value"] == pytest.approx(np.mean([change[s][0] - change[s][k] for s in SEEDS]))
        assert x["verdict"] == (expect if k == 2 or expect == "holds" else "not resolved")
        # the bin's own failing fraction: 30 contacts in every bin, so the change is extra / 30
        own = row(t, f"failing_rise_primarily_minor_axis_own_{tag}_vs_{label}")
        assert own["value"] == pytest.approx(np.mean([(change[s][0] - change[s][k]) * 90 / 30
                                                      for s in SEEDS]))
        assert own["verdict"] == x["verdict"]


# --------------------------------------------------------------------------------------
# claims 15-16: the shape apart from the size
# --------------------------------------------------------------------------------------

def ellipse_curves(set_name, key, shapes):
    """Per curve value, points on a Hibler ellipse of (P, e) = ``shapes[value]`` at RATIOS
    (normal-flow points), scaled per seed (a pure size change) with a small jitter of the
    shape."""
    def curve(P, e):
        c, v = an.hibler_ellipse_point(P, e, np.array(RATIOS))
        pts = dict(zip(RATIOS, zip(c, v)))

        def f(s, o, r):
            cc, vv = pts[r]
            mid, half = (cc + vv) / 2, (cc - vv) / 2 * (1 + 0.01 * JITTER[s])
            return {"sigma_c": SCALE[s] * (mid + half), "sigma_v": SCALE[s] * (mid - half)}
        return f
    return yield_curves(set_name, key, {k: curve(*pe) for k, pe in shapes.items()}, RATIOS)


def scaled_distance(a, b):
    """The rms difference of two Hibler ellipses' q(p) over P, q / P = sqrt(1 - (2x - 1)^2) / (2e)
    at x = p / P, over the range of x both point sets cover (their pure-shear ends to the
    isotropic point 1), analytic (the code joins the points by straight lines)."""
    def x_end(P, e):
        c, v = an.hibler_ellipse_point(P, e, np.array(RATIOS))
        return ((c + v) / 2 / P).min()
    x = np.linspace(max(x_end(*a), x_end(*b)), 1.0, 401)
    arc = np.sqrt(np.clip(1 - (2 * x - 1) ** 2, 0, None))
    return math.sqrt(np.mean((arc / (2 * a[1]) - arc / (2 * b[1])) ** 2))


@pytest.mark.parametrize("es, expect", [((2.0, 2.03, 2.06), "holds"), ((1.5, 2.1, 2.8), "fails")])
def test_shapes_similar_across_mu_while_the_size_increases(es, expect):
    shapes = {0.1: (10.0, es[0]), 0.5: (15.0, es[1]), 1.0: (20.0, es[2])}
    t = rows(cl.similar_across_mu(ellipse_curves("friction", "mu", shapes), cl.Tolerances()))
    for a, b in ((0.1, 0.5), (0.1, 1.0), (0.5, 1.0)):
        tag = f"mu{a:g}_{b:g}"
        e = row(t, f"shape_similar_aspect_ratio_{tag}")
        assert e["value"] == pytest.approx(shapes[b][1] - shapes[a][1], abs=0.02)
        d = row(t, f"shape_similar_distance_{tag}")
        assert d["value"] == pytest.approx(scaled_distance(shapes[a], shapes[b]), abs=0.005)
        assert d["tolerance"] == 0.02 and e["tolerance"] == 0.2 and e["direction"] == "within"
        if expect == "fails" and (a, b) != (0.1, 0.5):
            assert e["verdict"] == "fails" and d["verdict"] == "fails"
        elif expect == "holds":
            assert e["verdict"] == "holds" and d["verdict"] == "holds"
        # the size: P per seed is SCALE[s] * P of the curve
        P = row(t, f"size_increases_with_friction_{tag}")
        assert P["value"] == pytest.approx(np.mean([SCALE[s] * (shapes[b][0] - shapes[a][0])
                                                    for s in SEEDS]), rel=1e-6)
        assert P["verdict"] == "holds"


@pytest.mark.parametrize("es, expect", [((1.5, 2.1, 2.8), "holds"), ((2.0, 2.0, 2.0), "fails")])
def test_kv_changes_the_shape(es, expect):
    shapes = {25.0: (20.0, es[0]), 100.0: (21.0, es[1]), 2000.0: (22.0, es[2])}
    t = rows(cl.kv_changes_shape(ellipse_curves("damping", "kv", shapes), cl.Tolerances()))
    for a, b in ((25, 100), (100, 2000), (25, 2000)):
        e = row(t, f"kv_changes_shape_aspect_ratio_kv{a}_{b}")
        assert e["value"] == pytest.approx(abs(shapes[b][1] - shapes[a][1]), abs=0.02)
        assert e["reference"] == 0.2 and e["direction"] == "increase"
        d = row(t, f"kv_changes_shape_distance_kv{a}_{b}")
        assert d["value"] == pytest.approx(scaled_distance(shapes[a], shapes[b]), abs=0.005)
        assert e["verdict"] == expect and d["verdict"] == expect


def test_the_shape_distance_ignores_where_a_ratio_lands():
    """Two point sets on one curve at different places along it (kv moves the points along
    the curve): distance 0 over their common range; a curve scaled in q by 1.2: the rms of
    0.2 q over that range."""
    x = np.linspace(0.5, 1.0, 9)
    q = np.sqrt(1 - (2 * x - 1) ** 2) / 4
    y = np.linspace(0.55, 1.0, 6)  # other points of the same curve
    qy = np.sqrt(1 - (2 * y - 1) ** 2) / 4
    d = cl.curve_distance(x + q, x - q, y + qy, y - qy)
    assert d == pytest.approx(0.0, abs=0.01)  # the chords of two point sets differ a little
    d = cl.curve_distance(x + q, x - q, x + 1.2 * q, x - 1.2 * q)
    grid = np.linspace(0.5, 1.0, GRID)
    assert d == pytest.approx(math.sqrt(np.mean((0.2 * np.interp(grid, x, q)) ** 2)), rel=1e-9)
    assert math.isnan(cl.curve_distance(x[:3] + q[:3], x[:3] - q[:3], x[6:] + q[6:], x[6:] - q[6:]))


def test_shape_rows_with_one_curve():
    one = ellipse_curves("friction", "mu", {0.5: (15.0, 2.0)})
    t = rows(cl.similar_across_mu(one, cl.Tolerances()) + cl.kv_changes_shape(None, cl.Tolerances()))
    assert (t["verdict"] == "not resolved").all() and len(t) == 5
