"""The verdict of a claim and the rows of the claims table: :func:`effect` and
:func:`verdict` (docs/claims.md, "The verdict"), the tolerances of the "nearly constant"
and "close to" claims (:class:`Tolerances`), one row (:class:`Row`) and the helpers that
build rows."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Callable, Iterable, Mapping, Optional

import pandas as pd

from ..analysis import paired
from ..core.numbers import is_finite
from .geometry import _at

DIRECTIONS = ("increase", "decrease", "within")
VERDICTS = ("holds", "fails", "not resolved")

PAIRED = "paired seeds"
SEEDS = "seeds"
JACKKNIFE = "jackknife over seeds"


def effect(value: float, direction: str, reference: float = 0.0,
           tolerance: float = math.nan) -> float:
    """The effect in the claimed direction: ``value - reference`` (increase),
    ``reference - value`` (decrease), ``tolerance - |value - reference|`` (within)."""
    if direction == "increase":
        return value - reference
    if direction == "decrease":
        return reference - value
    if direction == "within":
        if not tolerance >= 0:
            raise ValueError(f"a 'within' claim needs a tolerance >= 0, got {tolerance!r}")
        return tolerance - abs(value - reference)
    raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")


def verdict(value: float, uncertainty: float, direction: str, reference: float = 0.0,
            tolerance: float = math.nan) -> str:
    """``holds`` if the effect (:func:`effect`) exceeds two standard errors, ``fails`` if it
    is below minus two, else ``not resolved`` (also for a NaN value or uncertainty)."""
    e = effect(value, direction, reference, tolerance)
    if not (math.isfinite(e) and math.isfinite(uncertainty)):
        return "not resolved"
    if uncertainty < 0:
        raise ValueError(f"an uncertainty must be >= 0, got {uncertainty}")
    if e > 2 * uncertainty:
        return "holds"
    if e < -2 * uncertainty:
        return "fails"
    return "not resolved"


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of the "nearly constant" and "close to" claims (config ``claims``)."""

    major_stress: float = 0.05   # claim 7: relative change of sigma_c at uniaxial convergence
    coordination: float = 0.05   # claim 10: relative change of the coordination over a run
    origin: float = 0.05         # claim 12: distance from the origin over the isotropic point
    size: float = 0.05           # claim 13: relative size effect of the doubled cell
    aspect_ratio: float = 0.2    # claim 14: |e - 2| of the fitted Hibler ellipse

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not (is_finite(v) and v > 0):
                raise ValueError(f"claims tolerance {f.name} must be a positive number, got {v!r}")

    @classmethod
    def from_config(cls, section: Optional[Mapping]) -> "Tolerances":
        section = dict(section or {})
        unknown = set(section) - {f.name for f in fields(cls)}
        if unknown:
            raise ValueError(f"claims: unknown tolerance(s) {sorted(unknown)}")
        return cls(**{k: float(v) for k, v in section.items()})


@dataclass(frozen=True)
class Row:
    """One row of the claims table; the verdict and the effect are computed, never given."""

    claim: str
    number: int
    paper_says: str
    quantity: str
    value: float = math.nan
    uncertainty: float = math.nan
    direction: str = "increase"
    reference: float = 0.0
    tolerance: float = math.nan
    n: int = 0
    unit: str = "1"
    uncertainty_from: str = SEEDS
    detail: str = ""
    flagged: bool = False       # a flagged run contributes (floedem.runs.flags)

    @property
    def effect(self) -> float:
        return effect(self.value, self.direction, self.reference, self.tolerance)

    @property
    def verdict(self) -> str:
        return verdict(self.value, self.uncertainty, self.direction, self.reference,
                       self.tolerance)

    def as_dict(self) -> dict:
        return {**asdict(self), "effect": self.effect, "verdict": self.verdict}


def _stat_row(claim, number, paper_says, quantity, stat, **kw) -> Row:
    """A row from a (value, uncertainty, n) triple."""
    value, se, n = stat
    return Row(claim, number, paper_says, quantity, value=float(value), uncertainty=float(se),
               n=int(n), **kw)


def _fmt(x) -> str:
    return f"{float(x):g}"


def _missing(claim, number, paper_says, quantity, reason, **kw) -> Row:
    return Row(claim, number, paper_says, quantity, detail=reason, **kw)


def _against(per: pd.DataFrame, ref: float, others: Iterable[float], cid: str, number: int,
             says: str, quantity: str, label: str, unit: str,
             flagged: Callable[[float], bool] = lambda r: False) -> list:
    """Rows ``<cid>_vs_ratio<r>``: the per-seed value at ratio ``ref`` minus that at each
    ratio of ``others`` (paired seeds), claimed positive; ``flagged(r)`` marks a row."""
    at_ref = _at(per, ref)
    rows = []
    for r in others:
        other = _at(per, r)
        rows.append(_stat_row(
            f"{cid}_vs_ratio{_fmt(r)}", number, says, quantity, paired(other, at_ref), unit=unit,
            uncertainty_from=PAIRED, detail=(f"mean {label} ratio {_fmt(ref)}: {at_ref.mean():.4g}, "
                                             f"ratio {_fmt(r)}: {other.mean():.4g} ({unit})"),
            flagged=flagged(r)))
    return rows
