"""Flagged experiments (floedem.runs.flags): refused by default with one error that lists them and
names the setting that fixes them; with the opt-in carried into the yield curves, the tables
and the figures, marked. Synthetic experiments in the runner's layout, flagged by hand, so
the expected marks are known by construction."""

import re
import warnings

import numpy as np
import pandas as pd
import pytest

from floedem import analysis as an
from floedem.runs import flags
from floedem.data import variables
from yield_data import PSTAR, ellipse_set, make_experiment

TIMING = [{"kv": 25, "duration": 0.1, "interval": 0.02, "safety_factor": 0.3},
          {"kv": 100, "duration": 0.1, "interval": 0.02, "safety_factor": 0.2},
          {"kv": 2000, "duration": 0.03, "interval": 0.002, "safety_factor": 5.0}]


def flag(ds, chatter=None, safety_factor=None):
    """Flag an experiment as run_experiment would: a chatter statistic above the threshold
    (the largest chatter_fraction after the first interval) and/or a safety factor above 1."""
    ds = ds.copy(deep=True)
    ds.attrs.setdefault("chatter_flagged", 0)
    ds.attrs.setdefault("above_stable_limit", 0)
    if chatter is not None:
        ds["chatter_fraction"].values[1:] = chatter
        ds.attrs["chatter_flagged"] = 1
    if safety_factor is not None:
        ds.attrs["safety_factor"] = safety_factor
        ds.attrs["above_stable_limit"] = int(safety_factor > 1)
    return ds


def damping_runs():
    """The damping set, kv = 25, 100, 2000 on one ellipse; at kv = 2000 the pure-shear runs
    of seed 1 (both orientations) and the isotropic run of seed 0, orientation y, flagged."""
    runs = []
    for kv in (25.0, 100.0, 2000.0):
        runs += ellipse_set(10.0, 2.0, kv=kv, seeds=(0, 1), set_name="damping",
                            ratios=(1.0, 0.0, -1.0))
    out, expected = [], set()
    for ds in runs:
        a = ds.attrs
        key = (a["kv"], a["ratio"], a["seed"], a["orientation"])
        if key in ((2000.0, -1.0, 1, "x"), (2000.0, -1.0, 1, "y")):
            ds = flag(ds, chatter=0.0123, safety_factor=5.0)
        elif key == (2000.0, 1.0, 0, "y"):
            ds = flag(ds, chatter=0.0045, safety_factor=0.9)
        else:
            ds = flag(ds)
        if ds.attrs["chatter_flagged"] or ds.attrs["above_stable_limit"]:
            expected.add(key)
        out.append(ds)
    return out, expected


def write(runs, folder):
    paths = []
    for ds in runs:
        a = ds.attrs
        p = folder / f"kv{a['kv']:g}_ev{a['e_v']:g}_{a['orientation']}_seed{a['seed']}.nc"
        ds.to_netcdf(p)
        paths.append(p)
    return paths


def test_the_implicit_rule_reads_the_half_step_check_not_the_slip_flag():
    implicit = dict(scheme="implicit", step_check=1, chatter_flagged=0, above_stable_limit=0)
    # the half-step check ran: it decides, and slip reversals alone do not flag
    assert not flags.is_flagged({**implicit, "slip_flagged": 1, "step_check_flagged": 0})
    assert flags.is_flagged({**implicit, "slip_flagged": 0, "step_check_flagged": 1})
    assert flags.is_flagged({**implicit, "above_stable_limit": 1, "step_check_flagged": 0})
    # without the check, the slip flag is the implicit scheme's sign (as chatter is the
    # explicit one's)
    assert flags.is_flagged({**implicit, "step_check": 0, "slip_flagged": 1})
    assert not flags.is_flagged({**implicit, "step_check": 0, "slip_flagged": 0})
    # the explicit rule is unchanged
    explicit = dict(step_check=1, step_check_flagged=0, chatter_flagged=1, above_stable_limit=0)
    assert not flags.is_flagged(explicit)
    assert flags.is_flagged({**explicit, "step_check": 0})
    assert flags.is_flagged({**explicit, "step_check_flagged": 1})
    run = flags.FlaggedRun("x.nc", 2000.0, -1.0, "x", 1, 0.8, 0.0, slip_flagged=1,
                           step_checked=1)
    assert not run.flagged and "slip" not in run.describe()
    run = flags.FlaggedRun("x.nc", 2000.0, -1.0, "x", 1, 0.8, 0.0, slip_flagged=1)
    assert run.flagged and "slip_flagged = 1" in run.describe()


def test_an_experiment_is_flagged_by_either_flag():
    ds = make_experiment(1.0, 0.5)
    assert not flags.is_flagged(ds.attrs)  # files without the flags: not flagged
    assert not flags.is_flagged(flag(ds).attrs)
    assert flags.is_flagged(flag(ds, chatter=1e-3).attrs)
    assert flags.is_flagged(flag(ds, safety_factor=1.5).attrs)
    assert not flags.is_flagged(flag(ds, safety_factor=0.9).attrs)
    slipped = flag(ds)
    slipped.attrs["slip_flagged"] = 1  # the implicit scheme's own flag
    assert flags.is_flagged(slipped.attrs)
    run, = flags.runs_of(slipped, "implicit.nc")
    assert run.flagged and "slip_flagged = 1" in run.describe()
    records = flags.run_records([slipped, flag(ds)])
    assert list(records["run_slip_flagged"].values) == [1, 0]
    assert [r.flagged for r in flags.runs_of(records)] == [True, False]


