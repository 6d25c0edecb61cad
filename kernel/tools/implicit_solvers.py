"""Eigen's sparse solvers against the implicit scheme's projected Gauss-Seidel, on one real
step (docs/implicit.md, "The solver"):

    python kernel/tools/implicit_solvers.py [--kv 2000] [--safety-factor 0.6]

Prepares the N = 1000 sample (floedem.runs.samples.prepare, mu = 0.5, seed 1), runs the implicit
scheme for 0.01 s of pure shear, assembles the next step's matrix W + I / (kv dt) (sparse),
right-hand side and warm start, compiles implicit_solvers.cc against the Eigen headers of the
cmeel-eigen wheel, and runs it: SimplicialLDLT (ordering and factorisation) of the creeping
block, conjugate gradients on it, and projected Gauss-Seidel on the assembled matrix, with
their times. The kernel's own time per sweep is the experiment's kernel time over its sweeps.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    import scipy.io
    import scipy.sparse as sp

    from floedem import run_phase
    from floedem.runs import samples
    from floedem.runs.experiment import Experiment

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kv", type=float, default=2000.0)
    ap.add_argument("--safety-factor", type=float, default=0.6)
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    sample = samples.prepare(samples.Preparation(), 0.5, 1, log=lambda m: None)
    exp = Experiment(mu=0.5, kv=a.kv, e_c=0.02, e_v=-0.02, duration=0.01, interval=0.002,
                     scheme="implicit", safety_factor=a.safety_factor)
    state = sample.state.copy()
    state.time = 0.0
    out, res = run_phase(state, exp.phase())
    dt, (ex, ey) = res.dt, exp.strain_rate
    i, j = out.pairs[:, 0], out.pairs[:, 1]
    d = out.x[j] - out.x[i] + out.shifts * out.cell
    dist = np.hypot(d[:, 0], d[:, 1])
    k = np.flatnonzero(dist < out.radius[i] + out.radius[j])
    i, j, d, dist = i[k], j[k], d[k], dist[k]
    n = d / dist[:, None]
    m = len(k)
    rows = np.repeat(np.arange(m), 4)
    cols = np.stack([2 * j, 2 * j + 1, 2 * i, 2 * i + 1], 1).ravel()
    vals = np.stack([n[:, 0], n[:, 1], -n[:, 0], -n[:, 1]], 1).ravel()
    jn = sp.csr_matrix((vals, (rows, cols)), shape=(m, 2 * out.n))
    a_mat = (jn @ sp.diags(np.repeat(1 / out.mass, 2)) @ jn.T
             + sp.identity(m) / (a.kv * dt)).tocsc()
    un = jn @ out.v.reshape(-1) + np.sum(-np.array([ex, ey]) * d * n, axis=1)
    print(f"step {res.steps}: {m} contacts, dt = {dt:.3g} s, kernel: "
          f"{res.solver_sweeps_mean:.1f} sweeps per step")
    eigen = Path(sys.prefix) / "lib"
    include = next(eigen.glob("python3*/site-packages/cmeel.prefix/include/eigen3"))
    src = Path(__file__).with_name("implicit_solvers.cc")
    with tempfile.TemporaryDirectory() as tmp:
        scipy.io.mmwrite(os.path.join(tmp, "A.mtx"), a_mat)
        np.savetxt(os.path.join(tmp, "q.txt"), un / dt)
        np.savetxt(os.path.join(tmp, "warm.txt"), out.fn[k])
        exe = os.path.join(tmp, "implicit_solvers")
        subprocess.run(["g++", "-O3", "-std=c++17", f"-I{include}", str(src), "-o", exe],
                       check=True)
        subprocess.run([exe], cwd=tmp, check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
