"""The verdict of a claim and the rows of the claims table: :func:`effect` and
:func:`verdict` (docs/claims.md, "The verdict"), the settings of the claims (the tolerances
of the "nearly constant" and "close to" claims, :class:`Tolerances`; the confidence and the
stress floor, :class:`Settings`), one row (:class:`Row`, its test from
:mod:`.significance`) and the helpers that build rows."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Callable, Iterable, Mapping, Optional

import pandas as pd

from ..analysis import paired
from ..core.numbers import is_finite
from .geometry import _at
from .significance import (DEFAULT_CONFIDENCE, JACKKNIFE_T, ONE_SAMPLE_T, PAIRED_T, Test, decide,
                           t_p, t_statistic)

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
            tolerance: float = math.nan, df: float = math.inf,
            confidence: float = DEFAULT_CONFIDENCE) -> str:
    """The verdict of a t test of the effect (:func:`effect`) with standard error
    ``uncertainty`` and ``df`` degrees of freedom (infinite: a normal effect), one-sided
    (a ``within`` claim: the two one-sided tests), at ``confidence``
    (:func:`.significance.decide`); ``not resolved`` for a NaN value or uncertainty."""
    t = t_statistic(effect(value, direction, reference, tolerance), uncertainty)
    return decide(*t_p(t, df), confidence)


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of the "nearly constant" and "close to" claims (config ``claims``)."""

    major_stress: float = 0.05   # claim 7: relative change of sigma_c at uniaxial convergence
    coordination: float = 0.05   # claim 10: relative change of the coordination over a run
    origin: float = 0.05         # claim 12: distance from the origin over the isotropic point
    size: float = 0.05           # claim 13: relative size effect of the doubled cell
    aspect_ratio: float = 0.2    # claim 14: |e - 2| of the fitted Hibler ellipse
    shape_aspect_ratio: float = 0.2  # claims 15-16: change of e between two curves
    shape_distance: float = 0.02     # claims 15-16: rms difference of q(p) / P of two curves
    network: float = 0.1         # claim 10: share of the contacts lost or made over a run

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
class Settings:
    """Everything the claims take from the config (section ``claims``): the tolerances, the
    confidence of every verdict, claim 11's stress floor (the fall rate is measured over
    the part of a run where |sigma| stays above this share of its first interval's), claim
    17's number of orientation bins, and claim 9's measured step error of the failing
    fraction per kv, ((kv, relative error), ...)."""

    tolerances: Tolerances = Tolerances()
    confidence: float = DEFAULT_CONFIDENCE
    stress_floor: float = 1e-3
    orientation_bins: int = 3
    failing_step_error: tuple = ()

    def __post_init__(self):
        if not (isinstance(self.orientation_bins, int) and self.orientation_bins >= 2):
            raise ValueError(f"claims.orientation_bins must be an integer >= 2, got "
                             f"{self.orientation_bins!r}")
        for kv, e in self.failing_step_error:
            if not (is_finite(kv) and kv > 0 and is_finite(e) and e >= 0):
                raise ValueError(f"claims.failing_step_error: kv {kv!r} needs a positive kv and "
                                 f"an error >= 0, got {e!r}")
        if not (is_finite(self.confidence) and 0 < self.confidence < 1):
            raise ValueError(f"claims.confidence must lie between 0 and 1, got {self.confidence!r}")
        if not (is_finite(self.stress_floor) and 0 < self.stress_floor < 1):
            raise ValueError(f"claims.stress_floor must lie between 0 and 1, got "
                             f"{self.stress_floor!r}")

    @classmethod
    def from_config(cls, section: Optional[Mapping]) -> "Settings":
        section = dict(section or {})
        own = {k: float(section.pop(k)) for k in ("confidence", "stress_floor") if k in section}
        if "orientation_bins" in section:
            own["orientation_bins"] = int(section.pop("orientation_bins"))
        if "failing_step_error" in section:
            own["failing_step_error"] = tuple((float(r["kv"]), float(r["error"]))
                                              for r in section.pop("failing_step_error"))
        return cls(tolerances=Tolerances.from_config(section), **own)

    def step_error(self, kv: float) -> float:
        """Claim 9's relative step error of the failing fraction at ``kv`` (NaN where none
        is configured)."""
        return next((e for k, e in self.failing_step_error if math.isclose(k, kv)), math.nan)


# the t test a row takes from where its uncertainty comes from (other rows name their test)
_T_TEST_OF = {PAIRED: PAIRED_T, SEEDS: ONE_SAMPLE_T, JACKKNIFE: JACKKNIFE_T}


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
    test: Optional[Test] = None  # None: the t test of uncertainty_from, n - 1 df
    confidence: float = DEFAULT_CONFIDENCE

    @property
    def effect(self) -> float:
        return effect(self.value, self.direction, self.reference, self.tolerance)

    @property
    def test_used(self) -> Test:
        """The row's test: the one given, else the t test of its ``uncertainty_from``
        (paired seeds: paired t, seeds: one-sample t, jackknife: jackknife t) with n - 1
        degrees of freedom."""
        if self.test is not None:
            return self.test
        if self.uncertainty_from not in _T_TEST_OF:
            raise ValueError(f"claim {self.claim}: no test for uncertainty from "
                             f"{self.uncertainty_from!r}; name one")
        return Test(_T_TEST_OF[self.uncertainty_from], df=float(self.n - 1))

    @property
    def t(self) -> float:
        """effect / uncertainty for a t test, NaN for the others."""
        return t_statistic(self.effect, self.uncertainty) if self.test_used.uses_t else math.nan

    def p_values(self) -> tuple:
        """(p, p_opposite), one-sided, in and against the claimed direction."""
        test = self.test_used
        return t_p(self.t, test.df) if test.uses_t else (test.p, test.p_opposite)

    @property
    def verdict(self) -> str:
        return decide(*self.p_values(), self.confidence)

    def as_dict(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "test"}
        p, p_opposite = self.p_values()
        return {**out, "effect": self.effect, "verdict": self.verdict,
                "test": self.test_used.label(self.direction), "t": self.t, "p": p,
                "p_opposite": p_opposite}

    def at_confidence(self, confidence: float) -> "Row":
        return replace(self, confidence=float(confidence))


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