def _stability_table(folder):
    """A stability table as the workflow writes it (with its digests sidecar)."""
    from floedem.data import io

    stability = folder / "stability.csv"
    io.write_csv_atomic(pd.DataFrame({"kv": [25.0, 100.0, 2000.0],
                                      "sf_accuracy": [0.66, 0.41, 0.38],
                                      "sf_recommended": [0.3, 0.2, 0.3]}), stability)
    io.record_inputs([stability], [])
    return stability


@pytest.mark.parametrize("damage", ["edited", "no sidecar"])
def test_a_stability_table_not_as_written_is_not_used_and_the_advice_says_why(tmp_path, damage):
    stability = _stability_table(tmp_path)
    if damage == "edited":  # a recommended factor raised by hand
        stability.write_text(stability.read_text().replace("0.38,0.3", "0.38,0.9"))
    else:
        (tmp_path / "stability.digests.json").unlink()
    with pytest.warns(flags.UnverifiedStabilityWarning, match="stability.csv"):
        advice = flags.Advice.from_config(TIMING, stability)
    assert advice.limits == {}
    fix = advice.fix(2000.0, 3.0, above=False)
    assert "0.9" not in fix and "recommended" not in fix
    assert str(stability) in fix and "not used" in fix and "rebuild" in fix
    # as written, its limits are used
    fixed = flags.Advice.from_config(TIMING, _stability_table(tmp_path)).fix(2000.0, 3.0, False)
    assert "recommended 0.3" in fixed


def test_the_aggregation_refuses_flagged_experiments_in_one_error(tmp_path):
    runs, expected = damping_runs()
    paths = write(runs, tmp_path)
    stability = _stability_table(tmp_path)
    advice = flags.Advice.from_config(TIMING, stability)
    with pytest.raises(flags.FlaggedRunsError) as err:
        an.assemble(paths, "damping", "kv", advice=advice)
    msg = str(err.value)
    assert f"{len(expected)} flagged experiment" in msg
    listed = [line for line in msg.splitlines() if line.strip().startswith("- ")]
    assert len(listed) == len(expected)
    for p, ds in zip(paths, runs):
        a = ds.attrs
        key = (a["kv"], a["ratio"], a["seed"], a["orientation"])
        line = next((x for x in listed if str(p) in x), None)
        assert (line is not None) == (key in expected), p
        if line is None:
            continue
        assert f"kv = {a['kv']:g}" in line and f"ratio = {a['ratio']:g}" in line
        assert f"orientation {a['orientation']}" in line and f"seed {a['seed']}" in line
        statistic = float(np.max(ds["chatter_fraction"].values[1:]))
        assert f"chatter_flagged = 1 (chatter fraction {statistic:.3g}" in line
        assert ("above_stable_limit = 1 (safety factor 5 > 1" in line) == (a["ratio"] == -1.0)
    # the setting that fixes them, with the measured limits of the stability table
    assert "experiments.timing[2].safety_factor" in msg and "kv = 2000" in msg
    assert re.search(r"recommended 0\.3\b.*accuracy limit 0\.38\b", msg), msg
    assert str(stability) in msg
    assert "experiments.allow_flagged: true" in msg
    assert "experiments.timing[0]" not in msg and "experiments.timing[1]" not in msg


def test_without_a_stability_table_the_fix_is_the_limit_the_flags_know():
    runs, _ = damping_runs()
    over = [r for r in runs if r.attrs["above_stable_limit"]]
    with pytest.raises(flags.FlaggedRunsError, match=r"experiments.timing\[2\].safety_factor "
                       r"\(kv = 2000, now 5\) under 1"):
        an.assemble(over, "damping", "kv", advice=flags.Advice.from_config(TIMING, None))
    chatter_only = [flag(r, safety_factor=0.5) for r in runs if r.attrs["chatter_flagged"]]
    timing = [dict(t, safety_factor=0.5) if t["kv"] == 2000 else t for t in TIMING]
    with pytest.raises(flags.FlaggedRunsError, match=r"\(kv = 2000, now 0.5\) below 0.5"):
        an.assemble(chatter_only, "damping", "kv", advice=flags.Advice.from_config(timing, None))
    # no config at hand: the setting is still named by its kv
    with pytest.raises(flags.FlaggedRunsError, match=r"safety_factor of the experiments.timing "
                       r"entry with kv: 2000"):
        an.assemble(over, "damping", "kv")


def test_with_the_opt_in_every_flagged_point_is_marked(tmp_path):
    runs, expected = damping_runs()
    with pytest.warns(flags.FlaggedRunsWarning, match=f"{len(expected)} flagged experiment"):
        yc = an.assemble(write(runs, tmp_path), "damping", "kv", allow_flagged=True)
    for name, dims in (("flagged", ("curve", "ratio")), ("flagged_raw", ("curve", "ratio", "run"))):
        assert yc[name].dims == dims and yc[name].dtype == bool
        assert yc[name].attrs["units"] == "1" and "time step" in yc[name].attrs["long_name"]
    for c, kv in enumerate(yc["kv"].values):
        for r, ratio in enumerate(yc["ratio"].values):
            point = {k for k in expected if k[0] == kv and k[1] == ratio}
            assert bool(yc["flagged"][c, r]) == bool(point), (kv, ratio)
            for k in range(yc.sizes["run"]):
                run = (kv, ratio, int(yc["seed"].values[c, k]), str(yc["orientation"].values[c, k]))
                assert bool(yc["flagged_raw"][c, r, k]) == (run in expected), run
    assert yc.attrs["flagged_experiments"] == len(expected)
    # the marks survive the file
    path = tmp_path / "damping.nc"
    yc.to_netcdf(path)
    back = an.load_yield_curve(path)
    assert np.array_equal(back["flagged"].values, yc["flagged"].values)


