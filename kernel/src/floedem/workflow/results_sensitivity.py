"""The results page's model-sensitivity section (:mod:`floedem.workflow.results_page`), from
``tables/model_sensitivity.csv``: the choices changed one at a time at one mu, and the readings
of the model on the whole friction set (:mod:`floedem.studies.readings`), judged against the
paper's tangential share. Like the page's module it reads tables only: the standard library,
pandas and :mod:`floedem.data.paper`."""

from __future__ import annotations

import math
from typing import Optional

import pandas as pd

from ..data import paper


def _reading_rows(sens: pd.DataFrame) -> pd.Series:
    """True on the readings' rows (a table from before the readings has none)."""
    if "reading" not in sens:
        return pd.Series(False, index=sens.index)
    return sens["reading"].fillna("").astype(str) != ""


def sensitivity_context(sens: pd.DataFrame) -> dict:
    """The choices changed one at a time: each change of the total against the default, and
    whether it lies beyond two standard errors; the readings' context (``readings``)."""
    choices = sens[~_reading_rows(sens)]
    default = choices[choices["variant"] == "default"].iloc[0].to_dict()
    rows = choices[choices["variant"] != "default"].to_dict("records")
    for r in rows:
        r["beyond_2se"] = abs(r["delta_total"]) > 2 * r["delta_total_se"]
        r["relative"] = r["delta_total"] / default["sigma1_dev_total"]
    largest = sorted(rows, key=lambda r: -abs(r["relative"]))
    return dict(default=default, rows=rows, beyond=[r for r in rows if r["beyond_2se"]],
                largest=largest, readings=readings_context(sens[_reading_rows(sens)]))


def readings_context(rows: pd.DataFrame) -> Optional[dict]:
    """Per reading variant (the default reading first) its rows by mu, each with the tangential
    share's standard error (the tangential part's, over the total), its distance from the
    paper's share against the default reading's, and ``toward`` (closer to the paper's than
    the default by more than two of those standard errors) or ``away``; per variant the mu
    where it moves toward, the mu with a flagged run, its largest change of the total and of
    the aspect ratio, and its cost relative to the default's (CPU seconds). None without
    readings."""
    if not len(rows):
        return None
    rows = rows.sort_values(["recalibrated", "mu"], kind="stable")
    base = {float(r.mu): r for r in rows[rows.reading == "default"].itertuples()}
    variants = []
    for name, g in rows.groupby("variant", sort=False):
        per_mu = []
        for r in g.sort_values("mu").itertuples():
            d = base[float(r.mu)]
            se = r.sigma1_dev_tangential_se / r.sigma1_dev_total
            gap, gap_default = (abs(r.tangential_share - r.paper_tangential_share),
                                abs(d.tangential_share - d.paper_tangential_share))
            row = r._asdict()
            row.update(share_se=se, gap=gap, gap_default=gap_default,
                       toward=gap < gap_default - 2 * se, away=gap > gap_default + 2 * se)
            per_mu.append(row)
        first = per_mu[0]
        variants.append(dict(
            variant=name, reading=first["reading"], recalibrated=bool(first["recalibrated"]),
            setting=first["setting"], contradicts=_text(first["contradicts"]),
            stop_pressure=first["stop_pressure"], rows=per_mu,
            toward=[r["mu"] for r in per_mu if r["toward"]],
            away=[r["mu"] for r in per_mu if r["away"]],
            flagged=[r["mu"] for r in per_mu if bool(r.get("flagged", False))],
            largest_total=max((r["delta_total"] for r in per_mu), key=abs),
            largest_aspect=max((r["delta_aspect_ratio"] for r in per_mu), key=abs),
            cost=_cost(first, base[float(first["mu"])])))
    paper_share = {r.mu: r.tangential / r.total for r in paper.TABLE1}
    return dict(variants=variants, paper_share=paper_share,
                toward=[v for v in variants if v["toward"]],
                default=next(v for v in variants if v["reading"] == "default"))


def _cost(row: dict, default) -> float:
    """The reading's CPU seconds over the default's (the kernel's wall seconds in a table
    without CPU seconds)."""
    cpu, base = row.get("cpu_seconds", math.nan), getattr(default, "cpu_seconds", math.nan)
    if isinstance(cpu, float) and math.isfinite(cpu) and math.isfinite(base) and base > 0:
        return cpu / base
    return row["kernel_seconds"] / default.kernel_seconds


def _text(v) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
