"""Claims 10-12: the contact network over a run (the sweeps' per-interval series), and net
divergence (Figure 4): what it does to the contacts and the voids, how fast the stresses
fall, and where the divergent curves end."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

import numpy as np
import pandas as pd
import xarray as xr

from .. import analysis
from ..analysis import mean_se
from .geometry import _at, _curves_by_value, _flagged, per_seed
from .series import DIAGNOSTICS, RUN_KEYS, _first_last, _runs_flagged, _seed_stat
from .significance import sign_flip
from .verdicts import Tolerances, _against, _fmt, _missing, _stat_row


def contact_network(iv: pd.DataFrame, tol: Tolerances) -> list:
    """Claim 10, per (mu, kv) of the sweeps (ratios from isotropic convergence to pure shear,
    normal-size cell): per seed, the largest over the ratios of |relative change of the
    coordination from the first to the last interval| (orientations averaged), within
    ``tol.coordination``; a maximum over the ratios, so the sign-flip test of the per-seed
    margins to the tolerance."""
    says = ("strain rates between isotropic convergence and pure shear leave the contact "
            "network nearly constant")
    quantity = ("per seed, the largest over ratios of |relative change of the coordination, "
                "first to last interval|")
    sub = iv[(iv["ratio"] >= -1 - 1e-9) & (iv["ratio"] <= 1 + 1e-9)] if len(iv) else iv
    if len(sub):
        sub = sub[sub["size"] == "normal"]
    if not len(sub):
        return [_missing("contact_network_nearly_constant", 10, says, quantity,
                         "no sweep experiments", direction="within", tolerance=tol.coordination)]
    runs = _first_last(sub, ["coordination"])
    runs["rel"] = runs["coordination_last"] / runs["coordination_first"] - 1
    per = _seed_stat(runs, "rel", ["mu", "kv", "ratio"])
    rows = []
    for (mu, kv), g in per.groupby(["mu", "kv"]):
        worst = g.assign(a=g["rel"].abs()).groupby("seed")["a"].max()
        by_ratio = g.groupby("ratio")["rel"].mean().sort_index(ascending=False)
        detail = "mean relative change per ratio: " + ", ".join(
            f"{_fmt(r)}: {x:+.3g}" for r, x in by_ratio.items())
        rows.append(_stat_row(f"contact_network_nearly_constant_mu{_fmt(mu)}_kv{_fmt(kv)}", 10,
                              says, quantity, mean_se(worst.values), direction="within",
                              tolerance=tol.coordination, detail=detail,
                              flagged=_runs_flagged(sub[(sub["mu"] == mu) & (sub["kv"] == kv)]),
                              test=sign_flip(tol.coordination - worst.values)))
    return rows


# name, paper says, quantity, direction, needs
_MECHANISM = (
    ("divergence_coordination_falls", "net divergence removes contacts",
     "relative change of the coordination, first to last interval", "decrease",
     ("coordination",)),
    ("divergence_overlaps_lost", "net divergence removes contacts (overlapping pairs lost)",
     "relative change of the number of overlapping pairs, first to last interval", "decrease",
     ("overlaps",)),
    ("divergence_voids_open", "net divergence opens voids",
     "open-area change over the cell-area change the strain makes, "
     "A_first (exp(-(e_c + e_v) dt) - 1), first to last interval", "increase",
     ("open_area",)),
    ("divergence_opening_exceeds_overlap",
     "contacts lost: the strain can pull overlapping pairs apart within the run",
     "largest stretch of a pair by the strain, exp(-e_v dt) - 1, minus the mean overlap over "
     "<d> at the first interval", "increase", ("overlap_mean",)),
    ("divergence_unloaded_overlaps_rise",
     "alternative mechanism: contacts separate while still overlapping",
     "change of the share of overlapping pairs that carry no normal force, first to last "
     "interval", "increase", ("overlaps", "unloaded_overlaps")),
)


def divergence_mechanism(iv: pd.DataFrame) -> list:
    """Claim 11, the mechanism, per net-divergent ratio of the divergence runs (per seed,
    orientations averaged; first against last interval): see :data:`_MECHANISM` and
    docs/claims.md. A row whose diagnostics a file lacks is not resolved."""
    sub = iv[(iv["e_c"] + iv["e_v"]) < 0] if len(iv) else iv
    if not len(sub):
        return [_missing(cid, 11, says, quantity, "no divergence experiments", direction=d)
                for cid, says, quantity, d, _ in _MECHANISM]
    runs = _first_last(sub, ["coordination", *DIAGNOSTICS])
    dt = runs["time_last"] - runs["time_first"]
    runs["divergence_coordination_falls"] = runs["coordination_last"] / runs["coordination_first"] - 1
    runs["divergence_overlaps_lost"] = runs["overlaps_last"] / runs["overlaps_first"] - 1
    opening = runs["cell_area_first"] * (np.exp(-(runs["e_c"] + runs["e_v"]) * dt) - 1)
    runs["divergence_voids_open"] = (runs["open_area_last"] - runs["open_area_first"]) / opening
    runs["stretch"] = np.exp(-runs["e_v"] * dt) - 1
    runs["divergence_opening_exceeds_overlap"] = runs["stretch"] - runs["overlap_mean_first"]
    runs["divergence_unloaded_overlaps_rise"] = (runs["unloaded_overlaps_last"] / runs["overlaps_last"]
                                                 - runs["unloaded_overlaps_first"] / runs["overlaps_first"])
    rows = []
    for ratio in sorted(runs["ratio"].unique(), reverse=True):
        at = runs[runs["ratio"] == ratio]
        mark = _runs_flagged(sub[sub["ratio"] == ratio])
        for cid, says, quantity, direction, needs in _MECHANISM:
            name = f"{cid}_ratio{_fmt(ratio)}"
            lacking = [v for v in needs if not np.all(np.isfinite(at[f"{v}_first"]))]
            if lacking:
                rows.append(_missing(name, 11, says, quantity,
                                     f"the experiment files lack the per-interval {', '.join(lacking)}",
                                     direction=direction))
                continue
            per = at.groupby("seed")[cid].mean()
            detail = (f"dt = {dt[at.index].mean():.4g} s; stretch exp(-e_v dt) - 1 = "
                      f"{at['stretch'].mean():.3g}")
            if cid == "divergence_opening_exceeds_overlap":
                detail += f"; mean overlap over <d> {at['overlap_mean_first'].mean():.3g}"
            if cid == "divergence_unloaded_overlaps_rise":
                detail += (f"; unloaded share {(at['unloaded_overlaps_first'] / at['overlaps_first']).mean():.3g}"
                           f" -> {(at['unloaded_overlaps_last'] / at['overlaps_last']).mean():.3g}")
            rows.append(_stat_row(name, 11, says, quantity, mean_se(per.values),
                                  direction=direction, detail=detail, flagged=mark))
    return rows


def divergent_stress_fall(dv: Optional[xr.Dataset]) -> list:
    """Claim 11, the stresses fall: at each net-divergent ratio of the divergence set's
    curves (one per time), the per-seed relative change of |sigma| = hypot(sigma_c, sigma_v)
    from the first to the last time (claimed negative)."""
    says = "with net divergence the stresses fall toward zero"
    quantity = "per-seed relative change of |sigma| = hypot(sigma_c, sigma_v), first to last time"
    times = _curves_by_value(dv)
    if len(times) < 2:
        return [_missing("divergent_stresses_fall", 11, says, quantity, "fewer than two times",
                         direction="decrease")]
    t0, t1 = min(times), max(times)
    e_c = float(np.nanmean(dv["e_c"].values))
    ratios = [float(r) for r in dv["ratio"].values if e_c * (1 + r) < 0]
    if not ratios:
        return [_missing("divergent_stresses_fall", 11, says, quantity,
                         "no net-divergent ratio", direction="decrease")]

    def magnitude(t):
        c, v = per_seed(dv, times[t], "sigma_c"), per_seed(dv, times[t], "sigma_v")
        return np.hypot(c, v)

    m0, m1 = magnitude(t0), magnitude(t1)
    rows = []
    for r in sorted(ratios, reverse=True):
        a, b = _at(m0, r), _at(m1, r)
        rows.append(_stat_row(f"divergent_stresses_fall_ratio{_fmt(r)}", 11, says, quantity,
                              mean_se((b / a - 1).dropna().values), direction="decrease",
                              detail=f"mean |sigma| t = {_fmt(t0)} s: {a.mean():.4g}, "
                                     f"t = {_fmt(t1)} s: {b.mean():.4g} (P*/m^2)",
                              flagged=_flagged(dv, (times[t0], times[t1]), (r,))))
    return rows


def fall_rates(iv: pd.DataFrame, floor: float) -> pd.DataFrame:
    """Per net-divergent run of the interval table ``iv``: the fall rate of
    |sigma| = hypot(sigma_c, sigma_v) over the part of the run above the floor,
    ln(|sigma|_first / |sigma|_k) / (t_k - t_first), k the last interval before |sigma|
    first falls below ``floor`` times the first interval's |sigma| (NaN where the second
    interval already is below it); ``intervals`` the number of intervals above the floor
    and ``below``: the run reaches the floor. One row per run (the run keys)."""
    keys = list(RUN_KEYS)
    sub = iv[(iv["e_c"] + iv["e_v"]) < 0].sort_values([*keys, "interval"])
    rows = []
    for key, g in sub.groupby(keys):
        m = np.hypot(g["sigma_c"].values, g["sigma_v"].values)
        t = g["time"].values
        above = m >= floor * m[0]
        k = int(np.argmin(above)) - 1 if not above.all() else len(m) - 1
        rate = math.log(m[0] / m[k]) / (t[k] - t[0]) if k > 0 else math.nan
        rows.append(dict(zip(keys, key), rate=rate, intervals=k + 1, below=not above.all()))
    return pd.DataFrame(rows, columns=[*keys, "rate", "intervals", "below"])


def stress_fall_fastest(iv: pd.DataFrame, floor: float) -> list:
    """Claim 11, where the stresses fall fastest: the per-seed fall rate over the part of
    each run above the floor (:func:`fall_rates`; orientations averaged) at the most
    divergent ratio (the nearest to uniaxial divergence) minus at each other net-divergent
    ratio of the divergence runs, claimed positive (paired seeds)."""
    says = "the stresses fall fastest near uniaxial divergence"
    quantity = (f"per-seed fall rate ln(|sigma|_first/|sigma|_last)/(t_last - t_first) over the "
                f"intervals above {floor:g} of the first interval's |sigma|, at the most "
                "divergent ratio minus at another divergent ratio")
    rates = fall_rates(iv, floor) if len(iv) else pd.DataFrame(columns=["ratio"])
    ratios = sorted(rates["ratio"].unique(), reverse=True)
    if len(ratios) < 2:
        return [_missing("stress_fall_fastest_near_uniaxial_divergence", 11, says, quantity,
                         "fewer than two net-divergent ratios in the divergence runs",
                         unit="s-1")]
    per = rates.groupby(["ratio", "seed"])["rate"].mean().unstack("seed")
    reach = rates.groupby("ratio")["below"].sum()
    most = min(ratios)
    rows = _against(per, most, ratios[:-1], f"stress_fall_fastest_at_ratio{_fmt(most)}", 11,
                    says, quantity, "rate", unit="s-1",
                    flagged=lambda r: _runs_flagged(iv[np.isin(iv["ratio"], (most, r))]))
    note = (f"; runs reaching the floor: {int(reach[most])} at ratio {_fmt(most)}")
    return [replace(r, detail=r.detail + note + f", {int(reach[o])} at ratio {_fmt(o)}")
            for r, o in zip(rows, ratios[:-1])]


def divergent_curve_ends(dv: Optional[xr.Dataset], tol: Tolerances) -> list:
    """Claim 12, per time: per seed (:func:`analysis.axis_intercepts` of the seed's curve),
    the end point's distance from the origin over the isotropic point P, and where the curve
    meets an axis over P (the crossing of sigma_v = 0, or of sigma_c = 0 if that lies
    farther out; without one, the last segment continued to the axis), both within
    ``tol.origin``."""
    says_end = "the divergent curves end at the origin"
    says_axis = "the divergent curves do not cross the stress axes"
    q_end = "per seed, distance of the curve's end point from the origin over P"
    q_axis = ("per seed, sigma_c where the curve meets an axis (or its last segment would) "
              "over P")
    times = _curves_by_value(dv)
    if not times:
        return [_missing("divergent_curve_ends_at_origin", 12, says_end, q_end,
                         "no divergence set", direction="within", tolerance=tol.origin),
                _missing("divergent_curve_meets_axis_only_at_origin", 12, says_axis, q_axis,
                         "no divergence set", direction="within", tolerance=tol.origin)]
    rows = []
    for t, curve in times.items():
        c, v = per_seed(dv, curve, "sigma_c"), per_seed(dv, curve, "sigma_v")
        end, axis = [], []
        for s in c.columns:
            x = analysis.axis_intercepts(c[s].values, v[s].values, c.index.values, tol.origin)
            end.append(x["end_distance_to_origin"] / x["P"])
            meet = [abs(x[k]) for k in ("sigma_c_at_sigma_v_zero", "sigma_v_at_sigma_c_zero")
                    if math.isfinite(x[k])]
            if not meet and math.isfinite(x["extrapolated_sigma_c_at_sigma_v_zero"]):
                meet = [abs(x["extrapolated_sigma_c_at_sigma_v_zero"])]
            axis.append(max(meet) / x["P"] if meet else math.nan)
        mean = analysis.axis_intercepts(c.mean(axis=1).values, v.mean(axis=1).values,
                                        c.index.values, tol.origin)
        detail = f"mean curve: {mean['verdict']}"
        mark = _flagged(dv, (curve,))
        rows.append(_stat_row(f"divergent_curve_ends_at_origin_t{_fmt(t)}", 12, says_end, q_end,
                              mean_se(end), direction="within", tolerance=tol.origin,
                              detail=detail, flagged=mark))
        rows.append(_stat_row(f"divergent_curve_meets_axis_only_at_origin_t{_fmt(t)}", 12,
                              says_axis, q_axis, mean_se(axis), direction="within",
                              tolerance=tol.origin, detail=detail, flagged=mark))
    return rows
