"""Side by side with LIGGGHTS: ``python -m floedem.bench.vs_liggghts``.

The same dense, jammed, random periodic sample of N disks (``floedem.bench.kernel.make_sample``) runs
the same number of steps at the same time step and the same principal strain rates in
floedem and in LIGGGHTS (the case as :mod:`floedem.bench.liggghts` writes it), both on one thread,
and the ratio of particle-steps per second is reported. The last line printed is one JSON
object; the LIGGGHTS input script and log are kept beside the result.

LIGGGHTS has no viscous-plastic normal force (eqs. 4-5); the sample's own elastic compaction
law (kn, cn of ``floedem.runs.samples.Preparation``, :func:`contact_law`) stands in for it, so the
compacted sample is in equilibrium in LIGGGHTS too and keeps its contacts (the run reports
both codes' contacts per disk). A data file cannot carry LIGGGHTS's tangential contact
history, so LIGGGHTS starts with none: the compacted sample loses the tangential part of its
equilibrium and relaxes a little (kinetic energy rises, then decays; a few neighbour builds
follow), keeping its contacts.

Three runs per size, all of ``steps`` steps at the floedem benchmark's time step:

- ``floedem``: ``floedem.bench.kernel.time_size``, the kernel benchmark's viscous-plastic phase;
- ``floedem_same_law``: floedem on LIGGGHTS's law and start (the elastic law with kn, cn,
  kt, mu above, no tangential history), so the pair is the same model in both codes; its
  final cell, contacts and kinetic energy check the LIGGGHTS case;
- ``liggghts``: :func:`floedem.bench.liggghts.run_liggghts`.

Definitions are those of ``floedem.bench.kernel``: particle-steps per second is N * steps / wall time
(floedem: the kernel call; LIGGGHTS: its "Loop time"), the fastest of the repeats; ``ratio``
is floedem's over LIGGGHTS's, ``ratio_same_law`` the same with ``floedem_same_law``.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
from dataclasses import asdict
from typing import Sequence

import numpy as np

from . import kernel as bench, liggghts
from ..data import io
from ..runs import samples
from ..core import KERNEL_HASH, Phase, State, margin_length, step_limit
from .liggghts import Contacts

logger = logging.getLogger(__name__)

SIZES = (4000, 16000)
STEPS = bench.STEPS
REPEATS = 3
WORKDIR = "results/benchmarks/liggghts"


def contact_law(state: State, prep: samples.Preparation, mu: float = bench.MU) -> Contacts:
    """The sample's elastic compaction law: kn, the normal damping cn = 2 zeta sqrt(kn <m> / 2)
    of ``floedem.runs.samples``, kt = ks; the skin is floedem's margin in the benchmark phase."""
    cn = samples.normal_damping(prep, state)
    phase = bench.bench_phase(state, 4)
    return Contacts(kn=prep.kn, kt=prep.ks, cn=cn, mu=mu, skin=margin_length(state, phase))


