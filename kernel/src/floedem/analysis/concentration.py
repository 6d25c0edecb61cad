"""How strength depends on concentration (docs/running.md, "Strength against concentration"):
the isotropic and pure-shear points of one (mu, kv) prepared at several densities, against
the area fraction A over each point's own averaging window, for continuum models that take
Hibler's P = P* h exp(-C (1 - A)) (C = 20), that is d ln P / dA = C.

Per run, the point of :func:`~floedem.analysis.points.yield_point` (the isotropic strength
p = (sigma_c + sigma_v) / 2 at e_v = e_c, the pure-shear strength (sigma_c - sigma_v) / 2 at
e_v = -e_c) and, over the same intervals, the mean area fraction (the disks' area over the
cell's, overlaps counted twice: :func:`~floedem.core.State.area_fraction`) and the covered
fraction (one less the open area's). A sample's value is the mean of its orientations; a
density's, the mean over samples with its standard error (std ddof = 1 over sqrt(n)).

Two fits over the samples' points (one per sample and density) of each kind:

- the exponential law: ln P = a + b A by least squares, b = d ln P / dA over the range of A,
  with its standard error (``scipy.stats.linregress``);
- a power law in the distance from jamming, P = P0 (A - A_J)^beta, by least squares in
  ln P with A_J free (``scipy.optimize.curve_fit``), whose local slope
  d ln P / dA = beta / (A - A_J) grows without bound toward jamming.

Beside them, the jamming point as the preparation gives it: the relaxed samples' area fraction
against the stop criterion's pressure, extrapolated to zero pressure (a straight line,
``linregress``'s intercept), and the power law with A_J held there (a jamming law: strength
that vanishes where the pack unjams). Strengths in P*/m^2 (the fits table's unit).
"""

from __future__ import annotations

import logging
import math
from typing import Iterable, Mapping

import numpy as np
import pandas as pd
import xarray as xr
from scipy import optimize, stats

from .curves import run_ratio
from .points import point_window, yield_point
from .statistics import mean_se

logger = logging.getLogger(__name__)

HIBLER_C = 20.0  # Hibler (1979): P = P* h exp(-C (1 - A))
# a point of the curve: its strain-rate ratio and its strength from the principal stresses
POINTS = {"isotropic": (1.0, lambda p: 0.5 * (p["sigma_c"] + p["sigma_v"])),
          "pure_shear": (-1.0, lambda p: p["sigma_dev"])}
DENSITY_COLUMNS = ("point", "set", "mu", "kv", "stop_pressure", "n_samples", "sample_area_fraction",
                   "sample_area_fraction_se", "area_fraction", "area_fraction_se",
                   "covered_fraction", "covered_fraction_se", "strength", "strength_se",
                   "local_slope", "local_slope_se", "flagged")
FIT_COLUMNS = ("point", "quantity", "value", "se", "n", "units", "meaning")


def run_values(ds: xr.Dataset) -> dict:
    """One run's strength (P*/m^2), area and covered fractions over its yield point's window,
    with its point kind (:data:`POINTS`), seed and flag; ``None`` for another ratio."""
    ratio = run_ratio(ds.attrs)
    kind = next((k for k, (r, _) in POINTS.items() if math.isclose(ratio, r)), None)
    if kind is None:
        return None
    sel = point_window(ds)
    return dict(point=kind, seed=int(ds.attrs["seed"]), mu=float(ds.attrs["mu"]),
                kv=float(ds.attrs["kv"]),
                strength=POINTS[kind][1](yield_point(ds)) / float(ds.attrs["pstar"]),
                area_fraction=float(ds["area_fraction"].values[sel].mean()),
                covered_fraction=float(1.0 - ds["open_area_fraction"].values[sel].mean()),
                sample_area_fraction=float(ds.attrs["sample_area_fraction"]),
                flagged=bool(int(ds.attrs.get("flagged", 0))))