def test_an_unflagged_set_carries_false_marks():
    runs, _ = damping_runs()
    clean = [flag(r.copy()) for r in runs]
    for r in clean:
        r.attrs["chatter_flagged"] = r.attrs["above_stable_limit"] = 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", flags.FlaggedRunsWarning)
        yc = an.assemble(clean, "damping", "kv")
    assert not yc["flagged"].values.any() and not yc["flagged_raw"].values.any()
    assert yc.attrs["flagged_experiments"] == 0


def test_a_yield_curve_file_without_marks_is_refused(tmp_path):
    runs, _ = damping_runs()
    yc = an.assemble([r for r in runs if not flags.is_flagged(r.attrs)], "damping", "kv")
    path = tmp_path / "old.nc"
    yc.drop_vars(["flagged", "flagged_raw"]).to_netcdf(path)
    with pytest.raises(ValueError, match="flagged.*rebuild"):
        an.load_yield_curve(path)


# --------------------------------------------------------------------------------------
# the tables: a flagged column, always, true exactly where a flagged run contributes
# --------------------------------------------------------------------------------------

def key_of(ds):
    a = ds.attrs
    return (a["mu"], a["kv"], a["size"], a["ratio"], a["seed"], a["orientation"])


def flag_where(runs, which, chatter=2e-3):
    return [flag(ds, chatter=chatter) if key_of(ds) in which else flag(ds) for ds in runs]


@pytest.fixture(scope="module")
def flagged_sets():
    """Every set with a few flagged runs, and the (curve, ratio) points each flags."""
    friction = []
    for mu, (P, e) in {0.1: (6.0, 2.2), 0.5: (10.0, 2.0), 1.0: (12.0, 1.8)}.items():
        friction += ellipse_set(P, e, mu=mu, seeds=(0, 1))
    friction = flag_where(friction, {(0.5, 100.0, "normal", -1.0, 0, "x")})
    damping, _ = damping_runs()
    sweeps = [flag(ds) for ds in ellipse_set(14.0, 1.6, kv=2000.0, seeds=(0,), n_intervals=15,
                                             interval=0.002, set_name="damping",
                                             ratios=(1.0, 0.0, -1.0))]
    divergence = []
    for r in (-1.5, -3.0, -5.0):
        for o in ("x", "y"):
            bad = (r, o) == (-5.0, "y")  # flagged, and ends at 0.02 s: not in the 0.03 s curve
            ds = make_experiment(0, 0, ratio=r, orientation=o, seed=0, kv=2000.0,
                                 set_name="divergence", n_intervals=10 if bad else 15,
                                 interval=0.002,
                                 drift=lambda t, r=r: ((9 + 1.2 * r) * PSTAR * (1 - 10 * t),
                                                       (1 + 0.8 * r) * PSTAR * (1 - 10 * t)))
            divergence.append(flag(ds, chatter=1e-3) if bad else flag(ds))
    normal = ellipse_set(10.0, 2.0, seeds=(0, 1, 2), ratios=(1.0, 0.0, -1.0))
    doubled = ellipse_set(10.5, 2.0, seeds=(0, 1, 2), ratios=(1.0, 0.0, -1.0),
                          set_name="size_check", size="doubled")
    size = flag_where(normal + doubled, {(0.5, 100.0, "doubled", 0.0, 1, "y")})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", flags.FlaggedRunsWarning)
        curves = {
            "friction": an.assemble(friction, "friction", "mu", allow_flagged=True),
            "damping": an.assemble(damping, "damping", "kv", allow_flagged=True),
            "divergence": an.assemble(divergence + sweeps, "divergence", "time",
                                      times=[0.01, 0.02, 0.03], allow_flagged=True),
            "size_check": an.assemble(size, "size_check", "size", allow_flagged=True),
        }
    points = {"friction": {("mu=0.5", -1.0)},
              "damping": {("kv=2000", -1.0), ("kv=2000", 1.0)},
              "divergence": {("t=0.01", -5.0), ("t=0.02", -5.0)},
              "size_check": {("size=doubled", 0.0)}}
    return curves, points, dict(friction=friction, damping=damping, divergence=divergence)


def test_the_marks_of_each_set_are_where_its_flagged_runs_are(flagged_sets):
    curves, points = flagged_sets[:2]
    for name, yc in curves.items():
        marked = {(str(yc["curve"].values[c]), float(yc["ratio"].values[r]))
                  for c, r in zip(*np.nonzero(yc["flagged"].values))}
        assert marked == points[name], name


def test_table1_is_flagged_where_its_pure_shear_point_is(flagged_sets, tmp_path):
    curves, _ = flagged_sets[:2]
    path = an.write_table1(curves["friction"], tmp_path / "table1.csv")
    t = pd.read_csv(path)
    assert list(t.columns) == list(an.TABLE1_COLUMNS) and t.columns[-1] == "flagged"
    assert dict(zip(t["mu"], t["flagged"])) == {0.1: False, 0.5: True, 1.0: False}


def test_yield_fits_are_flagged_per_curve(flagged_sets, tmp_path):
    curves, points = flagged_sets[:2]
    path = an.write_yield_fits(list(curves.values()), tmp_path / "fits.csv", n_boot=3)
    t = pd.read_csv(path)
    assert list(t.columns) == list(an.YIELD_FITS_COLUMNS) and "flagged" in t.columns
    expected = {(s, c) for s, p in points.items() for c, _ in p}
    assert len(t) == sum(yc.sizes["curve"] for yc in curves.values())
    for row in t.itertuples():
        assert row.flagged == ((row.set, row.curve) in expected), (row.set, row.curve)