def elastic_phase(state: State, law: Contacts, dt: float, steps: int) -> Phase:
    """floedem's elastic law with LIGGGHTS's parameters: ``steps`` steps of exactly ``dt``
    (the safety factor is set to give it), four intervals, the benchmark's strain rate."""
    common = dict(law="elastic", strain_rate=bench.STRAIN_RATE, mu=law.mu, ks=law.kt,
                  kn=law.kn, cn=law.cn)
    dt_limit = step_limit(state, **common)
    n_int = 4 if steps % 4 == 0 else 1
    interval = (steps // n_int) * dt
    return Phase(duration=n_int * interval, interval=interval,
                 safety_factor=dt / dt_limit * (1.0 + 1e-9), **common)


def time_same_law(state: State, law: Contacts, dt: float, steps: int, repeats: int) -> dict:
    """floedem on LIGGGHTS's contact law and start: the elastic law, no tangential history
    (a data file cannot carry LIGGGHTS's), fastest of ``repeats`` runs."""
    out, res, best, median = bench.time_repeats(
        state.without_history(), elastic_phase(state, law, dt, steps), repeats)
    if res.steps != steps or not math.isclose(res.dt, dt, rel_tol=1e-12):
        raise RuntimeError(f"the elastic run took {res.steps} steps of {res.dt} s, expected "
                           f"{steps} of {dt} s")
    row = dict(
        **bench.timing(state.n, steps, repeats, res.dt, best, median),
        contacts_per_disk=2.0 * float(np.mean(res.intervals["contacts"])) / state.n,
        neighbour_refreshes=int(res.refreshes),
        kinetic_energy_end=float(0.5 * np.sum(out.mass[:, None] * out.v**2)),
        cell_end=out.cell.tolist(),
    )
    logger.info(f"N = {state.n}: floedem, elastic law from no history, {steps} steps x {repeats}, "
                f"best {best:.3f} s: {row['particle_steps_per_s']:.3e} particle-steps/s, "
                f"{row['contacts_per_disk']:.3f} contacts per disk, {row['neighbour_refreshes']} "
                f"refreshes")
    return row


def compare_size(n: int, steps: int, workdir, exe: str, repeats: int = REPEATS,
                 seed: int = bench.SEED) -> dict:
    """One size in both codes, on the same sample, steps and time step: floedem's benchmark
    phase (viscous-plastic), floedem on LIGGGHTS's law, and LIGGGHTS."""
    state = bench.make_sample(n, seed)
    ours = bench.time_size(state, steps, 0.0)
    ours.pop("final_state")
    law = contact_law(state, samples.Preparation(n_disks=n))
    same = time_same_law(state, law, ours["dt"], steps, max(repeats, bench.MIN_REPEATS))
    theirs = liggghts.run_liggghts(state, law, ours["dt"], steps, workdir, exe, repeats,
                                   strain_rate=bench.STRAIN_RATE)
    ratio = ours["particle_steps_per_s"] / theirs["particle_steps_per_s"]
    ratio_same = same["particle_steps_per_s"] / theirs["particle_steps_per_s"]
    logger.info(f"N = {n}: floedem / LIGGGHTS = {ratio:.2f} in particle-steps/s ({ratio_same:.2f} "
                f"with LIGGGHTS's contact law)")
    return dict(floedem=ours, floedem_same_law=same, liggghts=theirs, ratio=ratio,
                ratio_same_law=ratio_same, contact_law=asdict(law))


def run(sizes: Sequence[int] = SIZES, steps: int = STEPS, repeats: int = REPEATS,
        workdir=WORKDIR, seed: int = bench.SEED) -> dict:
    """Run the comparison and return its numbers (also logged: ``logging``, INFO)."""
    exe = liggghts.executable()
    t_start = time.perf_counter()
    rows = {str(n): compare_size(n, steps, workdir, exe, repeats, seed) for n in sizes}
    codes = ("floedem", "floedem_same_law", "liggghts")
    return dict(
        sizes=rows,
        ratio={n: r["ratio"] for n, r in rows.items()},
        ratio_same_law={n: r["ratio_same_law"] for n, r in rows.items()},
        particle_steps_per_s={n: {c: r[c]["particle_steps_per_s"] for c in codes}
                              for n, r in rows.items()},
        contacts_per_disk={n: {c: r[c]["contacts_per_disk"] for c in codes}
                           for n, r in rows.items()},
        neighbour_builds={n: {"floedem": r["floedem"]["neighbour_refreshes"],
                              "floedem_same_law": r["floedem_same_law"]["neighbour_refreshes"],
                              "liggghts": r["liggghts"]["neighbour_builds"]}
                          for n, r in rows.items()},
        dt={n: r["liggghts"]["dt"] for n, r in rows.items()},
        steps=steps, repeats=repeats, strain_rate=list(bench.STRAIN_RATE), mu=bench.MU,
        kv=bench.KV, seed=seed, threads=1,
        liggghts_version=liggghts.version(exe), liggghts_executable=exe,
        liggghts_contact_model=liggghts.PAIR_STYLE,
        input_scripts={n: r["liggghts"]["input_script"] for n, r in rows.items()},
        kernel_hash=KERNEL_HASH, simd_path=bench.simd_path(), cpu=bench.cpu_model(),
        python=sys.version.split()[0],
        total_wall_s=time.perf_counter() - t_start,
    )


def store(path, workdir=WORKDIR, **options) -> dict:
    """``run`` (with ``options``), its result written to ``path`` as JSON and logged."""
    result = run(workdir=workdir, **options)
    io.write_json_atomic(result, path)
    logger.info(json.dumps(result))
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m floedem.bench.vs_liggghts",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--steps", type=int, default=STEPS)
    ap.add_argument("--repeats", type=int, default=REPEATS)
    ap.add_argument("--workdir", default=WORKDIR,
                    help="where the LIGGGHTS data files, input scripts and logs go")
    ap.add_argument("--seed", type=int, default=bench.SEED)
    args = ap.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    bench.log_to_stdout()
    result = run(args.sizes, args.steps, args.repeats, args.workdir, args.seed)
    print(json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
