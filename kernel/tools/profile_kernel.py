"""Instruction profile of the kernel's time loop (callgrind), per pair and per disk, on each
instruction-set path that valgrind can run (scalar and AVX2; valgrind has no AVX-512).

    python kernel/tools/profile_kernel.py [--n 4000] [--steps 400]

Builds the kernel once more with debug information (same flags, not stripped) into a
temporary folder, makes the benchmark's jammed sample of ``--n`` disks (floedem.bench.kernel), and
runs ``--steps`` benchmark steps under ``valgrind --tool=callgrind --cache-sim=yes``,
collecting inside ``floedem::run_phase`` only. ``--shuffle`` numbers the disks at random
(as the fill order did before ``floedem.runs.samples.spatial_order``), dropping the neighbour list
for the kernel to rebuild. Callgrind counts instructions, not seconds, so
the numbers repeat whatever else the machine is doing. Prints one JSON line.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

KERNEL = Path(__file__).resolve().parents[1]
# per path valgrind can run, the inclusive cost of: the pair loop, the disk update (names as
# callgrind_annotate prints them)
PARTS = {
    "scalar": {"pairs": r"Contacts\.h:void floedem::\(anonymous namespace\)::time_loop<",
               "disks": r"advance_disks<"},
    "avx2": {"pairs": r"pair_loop<floedem::\(anonymous namespace\)::SimdAvx2Traits>\(",
             "disks": r"disk_update<floedem::\(anonymous namespace\)::SimdAvx2Traits>\("},
}


def _child(site: str, state_file: str, steps: int) -> None:
    """Under valgrind: the debug build only (not the editable install), one benchmark phase."""
    sys.meta_path = [f for f in sys.meta_path if "editable" not in type(f).__module__.lower()
                     and "scikit" not in type(f).__module__.lower()]
    sys.path.insert(0, site)
    import numpy as np

    from floedem.bench import kernel as bench
    from floedem.core import State, run_phase

    d = np.load(state_file)
    state = State(**{k: (d[k].item() if d[k].ndim == 0 else d[k]) for k in d.files})
    out, res = run_phase(state, bench.bench_phase(state, steps))
    print(json.dumps(dict(steps=res.steps, n=state.n, pairs=int(out.pairs.shape[0]),
                          contacts=float(np.mean(res.intervals["contacts"])),
                          refreshes=int(res.refreshes))))


# one column of callgrind_annotate: a count with its share ("7,440,840 (16.68%)"), a bare zero
# ("0", no share), or "." (no event)
_COLUMN = r"([\d,]+)(?: \(\s*[\d.]+%\))?|\."


def _inclusive(annotated: str, pattern: str) -> tuple:
    """(instructions, L1 data read misses, L1 data write misses) of the costliest line of
    ``callgrind_annotate --inclusive=yes --show=Ir,D1mr,D1mw`` whose name matches."""
    best = (0, 0, 0)
    for line in annotated.splitlines():
        m = re.match(rf"\s*((?:(?:{_COLUMN})\s+){{3}})(.*)", line)
        if m and re.search(pattern, m.group(3)):
            counts = tuple(int(c.replace(",", "") or 0) for c in re.findall(_COLUMN, m.group(1)))
            best = max(best, counts)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=4000)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--shuffle", action="store_true", help="number the disks at random")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        _child(a.child[0], a.child[1], a.steps)
        return 0
    for tool in ("valgrind", "callgrind_annotate"):
        if shutil.which(tool) is None:
            sys.exit(f"{tool} not found: install valgrind (Debian package valgrind)")
    import numpy as np

    from floedem import _kernel
    from floedem.bench import kernel as bench

    with tempfile.TemporaryDirectory(prefix="floedem-profile-") as tmp:
        site = os.path.join(tmp, "site")
        print(f"building the kernel with debug information into {site}", file=sys.stderr)
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-build-isolation",
                        "--no-deps", "--target", site, "-C", "install.strip=false",
                        "-C", "cmake.build-type=RelWithDebInfo",
                        "-C", f"build-dir={os.path.join(tmp, 'build')}", str(KERNEL)], check=True)
        state = bench.make_sample(a.n)
        if a.shuffle:
            order = np.random.default_rng(0).permutation(state.n)
            state = state.without_history()
            for name in ("x", "v", "omega", "radius", "mass", "inertia"):
                setattr(state, name, np.ascontiguousarray(getattr(state, name)[order]))
        state_file = os.path.join(tmp, "state.npz")
        np.savez(state_file, **{f.name: getattr(state, f.name) for f in dataclasses.fields(state)
                                if getattr(state, f.name) is not None})
        result = dict(n=a.n, steps=a.steps, shuffled=a.shuffle, paths={})
        for path in PARTS:
            if path not in _kernel.simd_paths():
                continue
            out_file = os.path.join(tmp, f"callgrind.{path}")
            run = subprocess.run(
                ["valgrind", "--tool=callgrind", "--cache-sim=yes",
                 "--toggle-collect=floedem::run_phase*", f"--callgrind-out-file={out_file}",
                 sys.executable, __file__, "--steps", str(a.steps), "--child", site, state_file],
                env=dict(os.environ, FLOEDEM_SIMD=path), capture_output=True, text=True, check=True)
            info = json.loads(run.stdout.strip().splitlines()[-1])
            annotated = subprocess.run(
                ["callgrind_annotate", "--inclusive=yes", "--show=Ir,D1mr,D1mw", out_file],
                capture_output=True, text=True, check=True).stdout
            total, total_rm, total_wm = _inclusive(
                annotated.replace("PROGRAM TOTALS", "floedem::run_phase("), r"floedem::run_phase\(")
            pair_steps, disk_steps = info["pairs"] * info["steps"], info["n"] * info["steps"]
            row = dict(instructions=total, per_particle_step=total / disk_steps,
                       l1_misses_per_particle_step=(total_rm + total_wm) / disk_steps)
            for part, pattern in PARTS[path].items():
                ir, rm, wm = _inclusive(annotated, pattern)
                row[f"{part}_instructions"] = ir
                row[f"{part}_l1_misses"] = rm + wm
            row["per_pair"] = row["pairs_instructions"] / pair_steps
            row["l1_misses_per_pair"] = row["pairs_l1_misses"] / pair_steps
            row["per_disk"] = row["disks_instructions"] / disk_steps
            row["pair_loop_share"] = row["pairs_instructions"] / total
            result["paths"][path] = row
            result.update(pairs=info["pairs"], contacts=info["contacts"],
                          refreshes=info["refreshes"])
            print(f"{path}: {row['per_particle_step']:.1f} instructions per particle-step, "
                  f"{row['per_pair']:.1f} per listed pair ({row['l1_misses_per_pair']:.2f} L1 data misses), "
                  f"{row['per_disk']:.1f} per disk update, "
                  f"pair loop {100 * row['pair_loop_share']:.0f}%", file=sys.stderr)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
