"""The model-sensitivity study (floedem.studies.sensitivity): the snapshot stress of eq. (8) with both
stress arms, the averaging windows, the moment of inertia reaching the kernel, the table."""

import dataclasses
import logging
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

import kernel_samples as ks
from floedem import Phase, run_phase, time_step
from floedem.studies import sensitivity as sens
from floedem.analysis import yield_point
from floedem.runs.experiment import Experiment, run_experiment, snapshot

ROOT = Path(__file__).resolve().parents[1]
PSTAR, D = 0.00625, ks.MEAN_D
SQRT3 = math.sqrt(3.0)


# --------------------------------------------------------------------------------------
# snapshot stress, eq. (8)
# --------------------------------------------------------------------------------------


def hexagonal_snapshot(nx, ny, a, d, fn, ft):
    """A contact-network snapshot of the hexagonal packing (tests/kernel_samples.hexagonal):
    every pair closer than d (the six nearest neighbours, by brute force over the minimum
    image) carries normal force ``fn`` and tangential force ``ft``."""
    state = ks.hexagonal(nx, ny, a, d)
    x, cell = state.x, state.cell
    i, j = np.triu_indices(state.n, 1)
    s = x[j] - x[i]
    s -= cell * np.round(s / cell)
    dist = np.hypot(s[:, 0], s[:, 1])
    touching = dist < d
    i, j, s, dist = i[touching], j[touching], s[touching], dist[touching]
    normal = s / dist[:, None]
    c = i.size
    return xr.Dataset({
        "x": (("disk", "axis"), x), "radius": (("disk",), state.radius),
        "cell": (("axis",), cell),
        "pairs": (("contact", "pair_end"), np.stack([i, j], axis=1).astype(np.int32)),
        "point": (("contact", "axis"), x[i] + 0.5 * s),
        "normal": (("contact", "axis"), normal),
        "fn": (("contact",), np.full(c, fn)), "ft": (("contact",), np.full(c, ft)),
    })


@pytest.mark.parametrize("nx,ny", [(4, 4), (6, 8)])
@pytest.mark.parametrize("spacing", [0.9, 0.97, 0.999])
def test_snapshot_stress_of_a_hexagonal_packing(nx, ny, spacing):
    """3N contacts in directions 0, 60, 120 degrees, cell area N sqrt(3)/2 a^2, arm L per
    contact: sigma_n = 3 L fn / (sqrt(3)/2 a^2) <n n> with <n n> = I/2, so
    sigma_xx = sigma_yy = sqrt(3) fn L / a^2; and <n_x t_y> = 1/2, <n_y t_x> = -1/2,
    <n_x t_x> = <n_y t_y> = 0, so sigma_t = sqrt(3) ft L / a^2 [[0, 1], [-1, 0]].
    Radius arm: L = r_i + r_j = d; branch vector: L = a."""
    a, ft = spacing * D, 0.3 * PSTAR
    snap = hexagonal_snapshot(nx, ny, a, D, PSTAR, ft)
    assert snap.sizes["contact"] == 3 * nx * ny
    for arm, length in (("radius", D), ("branch", a)):
        normal, tangential = sens.snapshot_stress(snap, arm)
        want = SQRT3 * PSTAR * length / a**2
        np.testing.assert_allclose(normal, want * np.eye(2), rtol=1e-12, atol=1e-12 * want)
        want_t = SQRT3 * ft * length / a**2
        np.testing.assert_allclose(tangential, want_t * np.array([[0.0, 1.0], [-1.0, 0.0]]),
                                   rtol=1e-12, atol=1e-12 * want_t)


def test_snapshot_stress_refuses_a_bad_arm_or_inconsistent_normals():
    snap = hexagonal_snapshot(4, 4, 0.95 * D, D, PSTAR, 0.0)
    with pytest.raises(ValueError, match="arm"):
        sens.snapshot_stress(snap, "centre")
    bad = snap.copy(deep=True)
    bad["normal"].values[0] = -bad["normal"].values[0]
    with pytest.raises(ValueError, match="normals"):
        sens.snapshot_stress(bad, "branch")


