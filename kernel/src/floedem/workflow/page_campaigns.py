"""The campaigns' part of the results page (:mod:`.results_page`): the yield atlas's ellipse
per mu and kv, the yield curve at the other floe-size distributions beside the paper's, and
the strength against concentration (a campaign's ``fits.csv``, ``concentration.csv`` and
``concentration_fit.csv``, docs/running.md).

Like :mod:`.results_page` it reads the published tables only (pandas), so that it does not
depend on how the rest of the package is laid out."""

from __future__ import annotations

import math
from typing import Optional

import pandas as pd


def _atlas_rows(fits: pd.DataFrame) -> pd.DataFrame:
    """The curves of the atlas's sets (all of them in a table from before ``in_atlas``)."""
    return fits[fits["in_atlas"].astype(bool)] if "in_atlas" in fits else fits


def atlas_context(fits: Optional[pd.DataFrame]) -> Optional[dict]:
    """The atlas's ellipse per mu (rows) and kv (columns), and its flagged curves."""
    if fits is None:
        return None
    fits = _atlas_rows(fits)
    return dict(kv=sorted(set(fits["kv"])), rows=[
        dict(mu=mu, at={r.kv: r for r in g.itertuples()}) for mu, g in fits.groupby("mu")],
        flagged=fits[fits["flagged"]].to_dict("records"))


def distributions_context(fits: Optional[pd.DataFrame]) -> Optional[list]:
    """The curves outside the atlas at its density and at one of its (mu, kv), each after the
    atlas's curve of that (mu, kv): the yield curve at another floe-size distribution."""
    if fits is None or "in_atlas" not in fits:
        return None
    atlas = _atlas_rows(fits)
    others = fits[~fits["in_atlas"].astype(bool)
                  & fits["stop_pressure"].isin(atlas["stop_pressure"])]
    rows = []
    for (mu, kv), g in others.groupby(["mu", "kv"]):
        base = atlas[(atlas["mu"] == mu) & (atlas["kv"] == kv)]
        rows += base.to_dict("records") + g.to_dict("records")
    return rows or None


def concentration_context(densities: Optional[pd.DataFrame], fits: Optional[pd.DataFrame],
                          curves: Optional[pd.DataFrame] = None) -> Optional[dict]:
    """Per point (isotropic, pure shear) its densities and its fits by quantity; the
    preparation's jamming point; with the campaign's ``fits.csv`` (``curves``) each density's
    fitted ellipse."""
    if densities is None or fits is None:
        return None
    ellipses = []
    if curves is not None:
        at = densities.drop_duplicates("set")[["set", "mu", "kv", "area_fraction"]]
        ellipses = (at.merge(curves, on=["set", "mu", "kv"]).sort_values("area_fraction")
                    .to_dict("records"))

    def by_quantity(point):
        g = fits[fits["point"] == point]
        return {r.quantity: r for r in g.itertuples()}

    prep = by_quantity("preparation")
    jam = prep["jamming_A_J"]
    points = []
    for p, g in densities.groupby("point", sort=False):
        f = by_quantity(p)
        free = f["power_law_A_J"]
        points.append(dict(
            point=p, densities=g.to_dict("records"), fit=f,
            of_hibler=f["d_ln_P_dA_area_fraction"].value / f["hibler_C"].value,
            loosest_of_densest=g["strength"].iloc[0] / g["strength"].iloc[-1],
            # the free law's A_J from the preparation's, in their combined standard errors
            below_jamming=(jam.value - free.value) / math.hypot(jam.se, free.se),
            jamming_law_worse=f["jamming_law_rms_ln_P"].value / f["power_law_rms_ln_P"].value))
    return dict(points=points, preparation=prep, ellipses=ellipses,
                weaker=all(p["of_hibler"] < 0.5 for p in points),
                no_vanish=all(p["below_jamming"] > 2 for p in points),
                sets=list(dict.fromkeys(densities["set"])),
                stop_pressures=sorted(set(densities["stop_pressure"])))