def test_size_check_point_vs_last_and_intercepts_are_flagged_per_row(flagged_sets, tmp_path):
    curves, points = flagged_sets[:2]
    t = pd.read_csv(an.write_size_check(curves["size_check"], tmp_path / "size.csv"))
    assert list(t.columns) == list(an.SIZE_CHECK_COLUMNS)
    assert dict(zip(t["ratio"], t["flagged"])) == {1.0: False, 0.0: True, -1.0: False}
    for name, yc in curves.items():
        pv = an.point_vs_last(yc)
        assert len(pv) and pv["flagged"].dtype == bool
        for row in pv.itertuples():
            assert row.flagged == ((row.curve, row.ratio) in points[name]), (name, row)
    t = pd.read_csv(an.write_divergence_intercepts(curves["divergence"], tmp_path / "x.csv"))
    assert dict(zip(t["curve"], t["flagged"])) == {"t=0.01": True, "t=0.02": True,
                                                   "t=0.03": False}


def test_a_table_of_an_unflagged_set_still_has_the_column():
    runs = ellipse_set(10.0, 2.0, seeds=(0, 1))
    t = an.table1(an.assemble(runs, "friction", "mu"))
    assert "flagged" in t.columns and not t["flagged"].any()


def test_claims_are_flagged_where_their_points_or_runs_are(flagged_sets):
    from floedem import claims as cl

    curves, _, runs = flagged_sets
    # the sweeps of the friction and damping sets, each once (kv = 100, mu = 0.5 is in both)
    sweeps = runs["friction"] + [d for d in runs["damping"] if d.attrs["kv"] != 100.0]
    t = cl.claims_table(curves, sweeps=sweeps, divergence=runs["divergence"])
    assert list(t.columns) == list(cl.CLAIMS_COLUMNS) and t["flagged"].dtype == bool
    flagged = dict(zip(t["claim"], t["flagged"]))
    expected = {
        # friction: only mu = 0.5 at pure shear is flagged
        "normal_part_increases_mu0.1_0.5": True, "normal_part_increases_mu0.1_1": False,
        "breadth_increases_mu0.5_1": True, "breadth_increases_mu0.1_1": False,
        "strain_rates_not_normal_mu0.5": True, "strain_rates_not_normal_mu0.1": False,
        "shape_close_to_hibler_2to1_ellipse_mu0.5": True,
        "shape_close_to_hibler_2to1_ellipse_mu1": False,
        # damping: kv = 2000 at ratios 1 (every position angle's centre) and -1
        "kv_moves_toward_convergence_kv25_100_ratio0": False,
        "kv_moves_toward_convergence_kv100_2000_ratio0": True,
        "minor_stress_rises_ratio0_kv25_2000": False,  # ratio 0 alone
        "kv2000_near_infinite_viscosity_limit": True,
        "failing_fraction_increases_with_K_kv25_100": False,
        "failing_fraction_increases_with_K_kv25_2000": True,
        # divergence: ratio -5 at 0.01 and 0.02 s
        "divergent_stresses_fall_ratio-1.5": False, "divergent_stresses_fall_ratio-5": True,
        "divergent_curve_ends_at_origin_t0.01": True,
        "divergent_curve_ends_at_origin_t0.03": False,
        # size check: a doubled run
        "doubled_cell_within_normal_range": True,
        # the runs themselves
        "contact_network_nearly_constant_mu0.5_kv100": True,
        "contact_network_nearly_constant_mu0.5_kv2000": True,
        "contact_network_nearly_constant_mu0.5_kv25": False,
        "contact_network_nearly_constant_mu0.1_kv100": False,
        "divergence_coordination_falls_ratio-5": True,
        "divergence_coordination_falls_ratio-1.5": False,
    }
    for claim, value in expected.items():
        assert flagged[claim] == value, claim
    drift = cl.kv_drift(sweeps, kv=2000.0, mu=0.5)
    assert list(drift.columns) == list(cl.DRIFT_COLUMNS)
    by_ratio = drift.groupby("ratio")["flagged"].agg(["all", "any"])
    assert by_ratio.to_dict("index") == {-1.0: {"all": True, "any": True},
                                         0.0: {"all": False, "any": False},
                                         1.0: {"all": True, "any": True}}


# --------------------------------------------------------------------------------------
# the figures: every flagged point under a marker of its own, with its legend entry
# --------------------------------------------------------------------------------------

@pytest.fixture
def drawn(monkeypatch):
    """The matplotlib figures saved while the fixture is active (every plot module saves
    through Figure.savefig)."""
    from matplotlib.figure import Figure

    figures, save = [], Figure.savefig

    def spy(self, *args, **kw):
        figures.append(self)
        return save(self, *args, **kw)

    monkeypatch.setattr(Figure, "savefig", spy)
    return figures


def marks(fig) -> np.ndarray:
    """The points under the flagged marker, (n, 2), and checks its legend entry."""
    artists = [c for ax in fig.axes for c in ax.collections if c.get_gid() == "flagged"]
    texts = [t.get_text() for lg in [*fig.legends, *(ax.get_legend() for ax in fig.axes)]
             if lg is not None for t in lg.get_texts()]
    if artists:
        assert flags.LABEL in texts, texts
    return (np.concatenate([a.get_offsets() for a in artists]) if artists
            else np.empty((0, 2)))


def same_points(a, b):
    key = lambda p: sorted(map(tuple, np.round(np.asarray(p, float).reshape(-1, 2), 9)))  # noqa: E731
    return key(a) == key(b)


