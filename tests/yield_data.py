"""Synthetic experiments and yield-curve sets with known answers, for the analysis tests
(test_analysis_*.py) and the claims, flags and plots tests."""

import math

import numpy as np
import xarray as xr

from floedem import analysis as an

PSTAR = 0.00625
E_C = 0.02


def rotation(deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def role_tensor(sigma_c, sigma_v, orientation, angle=0.0):
    """A symmetric tensor with principal stress sigma_c on the e_c axis (x or y), rotated
    by ``angle`` degrees."""
    d = np.diag([sigma_c, sigma_v] if orientation == "x" else [sigma_v, sigma_c])
    R = rotation(angle)
    return R @ d @ R.T


def make_experiment(sigma_c, sigma_v, *, ratio=-1.0, orientation="x", seed=0, mu=0.5,
                    kv=100.0, set_name="friction", size="normal", n_intervals=5,
                    interval=0.02, angle=0.0, tangential_fraction=0.2, transient=0.5,
                    drift=None, spin=1e-4):
    """One experiment dataset in the runner's layout. Intervals after the first have
    principal stresses (sigma_c, sigma_v) (or ``drift(t)`` -> (sigma_c, sigma_v)); the first
    is a start-up transient at ``transient`` times those. The tangential part is not
    symmetric (an antisymmetric part ``spin``), the normal part symmetric."""
    time = interval * np.arange(1, n_intervals + 1)
    total, normal = [], []
    rng = np.random.default_rng(seed + 1000)
    for k, t in enumerate(time):
        c, v = drift(t) if drift is not None else (sigma_c, sigma_v)
        if k == 0 and drift is None:
            c, v = transient * c, transient * v
        s = role_tensor(c, v, orientation, angle)
        w = np.array([[0.0, spin], [-spin, 0.0]])
        total.append(s + w)
        noise = rng.normal(0, 1e-4, (2, 2))
        normal.append((1 - tangential_fraction) * s + 0.5 * (noise + noise.T))
    total, normal = np.array(total), np.array(normal)
    tang = total - normal
    dims = ("interval", "i", "j")
    n = n_intervals
    ds = xr.Dataset(
        {
            "time": ("interval", time, {"units": "s"}),
            "stress": (dims, total, {"units": "N m-1"}),
            "stress_normal": (dims, normal, {"units": "N m-1"}),
            "stress_tangential": (dims, tang, {"units": "N m-1"}),
            "contacts": ("interval", np.full(n, 2000.0)),
            "coordination": ("interval", np.linspace(4.0, 3.8, n)),
            "failing_fraction": ("interval", np.linspace(0.1, 0.3, n) * (kv / 100.0) ** 0.3),
            "chatter": ("interval", np.zeros(n)),
            "chatter_fraction": ("interval", np.zeros(n)),
            "kinetic_energy": ("interval", np.full(n, 1e-9)),
            "area_fraction": ("interval", np.full(n, 0.85)),
            "cell": (("interval", "axis"), np.full((n, 2), 1.5)),
        },
        coords={"i": ["x", "y"], "j": ["x", "y"], "axis": ["x", "y"]},
    )
    ds.attrs.update({
        "set": set_name, "mu": mu, "kv": kv, "ks": 2.5e5, "pstar": PSTAR, "e_c": E_C,
        "e_v": ratio * E_C, "ratio": ratio, "orientation": orientation, "seed": seed,
        "n_disks": 1000 if size == "normal" else 2000, "size": size, "mean_diameter": 0.05,
        "duration": float(time[-1]), "interval": interval, "dt": 1e-5, "steps": 1000,
        "safety_factor": 0.2, "sample_file": f"samples/mu{mu}_s{seed}_{size}.nc",
        "kernel_hash": "deadbeef", "wall_time_s": 1.0,
    })
    return ds


RATIOS = (1.0, 0.5, 0.25, 0.0, -0.5, -1.0)


def ellipse_set(P, e, *, ratios=RATIOS, seeds=(0, 1, 2), key_value=None, key="mu",
                noise=0.0, set_name="friction", rng=None, size="normal", kv=100.0, mu=0.5,
                seed_offsets=None, **kw):
    """A sweep whose yield points lie on a Hibler ellipse (stresses in N m-1 = P x P*), both
    orientations, several seeds, with optional noise per run."""
    rng = rng or np.random.default_rng(0)
    out = []
    for r in ratios:
        c, v = an.hibler_ellipse_point(P, e, r)
        for s in seeds:
            off = 0.0 if seed_offsets is None else seed_offsets[s]
            for o in ("x", "y"):
                dc, dv = (rng.normal(0, noise, 2) if noise else (0.0, 0.0))
                out.append(make_experiment((c + off + dc) * PSTAR, (v + off + dv) * PSTAR,
                                           ratio=r, orientation=o, seed=s, mu=mu, kv=kv,
                                           set_name=set_name, size=size, **kw))
    return out
