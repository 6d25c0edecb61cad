"""Flagged experiments (floedem.flags): refused by default with one error that lists them and
names the setting that fixes them; with the opt-in carried into the yield curves, the tables
and the figures, marked. Synthetic experiments in the runner's layout, flagged by hand, so
the expected marks are known by construction."""

import re
import warnings

import numpy as np
import pandas as pd
import pytest

from floedem import analysis as an
from floedem import flags
from test_analysis import PSTAR, ellipse_set, make_experiment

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


def test_an_experiment_is_flagged_by_either_flag():
    ds = make_experiment(1.0, 0.5)
    assert not flags.is_flagged(ds.attrs)  # files without the flags: not flagged
    assert not flags.is_flagged(flag(ds).attrs)
    assert flags.is_flagged(flag(ds, chatter=1e-3).attrs)
    assert flags.is_flagged(flag(ds, safety_factor=1.5).attrs)
    assert not flags.is_flagged(flag(ds, safety_factor=0.9).attrs)


def test_the_aggregation_refuses_flagged_experiments_in_one_error(tmp_path):
    runs, expected = damping_runs()
    paths = write(runs, tmp_path)
    stability = tmp_path / "stability.csv"
    pd.DataFrame({"kv": [25.0, 100.0, 2000.0], "sf_accuracy": [0.66, 0.41, 0.38],
                  "sf_recommended": [0.3, 0.2, 0.3]}).to_csv(stability, index=False)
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
