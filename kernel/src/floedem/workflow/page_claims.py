"""The claims' part of the results page (:mod:`.results_page`): the claims table grouped by
the paper's claim number with its tests, the verdicts that change from the programme's
samples to the strong target's (``claims_<n>_samples.csv``), and the paper's Table 1 beside
floedem's with the standard error over samples (``table1_vs_paper.csv``).

Like :mod:`.results_page` it reads the published tables only (pandas and
:mod:`floedem.data.paper`), so that it does not depend on how the rest of the package is laid
out. A table published before the claims had their tests (no ``p`` column) is shown with the
rule it was made with."""

from __future__ import annotations

import math
from typing import Optional

import pandas as pd

from ..data import paper

VERDICT_NAMES = ("holds", "fails", "not resolved")
TEST_COLUMNS = ("test", "t", "p", "p_opposite", "confidence")


def _with_tests(claims: pd.DataFrame) -> pd.DataFrame:
    """The claims table with the test columns (NaN or empty where it predates them)."""
    claims = claims.assign(detail=claims["detail"].astype(object).fillna(""),
                           paper_says=claims["paper_says"].astype(object).fillna(""))
    for name in TEST_COLUMNS:
        if name not in claims:
            claims[name] = "" if name == "test" else math.nan
    return claims.assign(test=claims["test"].astype(object).fillna(""))


def claims_context(claims: pd.DataFrame) -> dict:
    """The claims table, grouped by the paper's claim number, with the verdict counts;
    ``tested``: the table has its tests (a ``p`` column), ``confidence`` theirs."""
    tested = "p" in claims
    claims = _with_tests(claims)
    groups = []
    for number, g in claims.groupby("number", sort=True):
        counts = g["verdict"].value_counts()
        groups.append(dict(number=int(number), says=list(dict.fromkeys(g["paper_says"])),
                           rows=g.to_dict("records"),
                           counts={v: int(counts.get(v, 0)) for v in VERDICT_NAMES}))
    counts = claims["verdict"].value_counts()
    fails = claims[claims["verdict"] == "fails"].to_dict("records")
    unresolved = claims[claims["verdict"] == "not resolved"].to_dict("records")
    confidence = float(claims["confidence"].dropna().iloc[0]) if tested and \
        claims["confidence"].notna().any() else math.nan
    tests = sorted({str(t).split(" (")[0] for t in claims["test"] if t})
    return dict(groups=groups, n=len(claims), fails=fails, unresolved=unresolved,
                n_holds=int(counts.get("holds", 0)), n_fails=int(counts.get("fails", 0)),
                n_unresolved=int(counts.get("not resolved", 0)), tested=tested,
                confidence=confidence, tests=tests)


def samples_context(few: pd.DataFrame, many: Optional[pd.DataFrame]) -> Optional[dict]:
    """The strong target's claims (``many``, None where not published) against the
    programme's (``few``): the number of samples of each, the verdict counts, and every row
    whose verdict differs, with both p values."""
    if many is None:
        return None
    few, many = _with_tests(few).set_index("claim"), _with_tests(many).set_index("claim")
    both = few.index.intersection(many.index)
    changed = []
    for cid in both:
        a, b = few.loc[cid], many.loc[cid]
        if a["verdict"] != b["verdict"]:
            changed.append(dict(claim=cid, number=int(b["number"]), before=a["verdict"],
                                after=b["verdict"], p_before=a["p"], p_after=b["p"],
                                t_before=a["t"], t_after=b["t"], value=b["value"],
                                uncertainty=b["uncertainty"], unit=b["unit"]))
    counts = many.loc[both, "verdict"].value_counts()
    return dict(n_few=int(few["n"].max()), n_many=int(many["n"].max()), n_rows=len(both),
                changed=sorted(changed, key=lambda r: (r["number"], r["claim"])),
                counts={v: int(counts.get(v, 0)) for v in VERDICT_NAMES})


def paper_table_context(t: Optional[pd.DataFrame]) -> Optional[dict]:
    """``table1_vs_paper.csv`` (None where not published): its rows, the calibrated one
    (the total at :data:`floedem.data.paper.CALIBRATION_MU`) marked, and the predictions
    whose difference lies beyond two standard errors."""
    if t is None:
        return None
    rows = t.sort_values(["mu", "part"], key=lambda c: c.map(
        {"normal": 0, "tangential": 1, "total": 2}) if c.name == "part" else c).to_dict("records")
    for r in rows:
        r["calibrated"] = r["part"] == "total" and abs(r["mu"] - paper.CALIBRATION_MU) < 1e-12
        se = r["uncertainty"]
        r["z"] = r["difference"] / se if se == se and se > 0 else math.nan
    predictions = [r for r in rows if not r["calibrated"]]
    return dict(rows=rows, n_predictions=len(predictions),
                beyond=[r for r in predictions if abs(r["z"]) > 2],
                calibrated=next((r for r in rows if r["calibrated"]), None))
