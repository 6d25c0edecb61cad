"""Claim 17: at uniaxial convergence the increase of the fraction of failing contacts with kv
occurs primarily in the direction of the minor principal strain rate. From the contacts of
each run's last recorded interval end (:func:`floedem.claims.contacts.contact_table`): per
orientation bin of the contact normal (its angle from the minor strain-rate axis), the bin's
share of the failing fraction, failing contacts in the bin over all contacts (the shares add
up to the failing fraction), and its change from the smallest to the largest kv."""

from __future__ import annotations

import pandas as pd

from ..analysis import paired
from .contacts import n_bins, orientation_bins
from .verdicts import PAIRED, _fmt, _missing, _stat_row

UNIAXIAL = 0.0
_SAYS = ("the increase in the fraction of failing contacts (kv rising, uniaxial convergence) "
         "occurs primarily in the direction of the minor principal strain rate")
_SAYS_BIN = ("the fraction of failing contacts in this orientation rises with kv at uniaxial "
             "convergence")


def _label(lo: float, hi: float) -> str:
    return f"minor{_fmt(round(lo, 6))}_{_fmt(round(hi, 6))}"


def _shares(runs: pd.DataFrame, bins: int) -> pd.DataFrame:
    """Per seed (rows) and bin (columns), the bin's failing contacts over all contacts at the
    last record, orientations averaged."""
    total = runs["contacts_all"].astype(float)
    out = pd.DataFrame({k: runs[f"failing_{k}"] / total.where(total > 0) for k in range(bins)})
    out["seed"] = runs["seed"].values
    return out.groupby("seed").mean()


def _own(runs: pd.DataFrame, bins: int) -> pd.DataFrame:
    """Per seed (rows) and bin (columns), the bin's own failing fraction, its failing contacts
    over its contacts at the last record, orientations averaged."""
    n = {k: runs[f"contacts_{k}"] for k in range(bins)}
    out = pd.DataFrame({k: runs[f"failing_{k}"] / n[k].where(n[k] > 0) for k in range(bins)})
    out["seed"] = runs["seed"].values
    return out.groupby("seed").mean()


def _fraction(runs: pd.DataFrame, k: int) -> float:
    """The bin's own failing fraction (failing over contacts in the bin), pooled."""
    n = runs[f"contacts_{k}"].sum()
    return float(runs[f"failing_{k}"].sum() / n) if n else float("nan")


def failing_by_orientation(ct: pd.DataFrame) -> list:
    """Claim 17, per mu with at least two kv values at ratio 0 (normal cell), from the smallest
    to the largest kv: per bin the per-seed change of the bin's share of the failing fraction
    (``failing_rise_by_orientation_*``, paired seeds, increase); and the change in the bin
    along the minor axis (0 degrees from it) minus the change in each other bin
    (``failing_rise_primarily_minor_axis_*``, paired seeds, increase); and the same on the
    other reading, each bin's own failing fraction (``failing_rise_primarily_minor_axis_own_*``:
    failing over contacts in the bin, which leaves out how many contacts each orientation
    holds)."""
    q_bin = ("per-seed change of (failing contacts with the normal in the bin) / (all contacts) "
             "at the last recorded interval end, ratio 0, smallest to largest kv")
    q_claim = ("per-seed change of the bin's share of the failing fraction along the minor axis "
               "minus that in another bin, ratio 0, smallest to largest kv")
    q_own = ("per-seed change of the bin's own failing fraction (failing over contacts in the "
             "bin) along the minor axis minus that in another bin, ratio 0, smallest to largest kv")
    sub = ct[(abs(ct["ratio"] - UNIAXIAL) < 1e-9) & (ct["size"] == "normal")] if len(ct) else ct
    groups = [(mu, g) for mu, g in sub.groupby("mu") if g["kv"].nunique() >= 2] if len(sub) else []
    if not groups:
        return [_missing("failing_rise_primarily_minor_axis", 17, _SAYS, q_claim,
                         "no uniaxial-convergence runs with contact records at two kv values",
                         uncertainty_from=PAIRED)]
    bins = n_bins(ct)
    edges = orientation_bins(bins)
    rows = []
    for mu, g in groups:
        lo, hi = g["kv"].min(), g["kv"].max()
        a, b = g[g["kv"] == lo], g[g["kv"] == hi]
        sa, sb = _shares(a, bins), _shares(b, bins)
        change = (sb - sa).dropna()
        own = (_own(b, bins) - _own(a, bins)).dropna()
        tag = f"mu{_fmt(mu)}_kv{_fmt(lo)}_{_fmt(hi)}"
        mark = bool(a["flagged"].any() or b["flagged"].any())
        for k, (e0, e1) in enumerate(edges):
            rows.append(_stat_row(
                f"failing_rise_by_orientation_{tag}_{_label(e0, e1)}", 17, _SAYS_BIN, q_bin,
                paired(sa[k], sb[k]), uncertainty_from=PAIRED, flagged=mark,
                detail=(f"{e0:g} to {e1:g} degrees from the minor axis; share {sa[k].mean():.4g} "
                        f"-> {sb[k].mean():.4g}; the bin's own failing fraction "
                        f"{_fraction(a, k):.3g} -> {_fraction(b, k):.3g}")))
        for k, (e0, e1) in list(enumerate(edges))[1:]:
            rows.append(_stat_row(
                f"failing_rise_primarily_minor_axis_{tag}_vs_{_label(e0, e1)}", 17, _SAYS, q_claim,
                paired(change[k], change[0]), uncertainty_from=PAIRED, flagged=mark,
                detail=(f"mean change along the minor axis ({edges[0][0]:g} to {edges[0][1]:g} "
                        f"degrees) {change[0].mean():.4g}, at {e0:g} to {e1:g} degrees "
                        f"{change[k].mean():.4g}")))
            rows.append(_stat_row(
                f"failing_rise_primarily_minor_axis_own_{tag}_vs_{_label(e0, e1)}", 17, _SAYS,
                q_own, paired(own[k], own[0]), uncertainty_from=PAIRED, flagged=mark,
                detail=(f"mean change of the own failing fraction along the minor axis "
                        f"{own[0].mean():.4g}, at {e0:g} to {e1:g} degrees {own[k].mean():.4g}")))
    return rows