def stress_points(yc, points, mirror=True):
    """(sigma1, sigma2) in P*/m^2 of the flagged points, and of their mirrors."""
    out = []
    for curve, ratio in points:
        x = yc.sel(curve=curve).sel(ratio=ratio)
        c, v = float(x["sigma_c"]) / PSTAR, float(x["sigma_v"]) / PSTAR
        out.append((c, v))
        if mirror and ratio != 1.0:
            out.append((v, c))
    return out


@pytest.mark.parametrize("name", ["fig2", "fig3", "fig4"])
def test_yield_curve_figures_mark_every_flagged_point_and_its_mirror(flagged_sets, drawn,
                                                                     tmp_path, name):
    from floedem import plots

    curves, points, _ = flagged_sets
    set_name = {"fig2": "friction", "fig3": "damping", "fig4": "divergence"}[name]
    kw = {} if name == "fig4" else {"n_boot": 3}
    getattr(plots, name)(curves[set_name], tmp_path / f"{name}.png", **kw)
    assert same_points(marks(drawn[-1]), stress_points(curves[set_name], points[set_name]))


def test_an_unflagged_figure_has_no_flagged_marker(drawn, tmp_path):
    from floedem import plots

    yc = an.assemble(ellipse_set(10.0, 2.0, seeds=(0, 1)), "friction", "mu")
    plots.fig2(yc, tmp_path / "fig2.png", n_boot=3)
    assert marks(drawn[-1]).size == 0


def test_normality_failing_fraction_and_size_check_figures_mark_flagged_points(
        flagged_sets, drawn, tmp_path):
    from floedem import plots

    curves, points, runs = flagged_sets
    sets = [curves[s] for s in ("friction", "damping", "divergence")]
    plots.fig_normality(sets, tmp_path / "normality.png")
    got = marks(drawn[-1])
    want = [r for s in ("friction", "damping", "divergence") for _, r in points[s]]
    assert sorted(got[:, 0]) == sorted(want)
    # K against the failing fraction and the coordination; the per-interval series of a
    # flagged experiment are marked at every interval
    series = [runs["damping"][0], next(d for d in runs["damping"] if flags.is_flagged(d.attrs))]
    plots.fig_failing_fraction(sets[:2], series, tmp_path / "failing_fraction.png")
    fig = drawn[-1]
    expected = []
    for s in ("friction", "damping"):
        yc = curves[s]
        for curve, ratio in points[s]:
            x = yc.sel(curve=curve).sel(ratio=ratio)
            expected += [(float(x["K"]), float(x["failing_fraction"])),
                         (float(x["K"]), float(x["coordination"]))]
    bad = series[1]
    expected += list(zip(bad["time"].values, bad["failing_fraction"].values))
    expected += list(zip(bad["time"].values, bad["coordination"].values))
    assert same_points(marks(fig), expected)
    plots.fig_size_check(curves["size_check"], tmp_path / "size_check.png")
    got = marks(drawn[-1])
    table = an.size_check(curves["size_check"])
    row = table[table["ratio"] == 0.0].iloc[0]
    want = [(0.0, row[f"{s}_{k}"]) for s in ("sigma_c", "sigma_v") for k in ("normal_mean", "doubled")]
    assert same_points(got, want)


def test_figure1_of_a_flagged_snapshot_says_so(drawn, tmp_path):
    from floedem import plots
    from test_plots import snapshot

    s = snapshot(n=40)
    plots.fig1(s, tmp_path / "fig1.png")
    assert not [t for ax in drawn[-1].axes for t in ax.texts if t.get_gid() == "flagged"]
    s.attrs.update(chatter_flagged=1, above_stable_limit=0)
    plots.fig1(s, tmp_path / "fig1.png")
    texts = [t for ax in drawn[-1].axes for t in ax.texts if t.get_gid() == "flagged"]
    assert len(texts) == 1 and flags.LABEL in texts[0].get_text()
    assert "chatter_flagged" in texts[0].get_text()


# --------------------------------------------------------------------------------------
# the calibration and the sensitivity study: their in-memory runs follow the same rule
# --------------------------------------------------------------------------------------

def test_a_calibration_variant_records_the_flags_of_each_of_its_runs(small_prep):
    from floedem.studies import calibration as cal
    from floedem.runs.checks import CHATTER_THRESHOLD, ChatterWarning
    from floedem.runs.experiment import Experiment

    exp = Experiment(kv=100.0, duration=0.004, interval=0.002, safety_factor=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ChatterWarning)
        ds = cal.run_variant(small_prep, 0.5, [1], exp)
    # per seed: pure shear in x and y, then isotropic convergence
    assert ds.sizes["run"] == 3
    assert list(ds["run_orientation"].values) == ["x", "y", "x"]
    assert list(ds["run_ratio"].values) == [-1.0, -1.0, 1.0]
    assert list(ds["run_seed"].values) == [1, 1, 1]
    assert (ds["run_safety_factor"].values == 2.0).all()
    assert (ds["run_above_stable_limit"].values == 1).all()  # 2 > 1 (eq. 10)
    assert np.array_equal(ds["run_chatter_flagged"].values,
                          (ds["run_chatter"].values > CHATTER_THRESHOLD).astype(int))
    for name in variables.FLAG_RUN:
        assert ds[f"run_{name}"].attrs["units"] and ds[f"run_{name}"].attrs["long_name"]