def sample_values(runs: Mapping[str, Iterable[xr.Dataset]],
                  stop_pressure: Mapping[str, float]) -> pd.DataFrame:
    """One row per (point, density's set, sample): the means over the sample's orientations.
    ``runs``: set name -> the experiments of that density (other ratios are left out)."""
    rows = []
    for name, exps in runs.items():
        for v in filter(None, (run_values(ds) for ds in exps)):
            rows.append({"set": name, "stop_pressure": float(stop_pressure[name]), **v})
    if not rows:
        raise ValueError("no run at e_v = e_c or e_v = -e_c: the concentration series needs "
                         "the isotropic and pure-shear points")
    table = pd.DataFrame(rows)
    keys = ["point", "set", "mu", "kv", "stop_pressure", "seed"]
    return (table.groupby(keys, sort=False)
            .agg(strength=("strength", "mean"), area_fraction=("area_fraction", "mean"),
                 covered_fraction=("covered_fraction", "mean"),
                 sample_area_fraction=("sample_area_fraction", "mean"),
                 flagged=("flagged", "any"))
            .reset_index())


class PowerLaw:
    """P = P0 (A - A_J)^beta fitted in ln P (:func:`power_law`): its parameters, their
    covariance (ln P0, beta, A_J) and the rms of ln P about it."""

    def __init__(self, params, cov, rms):
        self.ln_p0, self.beta, self.a_j = (float(v) for v in params)
        self.cov = np.asarray(cov, float)
        self.rms = float(rms)

    def __call__(self, a):
        return np.exp(self.ln_p0) * (np.asarray(a, float) - self.a_j) ** self.beta

    def local_slope(self, a: float) -> tuple:
        """d ln P / dA = beta / (A - A_J) at ``a`` and its standard error (linearised)."""
        d = a - self.a_j
        grad = np.array([0.0, 1.0 / d, self.beta / d**2])
        return self.beta / d, float(np.sqrt(grad @ self.cov @ grad))


def power_law(a, p) -> PowerLaw:
    """The least-squares fit of ln p = ln P0 + beta ln(a - A_J) (A_J below every a, beta
    at least 0); NaN parameters, with a warning, where the fit does not converge."""
    a, lnp = np.asarray(a, float), np.log(np.asarray(p, float))
    if a.size < 4:
        raise ValueError(f"a power law with A_J free needs four points or more, got {a.size}")
    span = float(a.max() - a.min())
    lo = a.min() - 0.5
    hi = a.min() - 1e-6 * max(span, 1e-3)
    start = (float(lnp.max()), 1.0, float(a.min() - 0.5 * span))

    def model(x, ln_p0, beta, a_j):
        return ln_p0 + beta * np.log(x - a_j)

    try:
        params, cov = optimize.curve_fit(model, a, lnp, p0=start,
                                         bounds=([-np.inf, 0.0, lo], [np.inf, np.inf, hi]))
    except RuntimeError as e:  # no convergence: the law's numbers are NaN, the rest stands
        logger.warning(f"the power law P0 (A - A_J)^beta did not converge: {e}")
        return PowerLaw([math.nan] * 3, np.full((3, 3), math.nan), math.nan)
    rms = float(np.sqrt(np.mean((lnp - model(a, *params)) ** 2)))
    return PowerLaw(params, cov, rms)


def density_table(samples: pd.DataFrame, law: Mapping[str, PowerLaw]) -> pd.DataFrame:
    """One row per (point, density): means over samples with standard errors, and the power
    law's local slope d ln P / dA at the density's mean area fraction."""
    rows = []
    for (kind, name, mu, kv, sp), g in samples.groupby(["point", "set", "mu", "kv",
                                                         "stop_pressure"], sort=False):
        row = {"point": kind, "set": name, "mu": mu, "kv": kv, "stop_pressure": sp,
               "n_samples": len(g),
               "flagged": bool(g["flagged"].any())}
        for q in ("sample_area_fraction", "area_fraction", "covered_fraction", "strength"):
            e = mean_se(g[q])
            row[q], row[f"{q}_se"] = e.value, e.se
        fit = law.get(kind)
        row["local_slope"], row["local_slope_se"] = (fit.local_slope(row["area_fraction"])
                                                     if fit else (math.nan, math.nan))
        rows.append(row)
    out = pd.DataFrame(rows, columns=list(DENSITY_COLUMNS))
    return out.sort_values(["point", "area_fraction"], ignore_index=True)