def test_radius_arm_snapshot_is_the_kernels_instantaneous_stress(small_stages):
    """With intervals of one step the kernel's interval average is the stress of that step:
    the radius-arm snapshot stress reproduces it to round-off; the branch arm is smaller by
    the overlaps."""
    sample = small_stages["relax"]
    dt = 1e-6  # below the stable step, so one step per interval
    exp = Experiment(e_v=-0.02, duration=6 * dt, interval=dt, snapshot_times=(2 * dt, 4 * dt))
    ds = run_experiment(sample, exp)
    assert ds.attrs["interval_steps"] == 1
    for k, step in enumerate((2, 4)):
        snap = snapshot(ds, k)
        normal, tangential = sens.snapshot_stress(snap, "radius")
        scale = np.abs(ds["stress_normal"].values[step]).max()
        for got, name in ((normal, "stress_normal"), (tangential, "stress_tangential")):
            np.testing.assert_allclose(got, ds[name].values[step], rtol=0, atol=1e-12 * scale)
        assert np.abs(tangential).max() > 1e-3 * scale  # the sample's friction history
        bn, _ = sens.snapshot_stress(snap, "branch")
        ratio = np.trace(bn) / np.trace(normal)
        # a contact's arm shrinks by its overlap over r_i + r_j >= 0.7 <d> (eq. 9)
        assert 1 - sample.attrs["overlap_max"] / 0.7 < ratio < 1


def test_snapshots_leave_the_run_unchanged(small_stages):
    exp = Experiment(e_v=-0.02, duration=0.006, interval=0.002)
    plain = run_experiment(small_stages["relax"], exp)
    times = sens.snapshot_times(exp, 2)
    assert times == pytest.approx((0.0025, 0.0035, 0.0045, 0.0055))
    snapped = run_experiment(small_stages["relax"], dataclasses.replace(exp, snapshot_times=times))
    for name in ("stress", "stress_normal", "stress_tangential", "coordination"):
        assert np.array_equal(plain[name].values, snapped[name].values), name


# --------------------------------------------------------------------------------------
# averaging windows
# --------------------------------------------------------------------------------------


def synthetic_runs(c_normal, v_normal, c_tang, v_tang, orientations=("x", "y"), seeds=(1,),
                   interval=0.02):
    """A run_variant-like dataset whose tensors are diagonal: on the e_c axis c_*, on the
    other v_*, given as arrays (seed, orientation, interval)."""
    c_normal, v_normal, c_tang, v_tang = map(np.asarray, (c_normal, v_normal, c_tang, v_tang))
    shape = c_normal.shape + (2, 2)
    parts = {}
    for name, c, v in (("stress_normal", c_normal, v_normal),
                       ("stress_tangential", c_tang, v_tang)):
        t = np.zeros(shape)
        for b, o in enumerate(orientations):
            ax_c = 0 if o == "x" else 1
            t[:, b, :, ax_c, ax_c] = c[:, b]
            t[:, b, :, 1 - ax_c, 1 - ax_c] = v[:, b]
        parts[name] = t
    n = shape[2]
    dims = ("seed", "orientation", "interval", "i", "j")
    return xr.Dataset({
        "time": (("interval",), interval * np.arange(1, n + 1)),
        "stress": (dims, parts["stress_normal"] + parts["stress_tangential"]),
        "stress_normal": (dims, parts["stress_normal"]),
        "stress_tangential": (dims, parts["stress_tangential"]),
    }, coords={"seed": list(seeds), "orientation": list(orientations), "i": ["x", "y"],
               "j": ["x", "y"]}, attrs={"interval": interval})


# the windows' intervals, written out by hand
WINDOW_INTERVALS = {
    5: dict(after_first=[1, 2, 3, 4], all=[0, 1, 2, 3, 4], last=[4], second_half=[3, 4]),
    4: dict(after_first=[1, 2, 3], all=[0, 1, 2, 3], last=[3], second_half=[2, 3]),
    1: dict(after_first=[0], all=[0], last=[0], second_half=[0]),
}