def calibration_variant(dev, flagged_runs=()):
    """A variant file's content (test_calibration's) with run records; the runs at the
    indices ``flagged_runs`` (of seed x [pure shear x, y, isotropic]) have chatter 1e-3."""
    import xarray as xr

    from test_calibration import variant_dataset

    ds = variant_dataset(dev)
    exps = []
    for s in ds["seed"].values:
        for ratio, o in ((-1.0, "x"), (-1.0, "y"), (1.0, "x")):
            k = len(exps)
            e = make_experiment(1.0, 0.5, ratio=ratio, orientation=o, seed=int(s))
            exps.append(flag(e, chatter=1e-3) if k in flagged_runs else flag(e))
    return xr.merge([ds, flags.run_records(exps)])


def test_the_calibration_refuses_flagged_variants_or_marks_them():
    from floedem.studies import calibration as cal

    dev = [[6.8, 7.0], [6.7, 7.1]]
    variants = {"stop_pressure=0.03": calibration_variant(dev),
                "stop_pressure=0.04": calibration_variant(dev, flagged_runs=(4,)),
                "stop_pressure=0.05": calibration_variant(dev)}
    with pytest.raises(flags.FlaggedRunsError) as err:
        cal.summarize(variants, 6.9, 0.05, advice=flags.Advice.from_config(TIMING))
    msg = str(err.value)
    assert "1 flagged experiment" in msg and "variant stop_pressure=0.04" in msg
    assert "ratio = -1, orientation y, seed 2" in msg  # run 4: seed 2, pure shear in y
    assert "experiments.timing[1].safety_factor (kv = 100, now 0.2)" in msg
    with pytest.warns(flags.FlaggedRunsWarning):
        summary = cal.summarize(variants, 6.9, 0.05, allow_flagged=True)
    assert dict(zip(summary.variant, summary.flagged)) == {
        "stop_pressure=0.03": False, "stop_pressure=0.04": True, "stop_pressure=0.05": False}
    fit = cal.fit_root(summary.value, summary.dev_pure_shear + summary.value * 10, 7.25, 1, 3)
    confirmation = cal.variant_name("stop_pressure", fit["chosen"])
    variants[confirmation] = calibration_variant(dev)
    with pytest.warns(flags.FlaggedRunsWarning):
        summary = cal.summarize(variants, 6.9, 0.05, allow_flagged=True)
    table = cal.calibration_table(summary, list(variants)[:3], confirmation, fit, 0.02,
                                  fit["chosen"])
    assert list(table.columns) == list(cal.TABLE_COLUMNS)
    # the root is fitted through the scan: flagged where a scan variant is
    assert dict(zip(table.role + ":" + table.variant.fillna(""), table.flagged)) == {
        "scan:stop_pressure=0.03": False, "scan:stop_pressure=0.04": True,
        "scan:stop_pressure=0.05": False, "root:": True, f"confirmation:{confirmation}": False}


def test_the_sensitivity_study_refuses_flagged_runs_or_marks_them(small_stages):
    from floedem.studies import sensitivity as sens
    from floedem.runs.checks import ChatterWarning
    from floedem.runs.experiment import Experiment

    sample = small_stages["relax"]
    quiet = Experiment(kv=100.0, duration=0.006, interval=0.002, safety_factor=0.2)
    loud = Experiment(kv=100.0, duration=0.006, interval=0.002, safety_factor=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ChatterWarning)
        default = sens.run_variant({1: sample}, quiet)
        bad = sens.run_variant({1: sample}, loud, inertia_factor=2.0)
    assert list(bad["run_above_stable_limit"].values) == [1, 1]
    assert list(bad["run_orientation"].values) == ["x", "y"]
    assert not default["run_chatter_flagged"].values.any()
    assert not default["run_above_stable_limit"].values.any()
    variants = {"default": default, "inertia_factor=2": bad}
    with pytest.raises(flags.FlaggedRunsError, match=r"variant inertia_factor=2: kv = 100, "
                       r"ratio = -1, orientation x, seed 1: .*above_stable_limit = 1"):
        sens.summarize(variants, windows=("last",), stress_arm=False)
    with pytest.warns(flags.FlaggedRunsWarning):
        table, per_run = sens.summarize(variants, windows=("last",), stress_arm=False,
                                        allow_flagged=True)
    assert list(table.columns) == list(sens.TABLE_COLUMNS)
    # the window row is the default's runs averaged again: as flagged as they are
    assert dict(zip(table.variant, table.flagged)) == {
        "default": False, "window=last": False, "inertia_factor=2": True}
    assert list(per_run["flagged"].values) == [False, False, True]
    assert per_run["flagged"].attrs["units"] == "1"


def test_the_calibration_and_sensitivity_figures_mark_flagged_variants(drawn, tmp_path):
    from floedem.plots.calibration import plot_sensitivity
    from floedem.plots.sensitivity import plot_model_sensitivity

    summary = pd.DataFrame({
        "variant": ["stop_pressure=0.03", "stop_pressure=0.04", "kn=1e+06"],
        "parameter": ["stop_pressure", "stop_pressure", "kn"], "value": [0.03, 0.04, 1e6],
        "dev_pure_shear": [6.0, 7.0, 6.5], "dev_pure_shear_std": [0.1, 0.1, 0.1],
        "pressure_isotropic": [20.0, 25.0, 22.0], "pressure_isotropic_std": [1.0, 1.0, 1.0],
        "area_fraction": [0.85, 0.86, 0.85], "overlap_mean": [0.02, 0.03, 0.02],
        "sensible": [True, True, True], "flagged": [False, True, False]})
    plot_sensitivity(summary, 6.9, 0.05, tmp_path / "prep.png", {"kn": 2.5e5},
                     "stop_pressure=0.04", 0.5, 100.0)
    # the flagged defaults' run is drawn in both panels, at its pure-shear and isotropic values
    assert same_points(marks(drawn[-1]), [(0.04, 7.0), (0.04, 25.0), (2.5e5, 7.0),
                                          (2.5e5, 25.0)])
    table = pd.DataFrame({"variant": ["default", "window=last", "n_disks=500"],
                          "paired": [True, True, False], "flagged": [False, False, True],
                          **{f"{k}_{p}": [0.0, 0.1, -0.2] if k == "delta" else [1.0, 1.1, 0.9]
                             for k in ("delta", "sigma1_dev") for p in ("normal", "tangential",
                                                                        "total")},
                          **{f"delta_{p}_se": [0.0, 0.01, 0.02] for p in ("normal", "tangential",
                                                                          "total")}})
    plot_model_sensitivity(table, tmp_path / "model.png")
    # rows drawn bottom-up: n_disks=500 at y = 0, in each of the three panels
    assert same_points(marks(drawn[-1]), [(-0.2, 0.0)] * 3)


