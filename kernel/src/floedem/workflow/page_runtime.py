"""The run time against error's part of the results page (:mod:`.results_page`): per kv and
scheme the largest error of each step and solver setting of the study
(``tables/runtime_vs_error.csv``), the fastest setting within the error rule, the stability
table and the quality of the flags (``tables/flag_quality.csv``).

Like :mod:`.results_page` it reads the published tables only (pandas), so that it does not
depend on how the rest of the package is laid out."""

from __future__ import annotations

from typing import Optional, Sequence

import pandas as pd


def runtime_context(rt: pd.DataFrame, stab: pd.DataFrame, fq: pd.DataFrame) -> dict:
    """The largest error over the study's ratios per kv and safety factor (explicit sweep at
    the main N and margin; the implicit scheme per solver setting), the stability table, and
    each flag's misses and false flags at its own threshold."""
    main_n = int(rt["N"].mode().iloc[0])
    ex = rt[(rt["scheme"] == "explicit") & (rt["N"] == main_n)]
    margin = float(ex["neighbour_margin"].mode().iloc[0])
    ex = ex[ex["neighbour_margin"] == margin]
    ratios = sorted(set(ex["ratio"].astype(float)), reverse=True)
    explicit = []
    for kv, g in ex.groupby("kv", sort=True):
        # the sweep's grid: the safety factors run at every ratio (bisections are per ratio)
        counts = g.groupby("safety_factor")["ratio"].nunique()
        grid = sorted(float(s) for s, c in counts.items() if c == len(ratios))
        cells = []
        for sf in grid:
            at = g[g["safety_factor"] == sf]
            cells.append(dict(sf=sf, mean=float(at["rel_error_mean"].max()),
                              dev=float(at["rel_error_dev"].max()),
                              steps=int(at["steps"].max()), flagged=bool(at["flagged"].any())))
        explicit.append(dict(kv=float(kv), cells=cells))
    im, implicit = _with_tangential(rt[rt["scheme"] == "implicit"]), []
    for (kv, tangential, sweeps, relax), g in im.groupby(
            ["kv", "solver_tangential", "solver_max_sweeps", "solver_relaxation"], sort=True):
        cells = []
        for sf, at in g.groupby("safety_factor", sort=True):
            cells.append(dict(sf=float(sf), mean=float(at["rel_error_mean"].max()),
                              dev=float(at["rel_error_dev"].max()), steps=int(at["steps"].max()),
                              sweeps=float(at["solver_sweeps_mean"].mean()),
                              flagged=bool(at["flagged"].any())))
        implicit.append(dict(kv=float(kv), max_sweeps=int(sweeps), relaxation=float(relax),
                             tangential=str(tangential), cells=cells))
    lagged, tangential = ([r for r in implicit if (r["tangential"] == "implicit") == t] for t in (0, 1))
    sf_im, sf_tan = (sorted({c["sf"] for r in rows for c in r["cells"]}) for rows in (lagged, tangential))
    sizes = []
    other = rt[(rt["scheme"] == "explicit") & (rt["N"] != main_n) & (rt["neighbour_margin"] == margin)]
    for (kv, n), g in other.groupby(["kv", "N"], sort=True):
        sizes.append(dict(kv=float(kv), n=int(n), ratios=sorted(set(g["ratio"].astype(float))),
                          cells={float(sf): float(at["rel_error"].max())
                                 for sf, at in g.groupby("safety_factor")}))
    sf_sizes = sorted({sf for r in sizes for sf in r["cells"]})
    sf_ex = sorted({c["sf"] for r in explicit for c in r["cells"]})
    fastest = fastest_within(rt, main_n, margin, ratios)
    return dict(main_n=main_n, margin=margin, ratios=ratios, explicit=explicit,
                sf_explicit=sf_ex, implicit=lagged, sf_implicit=sf_im, tangential=tangential,
                sf_tangential=sf_tan, sizes=sizes, sf_sizes=sf_sizes,
                n_explicit=int((rt["scheme"] == "explicit").sum()),
                n_implicit=int((rt["scheme"] == "implicit").sum()),
                stability=stab.sort_values("kv").to_dict("records"),
                flags=flag_quality_context(fq), fastest=fastest)


def _with_tangential(rt: pd.DataFrame) -> pd.DataFrame:
    """The study's table with ``solver_tangential`` (older tables: implicit rows lagged)."""
    old = (rt["solver_tangential"] if "solver_tangential" in rt else pd.Series("", index=rt.index)).fillna("")
    return rt.assign(solver_tangential=old.mask((rt["scheme"] == "implicit") & (old == ""), "lagged"))


def _solver_words(max_sweeps, relaxation, tangential: str) -> str:
    """An implicit solver setting as floedem.studies.convergence.solver_label words it."""
    return (f"{int(max_sweeps)} sweeps, omega {float(relaxation):g}"
            + (", tangential implicit" if tangential == "implicit" else ""))


def fastest_within(rt: pd.DataFrame, main_n: int, margin: float, ratios: Sequence[float],
                   tolerance: Optional[float] = None, count: int = 4) -> list:
    """Per kv, the settings (scheme, safety factor, solver) run at every ratio at the main N
    whose largest error (``rel_error``) is under ``tolerance`` and none flagged, fastest
    first by the summed wall time over the ratios: at most ``count`` of them. ``tolerance``:
    the study's, from the stability table's configured error where not given."""
    tol = 0.01 if tolerance is None else tolerance
    d = rt[(rt["N"] == main_n) & (rt["neighbour_margin"] == margin)].copy()
    d = _with_tangential(d)
    d["solver"] = [("-" if s == "explicit" else _solver_words(m, r, t))
                   for s, m, r, t in zip(d["scheme"], d["solver_max_sweeps"].fillna(0),
                                         d["solver_relaxation"].fillna(0), d["solver_tangential"])]
    out = []
    for kv, g in d.groupby("kv", sort=True):
        # the explicit reference (the smallest explicit safety factor) is no setting to choose
        ref = g.loc[g["scheme"] == "explicit", "safety_factor"].min()
        g = g[~((g["scheme"] == "explicit") & (g["safety_factor"] == ref))]
        settings = []
        for (scheme, solver, sf), at in g.groupby(["scheme", "solver", "safety_factor"]):
            if at["ratio"].nunique() != len(ratios):
                continue
            if at["rel_error"].max() < tol and not at["flagged"].any():
                settings.append(dict(scheme=scheme, solver=solver, sf=float(sf),
                                     wall=float(at["wall_s"].sum()), steps=int(at["steps"].max()),
                                     error=float(at["rel_error"].max())))
        settings.sort(key=lambda s: s["wall"])
        out.append(dict(kv=float(kv), settings=settings[:count], n=len(settings)))
    return out


def flag_quality_context(fq: pd.DataFrame) -> list:
    """Per scheme and indicator: the misses and false flags at its own threshold (``own``),
    and the fewest false flags any threshold reaches with no miss; on every run of the study
    (``domain = study``, where the table has the programme's runs apart)."""
    out = []
    if "domain" in fq:
        fq = fq[fq["domain"] == "study"]
    for (scheme, name), g in fq.groupby(["scheme", "indicator"], sort=False):
        own = g[g["own"] == 1]
        clean = g[g["missed"] == 0]
        best = clean.loc[clean["false_flags"].idxmin()] if len(clean) else None
        out.append(dict(
            scheme=scheme, indicator=name, n_high=int(g["n_high"].iloc[0]),
            n_quiet=int(g["n_quiet"].iloc[0]),
            own=own.iloc[0].to_dict() if len(own) else None,
            best=best.to_dict() if best is not None else None))
    return out