@pytest.mark.parametrize("n", sorted(WINDOW_INTERVALS))
@pytest.mark.parametrize("window", sorted(sens.WINDOWS))
def test_windows_average_the_intervals_they_name(n, window):
    rng = np.random.default_rng(n)
    c_n, c_t = rng.uniform(5, 9, (1, 2, n)), rng.uniform(0.5, 1.5, (1, 2, n))
    v_n, v_t = rng.uniform(0, 2, (1, 2, n)), rng.uniform(-0.5, 0.3, (1, 2, n))
    ds = synthetic_runs(c_n, v_n, c_t, v_t)
    sel = WINDOW_INTERVALS[n][window]
    got = sens.window_point(ds, window)
    want_n = 0.5 * (c_n[..., sel].mean(-1) - v_n[..., sel].mean(-1))
    want_t = 0.5 * (c_t[..., sel].mean(-1) - v_t[..., sel].mean(-1))
    np.testing.assert_allclose(got["normal"], want_n, rtol=1e-13)
    np.testing.assert_allclose(got["tangential"], want_t, rtol=1e-13)
    np.testing.assert_allclose(got["total"], want_n + want_t, rtol=1e-13)


def test_default_window_is_the_yield_point():
    rng = np.random.default_rng(7)
    ds = synthetic_runs(*(rng.uniform(1, 3, (1, 2, 5)) * s for s in (3, 1, 0.5, 0.1)))
    got = sens.window_point(ds)
    for b, o in enumerate(("x", "y")):
        one = ds.isel(seed=0, orientation=b).drop_vars(["seed", "orientation"])
        one.attrs.update(orientation=o)
        yp = yield_point(one)
        assert got["total"][0, b] == pytest.approx(yp["sigma_dev"], rel=1e-13)
        assert got["normal"][0, b] == pytest.approx(yp["sigma_dev_normal"], rel=1e-13)
        assert got["tangential"][0, b] == pytest.approx(yp["sigma_dev_tangential"], rel=1e-13)
        # one experiment's dataset gives the same
        assert sens.window_point(one, "last")["total"][0, 0] == pytest.approx(
            sens.window_point(ds, "last")["total"][0, b], rel=1e-15)


def test_unknown_window_is_refused():
    with pytest.raises(ValueError, match="middle"):
        sens.window_point(synthetic_runs(*np.ones((4, 1, 2, 3))), "middle")


# --------------------------------------------------------------------------------------
# moment of inertia
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("factor", [0.5, 1.0, 2.0])
def test_inertia_change_reaches_the_kernel(factor):
    """Two overlapping disks, the first spinning at w0, elastic normal force, no other motion.
    The first step's tangential relative speed is Ut = -w0 r (eq. 6), so Ft = ks dt w0 r
    (below the Coulomb cap) and each disk p turns by dt (-r_p Ft) / I_p:
    w_1 = w0 (1 - ks dt^2 r^2 / I_1), w_2 = -ks dt^2 w0 r^2 / I_2, with I = factor m r^2 / 2."""
    r, w0, dt, kn, kspring = 0.025, 3.0, 1e-7, 2.5e5, 2.5e5
    state = ks.two_disks(2 * r * 0.99, r=(r, r))
    state.omega = np.array([w0, 0.0])
    scaled = sens.scaled_inertia(state, factor)
    assert np.array_equal(scaled.inertia, factor * state.inertia)
    assert np.array_equal(state.inertia, 0.5 * state.mass * r**2)  # the original is untouched
    phase = Phase(law="elastic", duration=dt, interval=dt, kn=kn, ks=kspring, mu=1.0)
    assert time_step(scaled, phase) == time_step(state, phase)  # eq. (10) does not see I
    out, res = run_phase(scaled, phase)
    assert res.dt == dt and res.steps == 1
    inertia = factor * 0.5 * state.mass[0] * r**2
    assert kspring * dt * w0 * r < kn * 0.02 * r  # below the Coulomb cap mu Fn
    turn = kspring * dt**2 * r**2 / inertia
    want = np.array([w0 * (1 - turn), -turn * w0])
    np.testing.assert_allclose(out.omega, want, rtol=1e-12)


def test_bad_inertia_factor():
    state = ks.two_disks(0.049)
    for bad in (0.0, -1.0, math.inf, "2"):
        with pytest.raises(ValueError, match="inertia factor"):
            sens.scaled_inertia(state, bad)


