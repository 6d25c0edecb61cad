"""Synthetic case files of the run-time-against-error study (floedem.studies.convergence), in
the layout run_case and run_implicit_case write, with known errors, chatter, changes and slip:
the studies the tests of flag_quality, convergence and their jobs and figures count on."""

import math

import numpy as np
import xarray as xr

from floedem.data import variables
from floedem.studies import convergence as cv


def synthetic_case(kv, n, rows, windows=(1.0, 0.2), scheme="explicit", slip=None,
                   tangential="lagged"):
    """One case dataset as floedem.studies.convergence.run_case (or, ``scheme="implicit"``,
    run_implicit_case) writes it, from rows of (kind, safety factor, rel_error, chatter,
    step_check_change), with ``slip`` the slip statistic of each row (default 0); the window
    changes are the step check's times the window (known values). ``tangential``: the
    implicit runs' tangential force (``"implicit"``: the variant, no stable limit)."""
    k = len(rows)
    data = {name: ("run", np.zeros(k)) for name in variables.STUDY_RUN if name not in cv.TEXT}
    data["kind"] = ("run", np.array([r[0] for r in rows]))
    data["scheme"] = ("run", np.full(k, scheme))
    solver = dict(solver_max_sweeps=5, solver_relaxation=1.0, solver_tolerance=1e-3,
                  solver_sweeps_mean=5.0, solver_residual_max=0.1)
    for name, value in solver.items():
        if scheme == "implicit" or name == "solver_max_sweeps":
            data[name] = ("run", np.full(k, value if scheme == "implicit" else 0))
        else:
            data[name] = ("run", np.full(k, math.nan))
    if slip is not None:
        data["slip"] = ("run", np.array(slip, dtype=float))
    data["solver_tangential"] = ("run", np.full(k, tangential if scheme == "implicit" else ""))
    data["safety_factor"] = ("run", np.array([r[1] for r in rows], dtype=float))
    limited = not (scheme == "implicit" and tangential == "implicit")
    data["above_stable_limit"] = ("run", (data["safety_factor"][1] > 1.0).astype(float) * limited)
    data["rel_error"] = ("run", np.array([r[2] for r in rows], dtype=float))
    data["chatter"] = ("run", np.array([r[3] for r in rows], dtype=float))
    data["step_check_change"] = ("run", np.array([r[4] for r in rows], dtype=float))
    data["kv"] = ("run", np.full(k, float(kv)))
    data["N"] = ("run", np.full(k, n))
    for name in variables.STUDY_WINDOW:
        data[name] = (("run", "window"), np.outer([r[4] for r in rows], windows))
    ds = xr.Dataset(data, coords={"window": ("window", np.array(windows, dtype=float))})
    attrs = {name: 1.0 for name in cv.CASE_ATTRS}
    attrs.update(kv=kv, N=n, accuracy_limit=0.3, accuracy_limit_upper=0.4, mu=0.5, e_c=0.02,
                 orientation="x", seed=1, neighbour_margin=0.1, tolerance=0.01,
                 perturbation_safety_factor=0.2, bisection_steps=0,
                 perturbations=np.array([1e-6]), scheme=scheme,
                 solver="5 sweeps, omega 1" if scheme == "implicit" else "")
    ds.attrs.update(attrs)
    return ds


def synthetic_study():
    return cv.combine(synthetic_study_cases(), 1000)


def synthetic_study_cases():
    a = synthetic_case(100.0, 1000, [
        ("sweep", 0.1, 0.0, 1e-8, 1e-6),
        ("sweep", 0.2, 0.001, 1e-6, 0.05),     # quiet, a change without chatter: not the flag
        ("sweep", 0.3, 0.004, 1e-3, 1e-4),     # quiet, chatter flags it, the step check not
        ("sweep", 0.5, 0.02, 1e-2, 1e-2),      # high, both flag it
        ("margin", 0.5, 0.02, 1e-2, 1e-2),     # a repeat: not judged
        ("perturbed", 0.5, 0.02, 0.0, 0.0),    # a floor: not judged
    ])
    b = synthetic_case(2000.0, 1000, [
        ("sweep", 0.1, 0.0, 1e-8, 1e-7),
        ("bisection", 0.35, 0.015, 2e-4, 4e-3),  # high: chatter misses it
        ("sweep", 1.0, 0.003, 0.2, 2e-2),        # quiet past the limit: both flag it
        ("sweep", 2.0, 0.007, 0.3, 3e-2),        # neither quiet nor high
    ])
    return [a, b]


def synthetic_implicit_case(ratio=-1.0, tangential="lagged"):
    """An implicit case of kv = 2000 with known errors, changes and slip statistics (rows of
    synthetic_case): quiet runs that chatter with changes around the explicit threshold, and
    runs past the tolerance that slip (``tangential``: synthetic_case's)."""
    ds = synthetic_case(2000.0, 1000, [
        ("sweep", 0.2, 0.0005, 1e-3, 6e-3),   # quiet, chatters, change above 5e-3
        ("sweep", 0.5, 0.002, 1e-3, 2e-3),    # quiet
        ("sweep", 0.7, 0.004, 2e-3, 8e-3),    # quiet, change above 5e-3
        ("sweep", 1.0, 0.02, 3e-3, 4e-3),     # high: slips
        ("sweep", 1.5, 0.05, 1e-2, 1e-2),     # high, above the stable limit
    ], scheme="implicit", slip=[0.0, 1e-5, 2e-4, 5e-3, 0.1], tangential=tangential)
    ds.attrs["ratio"] = ratio
    return ds