# --------------------------------------------------------------------------------------
# the run-time-against-error and stability study: flagged runs are its point, never refused
# --------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def study_case(small_stages):
    """One explicit case of the study on the small sample (kv = 100, pure shear, safety
    factors 0.05, 0.2 and 2): its base parameters and its dataset."""
    from floedem.runs.checks import ChatterWarning
    from floedem.studies import convergence as cv

    base = dict(mu=0.5, kv=100.0, e_c=0.02, e_v=-0.02, orientation="x", duration=0.004,
                interval=0.002, margin=0.1, ks=2.5e5, pstar=PSTAR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ChatterWarning)
        case = cv.run_case(small_stages["relax"], base,
                           cv.CaseSettings(safety_factors=(0.05, 0.2, 2.0)))
    return base, case


def test_the_study_tables_say_which_runs_are_flagged_and_never_refuse(study_case, drawn,
                                                                      tmp_path):
    from floedem.plots.convergence import _FLOOR, plot_runtime_vs_error
    from floedem.studies import convergence as cv, stability as st

    base, case = study_case
    ds = cv.combine([case], main_n=int(case.attrs["N"]))
    runs = cv.runs_frame(ds)
    # independently of the recorded flags: the half-step check's thresholds and eq. (10)'s limit
    from floedem.runs.step_check import STEP_CHECK_CHATTER, STEP_CHECK_THRESHOLD
    expected = (((runs["step_check_change"] > STEP_CHECK_THRESHOLD)
                 & (runs["chatter"] > STEP_CHECK_CHATTER)) | (runs["safety_factor"] > 1))
    assert expected.any() and not expected.all()
    assert not expected[runs["safety_factor"] == 0.05].any()  # the reference
    t = cv.table(ds)
    assert list(t.columns) == cv.TABLE_COLUMNS and t["flagged"].dtype == bool
    assert dict(zip(t["safety_factor"], t["flagged"])) == dict(zip(runs["safety_factor"],
                                                                   expected))
    limits = [dict(kv=100.0, sf_exception=0.7, sf_exception_upper=0.8,
                   sf_exception_displacement=0.75, sf_exception_displacement_upper=0.85,
                   energy_residual_stable_max=0.01, sf_energy=0.3,
                   sf_energy_upper=0.4, dt_oscillator=1e-4, sf_two_disks=0.5,
                   energy_reference=1.0, exception_before_nonfinite=1,
                   trials=[dict(safety_factor=0.1, step=10, kinetic_energy=1.0, wall_s=0.1,
                                finite_before=1, energy_check=1,
                                energy_residual=0.01, status="completed", what="")])]
    vp = {100.0: [dict(safety_factor=2.0, status="completed", finite=1, chatter=0.1)]}
    large = [dict(kv=100.0, N=1000, safety_factor=0.2, steps=10, wall_s=1.0,
                  particle_steps_per_s=1e7, status="completed")]
    stab = st.stability_dataset(limits, vp, large, {})
    for sf in (0.05, 2.0):
        row = st.stability_table(ds, stab, {100.0: sf}).iloc[0]
        assert row["flagged"] == bool(expected[runs["safety_factor"] == sf].any()), sf
        assert row["n_flagged_runs"] == int(expected.sum())
    # the figure marks the flagged runs in each panel: (a) and (b) at their error and wall
    # time, (c) at their error and chatter, (d) at their error and half-step change
    plot_runtime_vs_error(ds, tmp_path / "runtime_vs_error.png")
    bad = runs[expected]
    want = [(max(e, _FLOOR), w) for e, w in zip(bad["rel_error"], bad["wall_s"])] * 2
    want += [(max(e, _FLOOR), max(c, 1e-9)) for e, c in zip(bad["rel_error"], bad["chatter"])]
    want += [(max(e, _FLOOR), max(c, 1e-9)) for e, c in zip(bad["rel_error"],
                                                             bad["step_check_change"])]
    assert same_points(marks(drawn[-1]), want)