def test_run_variant_scales_the_inertia_and_keeps_the_default(small_stages, caplog):
    sample = small_stages["relax"]
    exp = Experiment(e_v=-0.02, duration=0.006, interval=0.002)
    with caplog.at_level(logging.INFO, logger="floedem.studies.sensitivity"):
        base = sens.run_variant({1: sample}, exp)
    assert [r.getMessage().split(":")[0] for r in caplog.records] == \
        ["seed 1, orientation x", "seed 1, orientation y"]
    heavy = sens.run_variant({1: sample}, exp, inertia_factor=2.0)
    for b, o in enumerate(("x", "y")):
        ref = run_experiment(sample, dataclasses.replace(exp, orientation=o))
        assert np.array_equal(base["stress"].values[0, b], ref["stress"].values)
        assert not np.array_equal(heavy["stress"].values[0, b], ref["stress"].values)
    assert heavy.attrs["inertia_factor"] == 2.0 and base.attrs["inertia_factor"] == 1.0
    assert np.array_equal(sample.state.inertia, 0.5 * sample.state.mass * sample.state.radius**2)


# --------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------

SEEDS = (1, 2, 3)


def variant_dataset(c_n, v_n, c_t, v_t, n_disks=1000, snapshots=None):
    """A run_variant-like dataset for summarize (3 seeds x 2 orientations, 3 intervals)."""
    ds = synthetic_runs(c_n, v_n, c_t, v_t, seeds=SEEDS)
    ds["sample_area_fraction"] = (("seed",), np.array([0.90, 0.91, 0.92]))
    ds["sample_coordination"] = (("seed",), np.array([4.2, 4.3, 4.4]))
    ds.attrs.update(pstar=PSTAR, prep_stop_pressure=0.06, n_disks=n_disks, kernel_hash="k",
                    mu=0.5, kv=100.0, e_c=0.02, e_v=-0.02, duration=0.06, interval=0.02,
                    safety_factor=0.2)
    if snapshots is not None:
        ds = ds.merge(snapshots)
    return ds