def concentration_fits(samples: pd.DataFrame) -> tuple:
    """``(densities, fits, laws)``: :func:`density_table`, the fits in long form
    (:data:`FIT_COLUMNS`) and the power laws by point kind."""
    rows, laws = [], {}

    def put(kind, quantity, value, se, n, units, meaning):
        rows.append(dict(point=kind, quantity=quantity, value=float(value), se=float(se), n=n,
                         units=units, meaning=meaning))

    prep = samples.drop_duplicates(["set", "seed"])
    jam = stats.linregress(prep["stop_pressure"].to_numpy(), prep["sample_area_fraction"].to_numpy())
    put("preparation", "jamming_A_J", jam.intercept, jam.intercept_stderr, len(prep), "1",
        "the relaxed samples' A extrapolated to zero stop pressure (a straight line)")
    put("preparation", "dA_d_stop_pressure", jam.slope, jam.stderr, len(prep), "1",
        "the slope of the relaxed samples' A against the stop pressure (units of kn)")
    for kind in POINTS:
        g = samples[samples["point"] == kind]
        if g["stop_pressure"].nunique() < 4:
            raise ValueError(f"the {kind} point has {g['stop_pressure'].nunique()} densities: "
                             f"the concentration fit needs four or more")
        a, p, n = g["area_fraction"].to_numpy(), g["strength"].to_numpy(), len(g)
        if not np.all(p > 0):
            raise ValueError(f"the {kind} strength is not positive at every density "
                             f"(min {p.min():.4g} P*/m^2): no logarithm to fit")
        put(kind, "area_fraction_min", a.min(), math.nan, n, "1", "the loosest sample's A")
        put(kind, "area_fraction_max", a.max(), math.nan, n, "1", "the densest sample's A")
        for q, by, what in (("area_fraction", "A", "A"),
                            ("covered_fraction", "(covered fraction)", "the covered fraction")):
            x = g[q].to_numpy()
            lin = stats.linregress(x, np.log(p))
            put(kind, f"d_ln_P_dA_{q}", lin.slope, lin.stderr, n, "1",
                f"d ln P / d{by} over the range, least squares of ln P on {what}")
            if q == "area_fraction":
                rms = np.sqrt(np.mean((np.log(p) - lin.intercept - lin.slope * x) ** 2))
                put(kind, "exponential_rms_ln_P", rms, math.nan, n, "1",
                    "rms of ln P about the exponential law")
        law = laws[kind] = power_law(a, p)
        se = np.sqrt(np.diag(law.cov))
        put(kind, "power_law_P0", math.exp(law.ln_p0), math.exp(law.ln_p0) * se[0], n,
            "P*/m^2", "P = P0 (A - A_J)^beta")
        put(kind, "power_law_beta", law.beta, se[1], n, "1", "P = P0 (A - A_J)^beta")
        put(kind, "power_law_A_J", law.a_j, se[2], n, "1", "the jamming point of the power law")
        put(kind, "power_law_rms_ln_P", law.rms, math.nan, n, "1", "rms of ln P about the law")
        if np.all(a > jam.intercept):  # A_J at the preparation's jamming point
            fixed = stats.linregress(np.log(a - jam.intercept), np.log(p))
            rms = np.sqrt(np.mean((np.log(p) - fixed.intercept
                                   - fixed.slope * np.log(a - jam.intercept)) ** 2))
            beta, beta_se, fixed_rms = fixed.slope, fixed.stderr, rms
        else:
            beta, beta_se, fixed_rms = math.nan, math.nan, math.nan
        put(kind, "jamming_law_beta", beta, beta_se, n, "1",
            "P = P0 (A - A_J)^beta with A_J the preparation's jamming_A_J")
        put(kind, "jamming_law_rms_ln_P", fixed_rms, math.nan, n, "1",
            "rms of ln P about that law")
        for end, at in (("loosest", a.min()), ("densest", a.max())):
            slope, slope_se = law.local_slope(at)
            put(kind, f"local_slope_{end}", slope, slope_se, n, "1",
                f"d ln P / dA of the power law at the {end} sample")
        put(kind, "hibler_C", HIBLER_C, math.nan, 0, "1",
            "d ln P / dA of Hibler's P = P* h exp(-C (1 - A))")
    return density_table(samples, laws), pd.DataFrame(rows, columns=list(FIT_COLUMNS)), laws
