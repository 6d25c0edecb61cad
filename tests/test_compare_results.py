"""kernel/tools/compare_results.py: the before-and-after check of a change that must not change
the science finds a one-ulp change, a missing variable and a CSV cell, and ignores attributes."""
import importlib.util
from pathlib import Path

import numpy as np
import xarray as xr

_SPEC = importlib.util.spec_from_file_location(
    "compare_results", Path(__file__).parents[1] / "kernel" / "tools" / "compare_results.py")
cr = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(cr)


def _tree(root: Path, x: np.ndarray, attrs: dict, cell: str, extra: bool = False) -> Path:
    (root / "tables").mkdir(parents=True)
    ds = xr.Dataset({"sigma": ("t", x)}, attrs=attrs)
    if extra:
        ds["more"] = ("t", x)
    ds.to_netcdf(root / "run.nc")
    (root / "tables" / "fit.csv").write_text(f"kv,aspect_ratio,wall_s\n25,{cell},{attrs['w']}\n")
    return root


def test_equal_trees_differ_only_in_attributes_and_wall_time(tmp_path):
    x = np.linspace(0.0, 1.0, 7)
    a = _tree(tmp_path / "a", x, {"w": 1.0}, "1.96")
    b = _tree(tmp_path / "b", x.copy(), {"w": 2.0}, "1.96")
    assert cr.compare(a, b, {}) == ([], 2)


def test_one_ulp_a_missing_variable_and_a_cell_are_differences(tmp_path):
    x = np.linspace(0.0, 1.0, 7)
    y = x.copy()
    y[3] = np.nextafter(y[3], 2.0)
    a = _tree(tmp_path / "a", x, {"w": 1.0}, "1.96")
    b = _tree(tmp_path / "b", y, {"w": 1.0}, "1.9600001", extra=True)
    lines, n = cr.compare(a, b, {})
    assert n == 2 and len(lines) == 3
    assert any("sigma: arrays differ" in s for s in lines)
    assert any("more only in after" in s for s in lines)
    assert any("column aspect_ratio: 1.96 != 1.9600001" in s for s in lines)
    # a fitted column within its relative tolerance agrees
    assert len(cr.compare(a, b, {"aspect_ratio": 1e-6})[0]) == 2
    assert cr.main([str(a), str(b)]) == 1
