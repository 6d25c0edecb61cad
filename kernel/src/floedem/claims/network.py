"""Claim 10 by the contact network itself: of the contacts recorded at the end of a run's
first interval, the share gone at the end of its last, and the share of new ones
(:func:`floedem.claims.contacts.contact_table`), between isotropic convergence and pure shear;
and the control that can fail, the divergent runs, where the same measure must see the
network change."""

from __future__ import annotations

import pandas as pd

from ..analysis import mean_se
from .contacts import share
from .significance import sign_flip
from .verdicts import SEEDS, Tolerances, _fmt, _missing, _stat_row

_SAYS = ("strain rates between isotropic convergence and pure shear leave the contact "
         "network nearly constant")
_SAYS_CONTROL = "control: net divergence changes the contact network (the measure can see it)"
# what each row counts: the column of contact_table over n_first
_KINDS = (("kept", "lost", "contacts of the first interval end gone at the last"),
          ("made", "made", "contacts at the last interval end not there at the first"))


def _per_seed(runs: pd.DataFrame, column: str, by) -> pd.DataFrame:
    """Per group of ``by`` and seed: the mean over orientations of the share ``column``."""
    return runs.assign(x=share(runs, column)).groupby([*by, "seed"])["x"].mean().reset_index()


def _sweeps(ct: pd.DataFrame) -> pd.DataFrame:
    if not len(ct):
        return ct
    return ct[(ct["ratio"] >= -1 - 1e-9) & (ct["ratio"] <= 1 + 1e-9) & (ct["size"] == "normal")]


def network_kept(ct: pd.DataFrame, tol: Tolerances) -> list:
    """Claim 10, per (mu, kv) of the sweeps (ratios 1 to -1, normal-size cell): per seed the
    largest over the ratios of the share of the first interval end's contacts lost by the last
    (``contact_network_kept``), and of the share made (``contact_network_made``), both over the
    first's count and within ``tol.network``; a maximum over the ratios, so the sign-flip test
    of the per-seed margins to the tolerance."""
    sub = _sweeps(ct)
    if not len(sub):
        return [_missing(f"contact_network_{name}", 10, _SAYS, f"per seed, largest over ratios "
                         f"of the share of {what}", "no sweep experiments with contact records",
                         direction="within", tolerance=tol.network)
                for name, _, what in _KINDS]
    rows = []
    for name, column, what in _KINDS:
        quantity = f"per seed, the largest over ratios of the share of {what}"
        per = _per_seed(sub, column, ["mu", "kv", "ratio"])
        for (mu, kv), g in per.groupby(["mu", "kv"]):
            worst = g.groupby("seed")["x"].max()
            by_ratio = g.groupby("ratio")["x"].mean().sort_index(ascending=False)
            runs = sub[(sub["mu"] == mu) & (sub["kv"] == kv)]
            detail = (f"intervals {int(runs['interval_first'].min())} -> "
                      f"{int(runs['interval_last'].max())}; mean share per ratio: " + ", ".join(
                          f"{_fmt(r)}: {x:.3g}" for r, x in by_ratio.items()))
            rows.append(_stat_row(f"contact_network_{name}_mu{_fmt(mu)}_kv{_fmt(kv)}", 10, _SAYS,
                                  quantity, mean_se(worst.values), direction="within",
                                  tolerance=tol.network, detail=detail,
                                  flagged=bool(runs["flagged"].any()),
                                  test=sign_flip(tol.network - worst.values)))
    return rows


def network_control(ct: pd.DataFrame, tol: Tolerances) -> list:
    """Claim 10's control, per net-divergent ratio (e_c + e_v < 0) of the runs with records:
    per seed the share of the first interval end's contacts lost by the last, beyond
    ``tol.network`` (seeds; increase from the tolerance). Where it fails, the measure does not
    see the divergent runs change either, and claim 10's rows mean little."""
    quantity = "per seed, share of the contacts of the first interval end gone at the last"
    sub = ct[(ct["e_c"] + ct["e_v"]) < 0] if len(ct) else ct
    if not len(sub):
        return [_missing("contact_network_changes_under_divergence", 10, _SAYS_CONTROL, quantity,
                         "no divergence experiments with contact records",
                         reference=tol.network)]
    per = _per_seed(sub, "lost", ["ratio"])
    made = _per_seed(sub, "made", ["ratio"])
    rows = []
    for ratio in sorted(per["ratio"].unique(), reverse=True):
        g = per[per["ratio"] == ratio].set_index("seed")["x"]
        m = made[made["ratio"] == ratio]["x"]
        runs = sub[sub["ratio"] == ratio]
        rows.append(_stat_row(f"contact_network_changes_under_divergence_ratio{_fmt(ratio)}", 10,
                              _SAYS_CONTROL, quantity, mean_se(g.values), reference=tol.network,
                              uncertainty_from=SEEDS,
                              detail=(f"kv = {_fmt(runs['kv'].iloc[0])}; mean share made "
                                      f"{m.mean():.3g}"),
                              flagged=bool(runs["flagged"].any())))
    return rows
