"""Compare two results trees file by file: the check that a change did not change the science.

    python kernel/tools/compare_results.py BEFORE/results AFTER/results [--rtol-column NAME=RTOL ...]

Every netCDF file present in both trees must hold the same variables with bitwise equal
arrays (attributes, which carry provenance and wall times, are ignored), and every CSV the
same columns and cells. Columns that a library optimiser now fits may be given a relative
tolerance (``--rtol-column aspect_ratio=1e-6``). Files only in one tree are listed. Exit 0
when everything present in both agrees, 1 otherwise; one line per difference.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import netCDF4
import numpy as np

# Columns of the run-time tables and the logs whose values are wall times or host facts.
RUN_TIME_COLUMNS = frozenset({"wall_s", "kernel_s", "particle_steps_per_s", "seconds", "host"})


def _nc_differences(a: Path, b: Path) -> list[str]:
    out = []
    with netCDF4.Dataset(a) as da, netCDF4.Dataset(b) as db:
        out += _group_differences(da, db, "")
    return out


def _group_differences(ga, gb, prefix: str) -> list[str]:
    out = []
    va, vb = set(ga.variables), set(gb.variables)
    for name in sorted(va ^ vb):
        out.append(f"variable {prefix}{name} only in {'before' if name in va else 'after'}")
    for name in sorted(va & vb):
        x, y = ga.variables[name], gb.variables[name]
        x.set_auto_mask(False)
        y.set_auto_mask(False)
        ax, ay = np.asarray(x[...]), np.asarray(y[...])
        if ax.shape != ay.shape:
            out.append(f"variable {prefix}{name}: shape {ax.shape} != {ay.shape}")
        elif ax.dtype.kind in "fc" and ay.dtype.kind in "fc":
            if ax.dtype != ay.dtype or ax.tobytes() != ay.tobytes():
                with np.errstate(invalid="ignore"):
                    d = np.nanmax(np.abs(ax.astype(float) - ay.astype(float))) if ax.size else 0.0
                out.append(f"variable {prefix}{name}: arrays differ (largest difference {d:.3g})")
        elif not np.array_equal(ax, ay):
            out.append(f"variable {prefix}{name}: arrays differ")
    for name in sorted(set(ga.groups) | set(gb.groups)):
        if name not in ga.groups or name not in gb.groups:
            out.append(f"group {prefix}{name} only in one file")
        else:
            out += _group_differences(ga.groups[name], gb.groups[name], f"{prefix}{name}/")
    return out


def _cell_equal(x: str, y: str, rtol: float) -> bool:
    if x == y:
        return True
    try:
        fx, fy = float(x), float(y)
    except ValueError:
        return False
    if math.isnan(fx) and math.isnan(fy):
        return True
    return rtol > 0 and abs(fx - fy) <= rtol * max(abs(fx), abs(fy))


def _csv_differences(a: Path, b: Path, rtol: dict[str, float]) -> list[str]:
    with open(a, newline="") as fa, open(b, newline="") as fb:
        ra, rb = list(csv.reader(fa)), list(csv.reader(fb))
    if not ra or not rb:
        return [] if ra == rb else ["one file is empty"]
    if ra[0] != rb[0]:
        return [f"columns differ: {ra[0]} != {rb[0]}"]
    if len(ra) != len(rb):
        return [f"{len(ra) - 1} rows != {len(rb) - 1} rows"]
    out = []
    for i, (x, y) in enumerate(zip(ra[1:], rb[1:]), start=1):
        for col, cx, cy in zip(ra[0], x, y):
            if col in RUN_TIME_COLUMNS:
                continue
            if not _cell_equal(cx, cy, rtol.get(col, 0.0)):
                out.append(f"row {i} column {col}: {cx} != {cy}")
    return out


def compare(before: Path, after: Path, rtol: dict[str, float],
            only_both: bool = False) -> tuple[list[str], int]:
    """Every difference between the two trees as one line each, and the number of files compared."""
    lines, n = [], 0
    files_a = {p.relative_to(before) for p in before.rglob("*") if p.suffix in (".nc", ".csv")}
    files_b = {p.relative_to(after) for p in after.rglob("*") if p.suffix in (".nc", ".csv")}
    for rel in sorted(files_a ^ files_b if not only_both else ()):
        lines.append(f"{rel}: only in {'before' if rel in files_a else 'after'}")
    for rel in sorted(files_a & files_b):
        n += 1
        diff = (_nc_differences if rel.suffix == ".nc" else
                lambda a, b: _csv_differences(a, b, rtol))(before / rel, after / rel)
        lines += [f"{rel}: {d}" for d in diff]
    return lines, n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--rtol-column", action="append", default=[], metavar="NAME=RTOL",
                    help="a CSV column compared to a relative tolerance")
    ap.add_argument("--only-both", action="store_true",
                    help="do not count files present in one tree only as a difference")
    args = ap.parse_args(argv)
    rtol = {}
    for item in args.rtol_column:
        name, _, value = item.partition("=")
        rtol[name] = float(value)
    lines, n = compare(args.before, args.after, rtol, args.only_both)
    for line in lines:
        print(line)
    print(f"{n} files compared, {len(lines)} differences", file=sys.stderr)
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main())