def test_table_columns_and_values():
    """Paired rows: the change is the mean of the per-seed differences (orientations averaged
    first), its standard error the standard deviation over seeds / sqrt(3); the N row is
    unpaired: difference of means, standard errors added in quadrature; the stress-arm row is
    the default times the branch/radius ratio of the snapshot means."""
    rng = np.random.default_rng(3)
    shape = (3, 2, 3)
    base = [rng.uniform(lo, hi, shape) * PSTAR for lo, hi in ((6, 8), (0, 1), (1, 2), (-0.5, 0))]
    other = [b + rng.normal(0.1, 0.05, shape) * PSTAR for b in base]
    bigger = [b * 1.2 for b in base]
    # snapshot tensors: radius arm R, branch arm R scaled per part by known factors
    n_snap = 4
    r_n = rng.uniform(1, 2, (3, 2, n_snap)) * PSTAR
    f_n, f_t = 0.95, 0.9
    snap_n = np.zeros((3, 2, 2, n_snap, 2, 2))
    snap_t = np.zeros_like(snap_n)
    for b in range(2):  # orientation x puts e_c on x, y on y: sigma_c - sigma_v = +2 r_n
        c = 0 if b == 0 else 1
        for a, (fn_, ft_) in enumerate(((1.0, 1.0), (f_n, f_t))):
            snap_n[:, b, a, :, c, c] = 3 * r_n[:, b] * fn_
            snap_n[:, b, a, :, 1 - c, 1 - c] = r_n[:, b] * fn_
            snap_t[:, b, a, :, c, c] = 0.2 * r_n[:, b] * ft_
    dims = ("seed", "orientation", "arm", "snapshot", "i", "j")
    snaps = xr.Dataset({"snapshot_stress_normal": (dims, snap_n),
                        "snapshot_stress_tangential": (dims, snap_t),
                        "snapshot_interval": (("snapshot",), np.array([1, 1, 2, 2]))},
                       coords={"arm": ["radius", "branch"], "snapshot": np.arange(n_snap)})
    variants = {"default": variant_dataset(*base, snapshots=snaps),
                "inertia_factor=2": variant_dataset(*other),
                "n_disks=2000": variant_dataset(*bigger, n_disks=2000)}
    table, per_run = sens.summarize(variants, windows=("last",))
    assert tuple(table.columns) == sens.TABLE_COLUMNS
    assert list(table.variant) == ["default", "stress_arm=branch", "window=last",
                                   "inertia_factor=2", "n_disks=2000"]
    row = table.set_index("variant")

    def dev(parts, sel=slice(1, None)):  # (seed, orientation) sigma1' parts, P*/m^2
        c_n, v_n, c_t, v_t = (p[..., sel].mean(-1) / PSTAR for p in parts)
        return dict(normal=0.5 * (c_n - v_n), tangential=0.5 * (c_t - v_t))

    def se(a):
        return a.std(ddof=1) / math.sqrt(3)

    def close(variant, column, want):
        assert row.loc[variant, column] == pytest.approx(want, rel=1e-12), (variant, column)

    d0, d1, d2 = dev(base), dev(other), dev(bigger)
    for p in ("normal", "tangential"):
        seed0 = d0[p].mean(1)  # orientations first
        close("default", f"sigma1_dev_{p}", seed0.mean())
        close("default", f"sigma1_dev_{p}_se", se(seed0))
        diff = d1[p].mean(1) - seed0
        close("inertia_factor=2", f"delta_{p}", diff.mean())
        close("inertia_factor=2", f"delta_{p}_se", se(diff))
        s2 = d2[p].mean(1)
        close("n_disks=2000", f"delta_{p}", s2.mean() - seed0.mean())
        close("n_disks=2000", f"delta_{p}_se", math.hypot(se(s2), se(seed0)))
        last = dev(base, sel=[2])[p].mean(1)
        close("window=last", f"delta_{p}", (last - seed0).mean())
    factor = dict(normal=f_n, tangential=f_t)
    for p in ("normal", "tangential"):
        assert row.loc["stress_arm=branch", f"sigma1_dev_{p}"] == pytest.approx(
            factor[p] * row.loc["default", f"sigma1_dev_{p}"], rel=1e-12)
        np.testing.assert_allclose(per_run[f"arm_ratio_{p}"].values, factor[p], rtol=1e-12)
    assert row.loc["default", "delta_total"] == 0.0
    assert bool(row.loc["inertia_factor=2", "paired"])
    assert not bool(row.loc["n_disks=2000", "paired"])
    assert row.loc["n_disks=2000", "n_disks"] == 2000
    assert (row["n_runs"] == 6).all() and (row["n_seeds"] == 3).all()
    assert row.loc["stress_arm=branch", "method"].startswith("snapshot estimate")
    assert row.loc["window=last", "setting"] == "last (0.04-0.06 s)"
    assert row.loc["default", "setting"].startswith("radius arm, I = m r^2/2, intervals after "
                                                    "the first (0.02-0.06 s)")
    for name in ("sigma_dev_normal", "sigma_dev_tangential", "sigma_dev_total"):
        assert per_run[name].dims == ("variant", "seed", "orientation")
        assert per_run[name].attrs["units"] == "N m-1"
    assert per_run.attrs["kernel_hash"]


def test_summarize_needs_the_default_and_matching_seeds():
    one = variant_dataset(*np.ones((4, 3, 2, 3)))
    with pytest.raises(ValueError, match="default"):
        sens.summarize({"inertia_factor=2": one}, stress_arm=False)
    with pytest.raises(ValueError, match="snapshots"):
        sens.summarize({"default": one})
    other = one.isel(seed=[0, 1])
    with pytest.raises(ValueError, match="seeds"):
        sens.summarize({"default": one, "inertia_factor=2": other}, stress_arm=False)


