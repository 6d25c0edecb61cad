"""The yield curves of one set (floedem.analysis.curves): assembly, layout, round trip, and the
aggregate job's provenance."""

import runpy
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from floedem import analysis as an
from floedem.data import io
from floedem.core import KERNEL_HASH
from yield_data import E_C, PSTAR, RATIOS, ellipse_set, make_experiment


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


def test_size_assembly_keeps_only_matching_normal_runs():
    normal = ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0))
    other = ellipse_set(6.0, 2.0, seeds=(0,), ratios=(1.0, -1.0), mu=0.1)
    doubled = ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0), set_name="size_check",
                          size="doubled")
    yc = an.assemble(normal + other + doubled, "size_check", "size")
    assert list(yc["n_runs"].values.ravel()) == [2, 2, 2, 2]
    assert list(yc["mu"].values) == [0.5, 0.5]


# --------------------------------------------------------------------------------------
# the aggregate job (workflow/scripts/aggregate.py)
# --------------------------------------------------------------------------------------

AGGREGATE = Path(__file__).resolve().parents[1] / "workflow" / "scripts" / "aggregate.py"


def test_aggregate_keeps_the_kernels_of_the_experiments(tmp_path):
    exps = ellipse_set(10.0, 2.0, seeds=(0,), ratios=(1.0, -1.0))
    for k, ds in enumerate(exps):
        ds.attrs["kernel_hash"] = f"kernel{k % 2}"
    paths = [io.write_atomic(ds, tmp_path / f"e{k}.nc") for k, ds in enumerate(exps)]
    job = SimpleNamespace(input=[str(p) for p in paths], output=[str(tmp_path / "friction.nc")],
                          log=[str(tmp_path / "aggregate.log")],
                          wildcards=SimpleNamespace(set="friction"),
                          params=SimpleNamespace(curve_key="mu", times=None,
                                                 flags={"allow": False, "timing": [],
                                                        "stability": None}))
    runpy.run_path(str(AGGREGATE), init_globals={"snakemake": job})
    yc = an.load_yield_curve(tmp_path / "friction.nc")
    assert yc.attrs["kernel_hash"] == "kernel0,kernel1"
    assert yc.attrs["aggregate_kernel_hash"] == KERNEL_HASH
    assert yc.attrs["floedem_version"] and yc.attrs["host"]