def test_the_implicit_scheme_in_the_study_against_the_explicit_reference(
        study_case, small_stages, drawn, tmp_path):
    """A tiny real study: the explicit case, then the implicit scheme at two safety factors
    against its reference; the table keeps the explicit rows and marks the scheme."""
    from floedem.plots.convergence import plot_runtime_vs_error
    from floedem.runs.step_check import STEP_CHECK_THRESHOLD
    from floedem.studies import convergence as cv, flag_quality as fq

    base, case = study_case
    settings = cv.ImplicitSettings(safety_factors=(0.5, 1.5),
                                   solver=dict(tolerance=1e-3, max_sweeps=5, relaxation=1.0))
    imp = cv.run_implicit_case(small_stages["relax"], base, settings, case)
    assert imp.attrs["scheme"] == "implicit" and imp.attrs["solver"] == "5 sweeps, omega 1"
    assert set(imp["scheme"].values) == {"implicit"}
    assert (imp["solver_max_sweeps"].values == 5).all()
    assert (imp["solver_sweeps_mean"].values <= 5).all()
    # measured against the explicit case's reference run (safety factor 0.05)
    ref = cv.reference_run(case)
    p_ref = 0.5 * (ref["sigma_c"] + ref["sigma_v"])
    p = 0.5 * (imp["sigma_c"].values + imp["sigma_v"].values)
    np.testing.assert_allclose(imp["rel_error_mean"].values, np.abs(p - p_ref) / abs(p_ref))
    assert imp.attrs["reference_safety_factor"] == 0.05
    # its flags by the implicit rule: the half-step change alone, or above the stable limit
    change, sf = imp["step_check_change"].values, imp["safety_factor"].values
    np.testing.assert_array_equal(imp["step_check_flagged"].values, change > STEP_CHECK_THRESHOLD)
    np.testing.assert_array_equal(imp["flagged"].values.astype(bool),
                                  (change > STEP_CHECK_THRESHOLD) | (sf > 1))
    assert imp["flagged"].values[sf == 1.5].all()
    with pytest.raises(ValueError, match="ratio"):
        cv.run_implicit_case(small_stages["relax"], dict(base, e_v=0.0), settings, case)
    alone = cv.table(cv.combine([case], int(case.attrs["N"])))
    both = cv.combine([case, imp], int(case.attrs["N"]))
    t = cv.table(both)
    pd.testing.assert_frame_equal(t[t.scheme == "explicit"].reset_index(drop=True), alone)
    assert list(t[t.scheme == "implicit"].safety_factor) == [0.5, 1.5]
    q = fq.flag_quality(both)
    assert set(q.scheme) == {"explicit", "implicit"}
    drawn.clear()
    plot_runtime_vs_error(both, tmp_path / "runtime_vs_error.png")
    labels = [line.get_label() for line in drawn[-1].axes[0].get_lines()]
    assert "implicit $k_v$ = 100, 5 sweeps, omega 1" in labels


def test_a_products_flag_policy_holds_the_advice_for_its_own_kvs_alone():
    """A set's product names only its kvs' timing rows (their place in the list kept), so a
    change to another kv's row or to a solver block reruns nothing of it."""
    from floedem.workflow import programme

    config = {"experiments": {"allow_flagged": False, "timing": [
        {"kv": 25, "safety_factor": 30, "solver": {"max_sweeps": 20}},
        {"kv": 100, "safety_factor": 5},
        {"kv": 2000, "safety_factor": 10}]}}
    whole = programme.flag_policy(config)
    assert [r["index"] for r in whole["timing"]] == [0, 1, 2]
    own = programme.flag_policy(config, [2000])
    assert own["timing"] == [dict(index=2, kv=2000.0, safety_factor=10.0)]
    config["experiments"]["timing"][0]["solver"]["max_sweeps"] = 10
    config["experiments"]["timing"][1]["safety_factor"] = 2
    assert programme.flag_policy(config, [2000]) == own
    advice = flags.Advice.from_config(own["timing"])
    assert "experiments.timing[2].safety_factor (kv = 2000, now 10)" in advice.fix(2000.0, 10.0, True)


def test_an_implicit_cases_twins_measure_each_runs_chaos_floor(study_case, small_stages):
    """With ``twin_perturbation`` every run of an implicit case runs again from positions
    scaled by 1 + it (kind ``perturbed``); each pair records the rel_error between them,
    ``twin_difference`` (NaN on runs without a twin); the sweep itself is unchanged."""
    from floedem.studies import convergence as cv

    base, case = study_case
    kw = dict(safety_factors=(1.0, 3.0), solver=dict(tangential="implicit", max_sweeps=10))
    plain = cv.run_implicit_case(small_stages["relax"], base, cv.ImplicitSettings(**kw), case)
    imp = cv.run_implicit_case(small_stages["relax"], base,
                               cv.ImplicitSettings(**kw, twin_perturbation=1e-6), case)
    assert list(imp["kind"].values) == ["sweep", "sweep", "perturbed", "perturbed"]
    assert list(imp["perturbation"].values) == [0.0, 0.0, 1e-6, 1e-6]
    for name in ("sigma_c", "sigma_v", "rel_error", "step_check_change"):
        assert np.array_equal(imp[name].values[:2], plain[name].values), name
    assert imp.attrs["accuracy_limit"] == plain.attrs["accuracy_limit"]
    assert np.isnan(plain["twin_difference"].values).all()
    c, v = imp["sigma_c"].values, imp["sigma_v"].values
    p, dev = 0.5 * (c + v), 0.5 * (c - v)
    expected = np.maximum(np.abs(p[2:] - p[:2]), np.abs(dev[2:] - dev[:2])) / np.abs(p[:2])
    np.testing.assert_allclose(imp["twin_difference"].values[:2], expected, rtol=1e-12)
    np.testing.assert_array_equal(imp["twin_difference"].values[2:],
                                  imp["twin_difference"].values[:2])
    assert (expected > 0).all()  # the twin did start elsewhere
    both = cv.combine([case, imp], int(case.attrs["N"]))
    assert np.isnan(both["twin_difference"].values[both["scheme"].values == "explicit"]).all()
    assert len(cv.table(both)) == len(cv.table(cv.combine([case, plain], int(case.attrs["N"]))))