def test_the_products_record_the_variant_files_they_were_made_from(tmp_path):
    from floedem.data import digests, io

    rng = np.random.default_rng(5)
    base = [rng.uniform(1, 2, (3, 2, 3)) * PSTAR for _ in range(4)]
    paths = []
    for name, parts in (("default", base), ("inertia_factor=2", [b * 1.1 for b in base])):
        paths.append(io.write_atomic(variant_dataset(*parts), tmp_path / f"{name}.nc"))
    variants = {p.stem: io.open_dataset(p) for p in paths}
    table, per_run = sens.summarize(variants, stress_arm=False)
    csv, nc = tmp_path / "model_sensitivity.csv", tmp_path / "model_sensitivity.nc"
    sens.write(table, per_run, csv, nc, inputs=paths)
    io.record_inputs([csv, nc], paths)
    assert sorted(line.split(" ", 1)[1] for line in digests.header(nc)[1].splitlines()) == \
        sorted(str(p) for p in paths)
    io.check_inputs([nc, csv])  # as made
    io.write_atomic(variant_dataset(*[b * 1.2 for b in base]), paths[1])  # a variant rerun
    for product in (nc, csv):
        with pytest.raises(io.ChangedInputError, match="inertia_factor=2.nc, which changed"):
            io.check_inputs([product])


# --------------------------------------------------------------------------------------
# configuration
# --------------------------------------------------------------------------------------


def test_config_sections_give_the_variants():
    for path, want in (("config/config.yaml", ["default", "inertia_factor=0.5",
                                                "inertia_factor=2", "stop_pressure_factor=0.8",
                                                "stop_pressure_factor=1.2", "n_disks=500",
                                                "n_disks=2000"]),
                       ("config/quick.yaml", ["default", "inertia_factor=2",
                                              "stop_pressure_factor=1.2", "n_disks=400"])):
        cfg = yaml.safe_load((ROOT / path).read_text())["sensitivity"]
        assert sens.Sensitivity.from_config(cfg).variants() == want
        for name in want:
            key, value = sens.parse_variant(name)
            assert (key == "default") == (value is None)


@pytest.mark.parametrize("change, message", [
    (dict(window=["after_first"]), "window"), (dict(window=["middle"]), "middle"),
    (dict(inertia_factor=[0.0]), "inertia_factor"),
    (dict(stop_pressure_factor=[-1]), "stop_pressure_factor"),
    (dict(n_disks=[1]), "n_disks"), (dict(snapshots_per_interval=0), "snapshots_per_interval"),
    (dict(kv=0), "kv"), (dict(colour="red"), "colour"),
])
def test_bad_config_is_refused_naming_the_key(change, message):
    with pytest.raises(ValueError, match=message):
        sens.Sensitivity.from_config({**dataclasses.asdict(sens.Sensitivity()), **change})


@pytest.mark.parametrize("name", ["inertia=2", "n_disks", "n_disks=many", "window=last"])
def test_unknown_variant_names_are_refused(name):
    with pytest.raises(ValueError, match="variant"):
        sens.parse_variant(name)


# Derivation: the default and inertia variants start from the workflow's mu = 0.5 samples at
# N = preparation.n_disks, each N variant from its own, every seed, 3 stages each; the
# stop-criterion variants prepare theirs in memory. Full: N = 1000, 500, 2000 x 3 seeds x 3
# stages = 27; variants 1 + 2 + 2 + 2 = 7. Quick (1 seed, N = 200): N = 200, 400 x 3 = 6; 4.
# The readings (the default reading and each of sensitivity.readings) run the friction set
# from the programme's samples: the relaxations of mu = 0.1 and 1.0 at N = preparation.n_disks
# besides, per seed (full: 6 more, 6 reading jobs; quick: 2, 2); each recalibrated reading
# (full: 2) adds its calibration and its friction set from samples made in memory.
@pytest.mark.parametrize("args, plan", [
    ((), dict(prepare_fill=9, prepare_compact=9, prepare_relax=15, sensitivity_variant=7,
              sensitivity_reading=8, reading_calibration=2, model_sensitivity=1,
              sensitivity=1)),
    (("--configfile", "config/quick.yaml"),
     dict(prepare_fill=2, prepare_compact=2, prepare_relax=4, sensitivity_variant=4,
          sensitivity_reading=2, model_sensitivity=1, sensitivity=1)),
])
def test_dry_run_plans_the_study(tmp_path, args, plan):
    from test_workflow import copy_workflow, planned_jobs

    copy_workflow(tmp_path)
    counts = planned_jobs(tmp_path, "sensitivity", *args)
    assert counts.pop("total") == sum(plan.values())
    assert counts == plan
