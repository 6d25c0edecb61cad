"""Every claim of the paper, measured, with a verdict computed from the data
(``results/tables/claims.csv``; the definitions are in ``docs/claims.md``).

One row per claim, or per pair of friction values, per kv pair, per strain-rate ratio or per
curve where the claim is made of several comparisons. A row gives what the paper says, the
quantity measured, its value and one standard error, and the verdict of :func:`verdict`:
``holds`` when the effect lies beyond two standard errors in the claimed direction,
``fails`` when beyond two in the opposite one, ``not resolved`` otherwise (and whenever the
uncertainty is unknown, e.g. with a single sample).

Uncertainties come from the spread over samples (seeds). The two orientations of a sample
are not independent, so they are averaged first (:func:`per_seed`). Every mu of a seed
relaxes from the same compacted sample and every kv runs on the same relaxed sample, so mu
and kv effects are **paired**: per-seed differences, then their mean and standard error
(:func:`floedem.analysis.paired`). Statistics of a whole averaged curve (a fitted ellipse,
normality angles) take a delete-one-seed jackknife (:func:`floedem.analysis.jackknife`).

The experiment-based claims (the contact network over a run, the divergence mechanism) and
the kv = 2000 drift table read the per-interval series of the experiment files
(:func:`interval_table`); the per-interval diagnostics ``overlaps``, ``unloaded_overlaps``,
``overlap_mean`` and ``open_area`` are optional, and a row that needs one a file lacks says
``not resolved`` with the reason.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Callable, Iterable, Mapping, Optional, Sequence

import numpy as np
import pandas as pd
import xarray as xr

from . import analysis
from .analysis import jackknife, mean_se, paired, unpaired
from .flags import is_flagged
from .io import write_csv_atomic
from .numbers import is_finite

CLAIMS_COLUMNS = ("claim", "paper_says", "quantity", "value", "uncertainty", "verdict",
                  "number", "effect", "direction", "reference", "tolerance", "n", "unit",
                  "uncertainty_from", "detail", "flagged")
DIRECTIONS = ("increase", "decrease", "within")
VERDICTS = ("holds", "fails", "not resolved")

# the per-interval diagnostics of the divergence mechanism (dims ``interval``)
DIAGNOSTICS = ("overlaps", "unloaded_overlaps", "overlap_mean", "open_area")
# |sigma| below this (P*/m^2) counts as zero in the fall rate of the divergent stresses
STRESS_FLOOR = 1e-9

PAIRED = "paired seeds"
SEEDS = "seeds"
JACKKNIFE = "jackknife over seeds"


# --------------------------------------------------------------------------------------
# the verdict
# --------------------------------------------------------------------------------------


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
    flagged: bool = False       # a flagged run contributes (floedem.flags)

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


# --------------------------------------------------------------------------------------
# per-seed values of a set
# --------------------------------------------------------------------------------------


def per_seed(yc: xr.Dataset, curve: str, name: str, normalise: bool = True) -> pd.DataFrame:
    """Per-seed values of ``<name>_raw`` on one curve: rows the strain-rate ratios with a run,
    columns the seeds, each the mean over the seed's orientations (:func:`analysis.per_sample`);
    stresses over P* when ``normalise``."""
    c = yc.sel(curve=curve)
    seeds = np.asarray(c["seed"].values)
    values = analysis.per_sample(np.asarray(c[f"{name}_raw"].values, float), seeds)
    scale = float(yc.attrs["pstar"]) if normalise and str(name).startswith("sigma") else 1.0
    df = pd.DataFrame(values / scale, index=np.asarray(yc["ratio"].values, float),
                      columns=np.unique(seeds[seeds >= 0]))
    return df.dropna(how="all")


def _curves_by_value(yc: Optional[xr.Dataset]) -> dict:
    """curve value (mu, kv, time) -> curve label, in increasing order."""
    if yc is None:
        return {}
    pairs = [(float(v), str(c)) for v, c in zip(yc["curve_value"].values, yc["curve"].values)]
    return dict(sorted(pairs))


def _fmt(x) -> str:
    return f"{float(x):g}"


def _pairs(values: Sequence[float]) -> list:
    """Neighbouring pairs and, with more than two values, the first with the last."""
    v = sorted(values)
    out = list(zip(v[:-1], v[1:]))
    if len(v) > 2:
        out.append((v[0], v[-1]))
    return out


def _at(df: pd.DataFrame, ratio: float) -> pd.Series:
    hit = np.isclose(df.index.values, ratio, atol=1e-9)
    return df.iloc[int(np.argmax(hit))] if np.any(hit) else pd.Series(dtype=float)


def _missing(claim, number, paper_says, quantity, reason, **kw) -> Row:
    return Row(claim, number, paper_says, quantity, detail=reason, **kw)


def _flagged(yc: Optional[xr.Dataset], curves: Optional[Iterable[str]] = None,
             ratios: Optional[Iterable[float]] = None) -> bool:
    """True if a flagged run contributes to the points of ``curves`` (default: all) at
    ``ratios`` (default: all) of ``yc`` (:func:`analysis.point_flags`)."""
    if yc is None:
        return False
    marks = analysis.point_flags(yc)
    labels = list(np.asarray(yc["curve"].values).astype(str))
    rows = range(len(labels)) if curves is None else [labels.index(str(c)) for c in curves]
    cols = np.ones(marks.shape[1], dtype=bool) if ratios is None else np.isclose(
        np.asarray(yc["ratio"].values, float)[:, None], np.asarray(list(ratios), float)[None, :],
        atol=1e-9).any(axis=1)
    return bool(marks[np.ix_(list(rows), cols)].any())


def _runs_flagged(iv: pd.DataFrame) -> bool:
    """True if a run of the interval table ``iv`` is flagged."""
    return bool(len(iv) and "flagged" in iv and iv["flagged"].any())


# --------------------------------------------------------------------------------------
# claims 1-4: the friction set (Figure 2, Table 1)
# --------------------------------------------------------------------------------------

PURE_SHEAR = -1.0
UNIAXIAL = 0.0


def friction_parts(fr: Optional[xr.Dataset]) -> list:
    """Claims 1-2: the normal and the tangential part of sigma1' at pure shear (Table 1's
    point) increase with friction, per pair of mu values (paired seeds)."""
    specs = ((1, "sigma_dev_normal", "normal_part_increases",
              "the normal part of sigma1' increases with friction", "normal-force part"),
             (2, "sigma_dev_tangential", "tangential_part_increases",
              "the tangential part of sigma1' increases with friction", "tangential-force part"))
    curves = _curves_by_value(fr)
    rows = []
    for number, name, cid, says, part in specs:
        quantity = (f"per-seed change of the {part} of sigma1' = (sigma_c - sigma_v)/2 at pure "
                    "shear (ratio -1) between two mu values")
        if len(curves) < 2:
            rows.append(_missing(cid, number, says, quantity, "fewer than two mu values",
                                 unit="P*/m^2", uncertainty_from=PAIRED))
            continue
        for a, b in itertools.combinations(curves, 2):
            sa, sb = (_at(per_seed(fr, curves[m], name), PURE_SHEAR) for m in (a, b))
            detail = (f"kv = {_fmt(fr['kv'].values[0])}; mean mu = {_fmt(a)}: {sa.mean():.4g}, "
                      f"mu = {_fmt(b)}: {sb.mean():.4g}" if sa.size and sb.size
                      else "no pure-shear point")
            rows.append(_stat_row(f"{cid}_mu{_fmt(a)}_{_fmt(b)}", number, says, quantity,
                                  paired(sa, sb), unit="P*/m^2", uncertainty_from=PAIRED,
                                  detail=detail, flagged=_flagged(fr, (curves[a], curves[b]),
                                                                  (PURE_SHEAR,))))
    return rows


def half_breadth(s_c: pd.DataFrame, s_v: pd.DataFrame) -> pd.Series:
    """Per seed, the largest distance of the curve from the sigma1 = sigma2 axis,
    max over the ratios of |sigma_c - sigma_v| / sqrt(2) (half the breadth of the mirrored
    curve)."""
    return ((s_c - s_v).abs() / math.sqrt(2.0)).max(axis=0, skipna=True)


def friction_breadth(fr: Optional[xr.Dataset]) -> list:
    """Claim 3: the breadth of the yield curve perpendicular to sigma1 = sigma2 increases
    with friction, per pair of mu values (paired seeds)."""
    says = "the yield curve broadens (perpendicular to sigma1 = sigma2) with friction"
    quantity = ("per-seed change of the half-breadth, max over ratios of "
                "|sigma_c - sigma_v|/sqrt(2), between two mu values")
    curves = _curves_by_value(fr)
    if len(curves) < 2:
        return [_missing("breadth_increases", 3, says, quantity, "fewer than two mu values",
                         unit="P*/m^2", uncertainty_from=PAIRED)]
    breadth = {m: half_breadth(per_seed(fr, c, "sigma_c"), per_seed(fr, c, "sigma_v"))
               for m, c in curves.items()}
    return [_stat_row(f"breadth_increases_mu{_fmt(a)}_{_fmt(b)}", 3, says, quantity,
                      paired(breadth[a], breadth[b]), unit="P*/m^2", uncertainty_from=PAIRED,
                      detail=f"mean mu = {_fmt(a)}: {breadth[a].mean():.4g}, "
                             f"mu = {_fmt(b)}: {breadth[b].mean():.4g}",
                      flagged=_flagged(fr, (curves[a], curves[b])))
            for a, b in itertools.combinations(curves, 2)]


def _mean_curve(yc: xr.Dataset, curve: str, seeds: Sequence) -> tuple:
    """(sigma_c, sigma_v, e_c, e_v, ratio) of the mean over ``seeds`` of the per-seed curve,
    stresses in P*/m^2, ratios with a value only."""
    cols = list(seeds)
    c = per_seed(yc, curve, "sigma_c")[cols].mean(axis=1)
    v = per_seed(yc, curve, "sigma_v")[cols].mean(axis=1)
    ok = np.isfinite(c) & np.isfinite(v)
    c, v = c[ok], v[ok]
    ratio = c.index.values
    e_c = yc["e_c"].sel(curve=curve, ratio=ratio).values
    e_v = yc["e_v"].sel(curve=curve, ratio=ratio).values
    return c.values, v.values, e_c, e_v, ratio


def _seeds(yc: xr.Dataset, curve: str) -> list:
    s = np.asarray(yc["seed"].sel(curve=curve).values)
    return [int(x) for x in np.unique(s[s >= 0])]


def normality(fr: Optional[xr.Dataset]) -> list:
    """Claim 4: the strain-rate vectors are not normal to the yield curve: per mu, the mean
    absolute angle between the strain-rate vector and the curve's normal minus the mean
    absolute angle the same estimate gives on an exactly normal curve (the estimator's
    floor, :func:`analysis.normality_floor`), on the mean curve; jackknife over seeds."""
    says = "the strain-rate vectors are not normal to the yield curve"
    quantity = ("mean over points of |angle(strain-rate vector, outward normal)| minus the "
                "same on an exactly normal ellipse (estimator floor)")
    curves = _curves_by_value(fr)
    if not curves:
        return [_missing("strain_rates_not_normal", 4, says, quantity, "no friction set",
                         unit="degree", uncertainty_from=JACKKNIFE)]
    rows = []
    for mu, curve in curves.items():
        def excess(seeds, curve=curve):
            c, v, e_c, e_v, ratio = _mean_curve(fr, curve, seeds)
            if ratio.size < 3:
                return math.nan
            fit = analysis.fit_hibler_ellipse(c, v)
            angles = analysis.normality_angles(c, v, e_c, e_v, ratio)
            floor = analysis.normality_floor(fit, ratio)
            return float(np.nanmean(np.abs(angles)) - np.nanmean(np.abs(floor)))

        seeds = _seeds(fr, curve)
        detail = ""
        if seeds:
            c, v, e_c, e_v, ratio = _mean_curve(fr, curve, seeds)
            if ratio.size >= 3:
                a = np.abs(analysis.normality_angles(c, v, e_c, e_v, ratio))
                f = np.abs(analysis.normality_floor(analysis.fit_hibler_ellipse(c, v), ratio))
                detail = (f"mean |angle| {np.nanmean(a):.3g}, max {np.nanmax(a):.3g}; "
                          f"floor mean {np.nanmean(f):.3g}, max {np.nanmax(f):.3g} (degrees)")
            else:
                detail = "fewer than three points"
        rows.append(_stat_row(f"strain_rates_not_normal_mu{_fmt(mu)}", 4, says, quantity,
                              jackknife(excess, seeds), unit="degree",
                              uncertainty_from=JACKKNIFE, detail=detail,
                              flagged=_flagged(fr, (curve,))))
    return rows


# --------------------------------------------------------------------------------------
# claims 5-9: the damping set (Figure 3)
# --------------------------------------------------------------------------------------


def position_angle(s_c, s_v, P):
    """Position along the curve: the angle in degrees about the centre (P/2, P/2) on the
    sigma1 = sigma2 axis, P the isotropic point's mean stress, from the direction of the
    isotropic point (0) towards the origin (180)."""
    s_c, s_v = np.asarray(s_c, float), np.asarray(s_v, float)
    along = (s_c + s_v - P) / math.sqrt(2.0)
    across = np.abs(s_c - s_v) / math.sqrt(2.0)
    return np.degrees(np.arctan2(across, along))


def positions(yc: xr.Dataset, curve: str) -> pd.DataFrame:
    """Per-seed position angles (:func:`position_angle`) of one curve's points, each seed
    about its own centre (its isotropic point / 2)."""
    c, v = per_seed(yc, curve, "sigma_c"), per_seed(yc, curve, "sigma_v")
    out = pd.DataFrame(index=c.index, columns=c.columns, dtype=float)
    for s in c.columns:
        P = analysis.isotropic_strength(c[s].values, v[s].values, c.index.values)
        out[s] = position_angle(c[s].values, v[s].values, P)
    return out


def kv_moves_toward_convergence(dm: Optional[xr.Dataset]) -> list:
    """Claim 5, per kv pair and ratio (isotropic convergence, the angle's origin, left out):
    the per-seed change of the position angle, claimed negative."""
    says = "increasing kv moves the points of a strain-rate ratio along the curve toward convergence"
    quantity = ("per-seed change of the position angle about (P/2, P/2) "
                "(0 at the isotropic point, 180 at the origin) between two kv values")
    kv = _curves_by_value(dm)
    if len(kv) < 2:
        return [_missing("kv_moves_toward_convergence", 5, says, quantity,
                         "fewer than two kv values", direction="decrease", unit="degree",
                         uncertainty_from=PAIRED)]
    pos = {k: positions(dm, c) for k, c in kv.items()}
    rows = []
    for a, b in _pairs(list(kv)):
        for r in pos[a].index:
            if np.isclose(r, 1.0):
                continue
            sa, sb = _at(pos[a], r), _at(pos[b], r)
            rows.append(_stat_row(
                f"kv_moves_toward_convergence_kv{_fmt(a)}_{_fmt(b)}_ratio{_fmt(r)}", 5, says,
                quantity, paired(sa, sb), direction="decrease", unit="degree",
                uncertainty_from=PAIRED,
                detail=f"mean angle kv = {_fmt(a)}: {sa.mean():.4g}, kv = {_fmt(b)}: {sb.mean():.4g}",
                flagged=_flagged(dm, (kv[a], kv[b]), (r, 1.0))))
    return rows


def largest_shift_at_uniaxial(dm: Optional[xr.Dataset]) -> list:
    """Claim 6, from the smallest to the largest kv: the shift towards convergence (minus
    the change of the position angle) at uniaxial convergence minus that at each other
    ratio, per seed, claimed positive."""
    says = "the largest kv shift is at uniaxial convergence"
    quantity = ("per-seed shift toward convergence (minus the change of the position angle), "
                "smallest to largest kv, at ratio 0 minus at another ratio")
    kv = _curves_by_value(dm)
    if len(kv) < 2:
        return [_missing("largest_kv_shift_at_uniaxial", 6, says, quantity,
                         "fewer than two kv values", unit="degree", uncertainty_from=PAIRED)]
    lo, hi = min(kv), max(kv)
    shift = -(positions(dm, kv[hi]) - positions(dm, kv[lo]))
    at0 = _at(shift, UNIAXIAL)
    if at0.empty:
        return [_missing("largest_kv_shift_at_uniaxial", 6, says, quantity,
                         "no uniaxial-convergence point (ratio 0)", unit="degree",
                         uncertainty_from=PAIRED)]
    others = [r for r in shift.index if not (np.isclose(r, UNIAXIAL) or np.isclose(r, 1.0))]
    return _against(shift, UNIAXIAL, others, f"largest_kv_shift_at_uniaxial_kv{_fmt(lo)}_{_fmt(hi)}",
                    6, says, quantity, "shift", unit="degree",
                    flagged=lambda r: _flagged(dm, (kv[lo], kv[hi]), (UNIAXIAL, r, 1.0)))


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


def uniaxial_stresses(dm: Optional[xr.Dataset], tol: Tolerances) -> list:
    """Claim 7 at uniaxial convergence, smallest to largest kv: sigma_v rises (paired
    change), sigma_c stays nearly constant (relative change within ``tol.major_stress``),
    and sigma_v changes more than sigma_c (change of sigma_v minus |change of sigma_c|)."""
    says = ("at uniaxial convergence the kv shift comes from the minor principal stress "
            "rising while the major stays nearly constant")
    kv = _curves_by_value(dm)
    specs = (("minor_stress_rises", "per-seed change of sigma_v at ratio 0, smallest to "
              "largest kv", dict(unit="P*/m^2")),
             ("major_stress_nearly_constant", "per-seed relative change of sigma_c at ratio 0, "
              "smallest to largest kv", dict(direction="within", tolerance=tol.major_stress)),
             ("minor_change_exceeds_major", "per-seed change of sigma_v minus |change of "
              "sigma_c| at ratio 0, smallest to largest kv", dict(unit="P*/m^2")))
    reason = "fewer than two kv values" if len(kv) < 2 else ""
    if not reason:
        lo, hi = min(kv), max(kv)
        c = {k: _at(per_seed(dm, kv[k], "sigma_c"), UNIAXIAL) for k in (lo, hi)}
        v = {k: _at(per_seed(dm, kv[k], "sigma_v"), UNIAXIAL) for k in (lo, hi)}
        if c[lo].empty or c[hi].empty:
            reason = "no uniaxial-convergence point (ratio 0)"
    if reason:
        return [_missing(cid, 7, says, q, reason, uncertainty_from=PAIRED, **kw)
                for cid, q, kw in specs]
    tag = f"ratio0_kv{_fmt(lo)}_{_fmt(hi)}"
    dc, dv = c[hi] - c[lo], v[hi] - v[lo]
    stats = (mean_se(dv.values), mean_se((dc / c[lo]).values), mean_se((dv - dc.abs()).values))
    detail = (f"sigma_c {c[lo].mean():.4g} -> {c[hi].mean():.4g}, "
              f"sigma_v {v[lo].mean():.4g} -> {v[hi].mean():.4g} (P*/m^2)")
    mark = _flagged(dm, (kv[lo], kv[hi]), (UNIAXIAL,))
    return [_stat_row(f"{cid}_{tag}", 7, says, q, stat, uncertainty_from=PAIRED, detail=detail,
                      flagged=mark, **kw)
            for (cid, q, kw), stat in zip(specs, stats)]


def curve_change(yc: xr.Dataset, a: str, b: str) -> pd.Series:
    """Per seed, the rms over the ratios both curves have of the distance between their
    points of equal ratio, sqrt(mean((dsigma_c)^2 + (dsigma_v)^2)), P*/m^2."""
    dc = per_seed(yc, b, "sigma_c") - per_seed(yc, a, "sigma_c")
    dv = per_seed(yc, b, "sigma_v") - per_seed(yc, a, "sigma_v")
    d2 = (dc ** 2 + dv ** 2).dropna(how="all")
    return np.sqrt(d2.mean(axis=0, skipna=True))


def near_infinite_viscosity(dm: Optional[xr.Dataset]) -> list:
    """Claim 8: the change of the curve over the last kv step (100 -> 2000) is smaller than
    over the first (25 -> 100): per seed, the first change minus the last, claimed positive.
    The direct test, against the extrapolated kv -> infinity limit of the implicit scheme, is
    :func:`floedem.studies.limit.claim_row` (``snakemake -j2 limit``)."""
    says = ("the kv = 2000 curve is close to the infinite-viscosity limit (argued: the "
            "100 -> 2000 change is small against 25 -> 100; tested directly against the "
            "kv = infinity limit by snakemake -j2 limit)")
    quantity = ("per-seed rms distance between points of equal ratio over the first kv step "
                "minus that over the last")
    kv = _curves_by_value(dm)
    if len(kv) < 3:
        return [_missing("kv2000_near_infinite_viscosity_limit", 8, says, quantity,
                         "fewer than three kv values", unit="P*/m^2", uncertainty_from=PAIRED)]
    k = list(kv)
    first = curve_change(dm, kv[k[0]], kv[k[1]])
    last = curve_change(dm, kv[k[-2]], kv[k[-1]])
    return [_stat_row(f"kv{_fmt(k[-1])}_near_infinite_viscosity_limit", 8, says, quantity,
                      paired(last, first), unit="P*/m^2", uncertainty_from=PAIRED,
                      detail=(f"mean change kv {_fmt(k[0])} -> {_fmt(k[1])}: {first.mean():.4g}, "
                              f"kv {_fmt(k[-2])} -> {_fmt(k[-1])}: {last.mean():.4g}; the direct test "
                              "against the kv -> infinity limit: results/tables/"
                              "kv_limit_claim.csv (snakemake -j2 limit)"),
                      flagged=_flagged(dm, (kv[k[0]], kv[k[1]], kv[k[-2]], kv[k[-1]])))]


def failing_fraction_with_K(dm: Optional[xr.Dataset]) -> list:
    """Claim 9: the failing fraction (mean over the ratios of a seed) increases with
    K = <d> e_c kv / P*, per kv pair (paired seeds)."""
    says = "the failing fraction increases with K = <d> e kv / P*"
    quantity = ("per-seed change of the failing fraction (mean over the ratios) between two "
                "kv values")
    kv = _curves_by_value(dm)
    if len(kv) < 2:
        return [_missing("failing_fraction_increases_with_K", 9, says, quantity,
                         "fewer than two kv values", uncertainty_from=PAIRED)]
    ff = {k: per_seed(dm, c, "failing_fraction").mean(axis=0, skipna=True) for k, c in kv.items()}
    K = {k: float(np.nanmean(dm["K"].sel(curve=c).values)) for k, c in kv.items()}
    return [_stat_row(f"failing_fraction_increases_with_K_kv{_fmt(a)}_{_fmt(b)}", 9, says,
                      quantity, paired(ff[a], ff[b]), uncertainty_from=PAIRED,
                      detail=(f"K {K[a]:.4g} -> {K[b]:.4g}; mean failing fraction "
                              f"{ff[a].mean():.4g} -> {ff[b].mean():.4g}"),
                      flagged=_flagged(dm, (kv[a], kv[b])))
            for a, b in _pairs(list(kv))]


# --------------------------------------------------------------------------------------
# the experiments' per-interval series (claims 10-11, the kv = 2000 drift)
# --------------------------------------------------------------------------------------

RUN_KEYS = ("mu", "kv", "n_disks", "seed", "orientation", "ratio")


def interval_table(datasets: Iterable) -> pd.DataFrame:
    """Per-interval series of experiments (datasets or paths of experiment files), one row
    per (experiment, interval): the run keys :data:`RUN_KEYS` with ``e_c``, ``e_v`` and
    ``size``; ``interval`` (0 first), ``time``; ``sigma_c``, ``sigma_v``, ``sigma_dev`` and
    ``mean_stress`` = (sigma_c + sigma_v)/2 in P*/m^2; ``coordination``, ``failing_fraction``,
    ``kinetic_energy`` (J), ``cell_area`` (m2); ``point_sigma_dev``, the run's yield point
    (:func:`analysis.yield_point`, repeated); and the diagnostics :data:`DIAGNOSTICS` (NaN
    where a file lacks them); ``flagged``, the run's flags (:func:`floedem.flags.is_flagged`).
    Two experiments with the same run keys are an error."""
    frames, seen = [], {}
    for d in datasets:
        ds = d if isinstance(d, xr.Dataset) else _open(d)
        a = ds.attrs
        key = (float(a["mu"]), float(a["kv"]), int(a["n_disks"]), int(a["seed"]),
               str(a["orientation"]), round(float(a["e_v"]) / float(a["e_c"]), 9))
        if key in seen:
            raise ValueError(f"two experiments with the same {dict(zip(RUN_KEYS, key))}")
        seen[key] = True
        ps = float(a["pstar"])
        pr = analysis.experiment_principal(ds)
        n = ds.sizes["interval"]
        df = pd.DataFrame({k: [v] * n for k, v in zip(RUN_KEYS, key)})
        df["e_c"], df["e_v"], df["size"] = float(a["e_c"]), float(a["e_v"]), str(a.get("size", "normal"))
        df["interval"] = np.arange(n)
        df["time"] = np.asarray(ds["time"].values, float)
        for name in ("sigma_c", "sigma_v", "sigma_dev"):
            df[name] = np.asarray(pr[name].values, float) / ps
        df["mean_stress"] = 0.5 * (df["sigma_c"] + df["sigma_v"])
        for name in ("coordination", "failing_fraction", "kinetic_energy"):
            df[name] = np.asarray(ds[name].values, float)
        df["cell_area"] = np.prod(np.asarray(ds["cell"].transpose("interval", "axis").values, float),
                                  axis=1)
        df["point_sigma_dev"] = analysis.yield_point(ds)["sigma_dev"] / ps
        for name in DIAGNOSTICS:
            df[name] = np.asarray(ds[name].values, float) if name in ds else math.nan
        df["flagged"] = is_flagged(a)
        frames.append(df)
    if not frames:
        return pd.DataFrame(columns=[*RUN_KEYS, "interval", "time"])
    return pd.concat(frames, ignore_index=True)


def _open(path) -> xr.Dataset:
    from .io import open_dataset

    return open_dataset(path)


def _first_last(iv: pd.DataFrame, names: Sequence[str]) -> pd.DataFrame:
    """One row per run: the run keys, the rates, and ``<name>_first`` and ``<name>_last``
    (the first and the last interval) of ``time``, ``cell_area`` and ``names``."""
    keys = list(RUN_KEYS)
    iv = iv.sort_values([*keys, "interval"])
    first = iv.groupby(keys).head(1).set_index(keys)
    last = iv.groupby(keys).tail(1).set_index(keys)
    out = first[["e_c", "e_v"]].copy()
    for name in ("time", "cell_area", *names):
        out[f"{name}_first"] = first[name]
        out[f"{name}_last"] = last[name]
    return out.reset_index()


def _seed_stat(runs: pd.DataFrame, column: str, by: Sequence[str]) -> pd.DataFrame:
    """Per group of ``by`` and seed: the mean over orientations of ``column``."""
    return runs.groupby([*by, "seed"])[column].mean().reset_index()


def contact_network(iv: pd.DataFrame, tol: Tolerances) -> list:
    """Claim 10, per (mu, kv) of the sweeps (ratios from isotropic convergence to pure shear,
    normal-size cell): per seed, the largest over the ratios of |relative change of the
    coordination from the first to the last interval| (orientations averaged), within
    ``tol.coordination``."""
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
                              flagged=_runs_flagged(sub[(sub["mu"] == mu) & (sub["kv"] == kv)])))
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
    """Claim 11, the stresses: at each net-divergent ratio of the divergence set's curves
    (one per time), the per-seed relative change of |sigma| = hypot(sigma_c, sigma_v) from
    the first to the last time (claimed negative), and the per-seed fall rate
    ln(|sigma|_first / |sigma|_last) / (t_last - t_first) at the most divergent ratio (the
    nearest to uniaxial divergence) minus at each other divergent ratio (claimed positive)."""
    says_fall = "with net divergence the stresses fall toward zero"
    says_fast = "the stresses fall fastest near uniaxial divergence"
    q_fall = "per-seed relative change of |sigma| = hypot(sigma_c, sigma_v), first to last time"
    q_fast = ("per-seed fall rate ln(|sigma|_first/|sigma|_last)/(t_last - t_first) at the most "
              "divergent ratio minus at another divergent ratio")
    times = _curves_by_value(dv)
    if len(times) < 2:
        return [_missing("divergent_stresses_fall", 11, says_fall, q_fall,
                         "fewer than two times", direction="decrease"),
                _missing("stress_fall_fastest_near_uniaxial_divergence", 11, says_fast, q_fast,
                         "fewer than two times", unit="s-1")]
    t0, t1 = min(times), max(times)
    e_c = float(np.nanmean(dv["e_c"].values))
    ratios = [float(r) for r in dv["ratio"].values if e_c * (1 + r) < 0]

    def magnitude(t):
        c, v = per_seed(dv, times[t], "sigma_c"), per_seed(dv, times[t], "sigma_v")
        return np.hypot(c, v)

    if not ratios:
        return [_missing("divergent_stresses_fall", 11, says_fall, q_fall,
                         "no net-divergent ratio", direction="decrease")]
    m0, m1 = magnitude(t0), magnitude(t1)
    rate = np.log(np.maximum(m0, STRESS_FLOOR) / np.maximum(m1, STRESS_FLOOR)) / (t1 - t0)
    rows = []
    for r in sorted(ratios, reverse=True):
        a, b = _at(m0, r), _at(m1, r)
        rows.append(_stat_row(f"divergent_stresses_fall_ratio{_fmt(r)}", 11, says_fall, q_fall,
                              mean_se((b / a - 1).dropna().values), direction="decrease",
                              detail=f"mean |sigma| t = {_fmt(t0)} s: {a.mean():.4g}, "
                                     f"t = {_fmt(t1)} s: {b.mean():.4g} (P*/m^2)",
                              flagged=_flagged(dv, (times[t0], times[t1]), (r,))))
    most = min(ratios)
    others = [r for r in sorted(ratios, reverse=True) if r != most]
    return rows + _against(rate, most, others, f"stress_fall_fastest_at_ratio{_fmt(most)}", 11,
                           says_fast, q_fast, "rate", unit="s-1",
                           flagged=lambda r: _flagged(dv, (times[t0], times[t1]), (most, r)))


# --------------------------------------------------------------------------------------
# claim 12: where the divergent curves end
# --------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------
# claim 13: the doubled cell
# --------------------------------------------------------------------------------------


def doubled_cell(sz: Optional[xr.Dataset], tol: Tolerances,
                 normal: str = "size=normal", doubled: str = "size=doubled") -> list:
    """Claim 13, like for like (per-sample values, orientations averaged, at each ratio).
    (a) The paper's range test: the share of the doubled samples' points (sigma_c and
    sigma_v at every ratio) inside [min, max] of the normal samples' values, minus the share
    (n - 1)/(n + 1) that an exchangeable draw would reach with n normal samples; its standard
    error is binomial under that null over the doubled samples, sqrt(q (1 - q) / n_doubled).
    (b) The size effect: per sample, the mean over the ratios of sigma / (normal mean at that
    ratio) - 1; doubled mean minus normal mean, standard error of the difference of two
    means, within ``tol.size``."""
    says = "the doubled control area stays within the range of the normal-size samples"
    q_range = ("share of the doubled samples' points inside the normal samples' range, minus "
               "the exchangeable expectation (n - 1)/(n + 1)")
    q_size = "relative size effect, doubled minus normal samples, mean over ratios"
    names = ("doubled_cell_within_normal_range", "doubled_cell_size_effect_sigma_c",
             "doubled_cell_size_effect_sigma_v")
    if sz is None or normal not in sz["curve"].values or doubled not in sz["curve"].values:
        return [_missing(names[0], 13, says, q_range, "no size-check set",
                         uncertainty_from="binomial, exchangeable draws"),
                *(_missing(n, 13, says, q_size, "no size-check set", direction="within",
                           tolerance=tol.size) for n in names[1:])]
    inside, counts = [], []
    rows = []
    mark = _flagged(sz, (normal, doubled))
    for stress in ("sigma_c", "sigma_v"):
        nrm, dbl = per_seed(sz, normal, stress), per_seed(sz, doubled, stress)
        ratios = nrm.index.intersection(dbl.index)
        nrm, dbl = nrm.loc[ratios], dbl.loc[ratios]
        lo, hi = nrm.min(axis=1), nrm.max(axis=1)
        inside.append((dbl.ge(lo, axis=0) & dbl.le(hi, axis=0)).where(dbl.notna()))
        counts.append(nrm.notna().sum(axis=1).min())
        ref = nrm.mean(axis=1)
        u_n = nrm.div(ref, axis=0).mean(axis=0) - 1
        u_d = dbl.div(ref, axis=0).mean(axis=0) - 1
        e_n, e_d = mean_se(u_n.values), mean_se(u_d.values)
        rows.append(_stat_row(f"doubled_cell_size_effect_{stress}", 13, says, q_size,
                              unpaired(e_n, e_d), direction="within",
                              tolerance=tol.size, uncertainty_from="seeds (two samples)",
                              detail=f"{e_n.n} normal, {e_d.n} doubled samples", flagged=mark))
    inside_all = pd.concat(inside)
    n_norm = int(min(counts)) if counts else 0
    q = (n_norm - 1) / (n_norm + 1) if n_norm > 0 else math.nan
    flags = inside_all.values.astype(float)
    flags = flags[np.isfinite(flags)]
    share = float(flags.mean()) if flags.size else math.nan
    n_dbl = int(inside_all.notna().any(axis=0).sum())
    se = math.sqrt(q * (1 - q) / n_dbl) if n_dbl and n_norm > 1 else math.nan
    k, m = int(flags.sum()), int(flags.size)
    rows.insert(0, Row(names[0], 13, says, q_range, value=share - q, uncertainty=se,
                       n=n_dbl, uncertainty_from="binomial, exchangeable draws",
                       detail=(f"{k} of {m} doubled per-sample points inside the range of "
                               f"{n_norm} normal samples; an exchangeable draw falls inside "
                               f"with probability {q:.3g}"), flagged=mark))
    return rows


# --------------------------------------------------------------------------------------
# claim 14: the shape
# --------------------------------------------------------------------------------------


def between_index(s_c, s_v, ratio) -> float:
    """Where a curve lies between the lens (0) and the teardrop (1) of the same isotropic
    point P: sum(q - q_lens) / sum(q_teardrop - q_lens) over the points, q = |s_c - s_v|/2
    at p = (s_c + s_v)/2 (the two curves meet at the ends, where the weight vanishes)."""
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    s_c, s_v, ratio = s_c[ok], s_v[ok], ratio[ok]
    if s_c.size == 0:
        return math.nan
    P = analysis.isotropic_strength(s_c, s_v, ratio)
    p, q = 0.5 * (s_c + s_v), 0.5 * np.abs(s_c - s_v)
    lens, tear = analysis.zr_q(p, P, "lens"), analysis.zr_q(p, P, "teardrop")
    w = float(np.sum(tear - lens))
    return float(np.sum(q - lens)) / w if w > 0 else math.nan


def shape(fr: Optional[xr.Dataset], tol: Tolerances) -> list:
    """Claim 14, per mu: the curve lies between the lens and the teardrop
    (:func:`between_index` per seed, within 0.5 of 0.5); the fitted Hibler ellipse's aspect
    ratio is within ``tol.aspect_ratio`` of 2 (jackknife); and on equal terms (Akaike's
    criterion, :func:`analysis.aic`) the ellipse (2 parameters) fits the mean curve better
    than the teardrop and the lens with their fitted size (1 parameter) (jackknife)."""
    says_between = "the yield curve lies between Rothrock's teardrop and lens"
    says_e = "the yield curve is close to Hibler's 2:1 ellipse"
    says_aic = "the yield curve is closer to Hibler's ellipse than to a Rothrock curve"
    q_between = ("per seed, sum(q - q_lens)/sum(q_teardrop - q_lens) over the points, same "
                 "isotropic point (0 lens, 1 teardrop)")
    q_e = "aspect ratio e of the Hibler ellipse fitted to the mean curve"
    curves = _curves_by_value(fr)
    if not curves:
        return [_missing("shape_between_teardrop_and_lens", 14, says_between, q_between,
                         "no friction set", direction="within", reference=0.5, tolerance=0.5)]
    rows = []
    for mu, curve in curves.items():
        tag = f"mu{_fmt(mu)}"
        c, v = per_seed(fr, curve, "sigma_c"), per_seed(fr, curve, "sigma_v")
        w = [between_index(c[s].values, v[s].values, c.index.values) for s in c.columns]
        mark = _flagged(fr, (curve,))
        rows.append(_stat_row(f"shape_between_teardrop_and_lens_{tag}", 14, says_between,
                              q_between, mean_se(w), direction="within", reference=0.5,
                              tolerance=0.5, flagged=mark))
        seeds = _seeds(fr, curve)

        def fitted(seeds, curve=curve):
            s_c, s_v, _, _, ratio = _mean_curve(fr, curve, seeds)
            if ratio.size < 3:
                return None
            e = analysis.fit_hibler_ellipse(s_c, s_v)
            P = analysis.isotropic_strength(s_c, s_v, ratio)
            zr = {k: analysis.fit_zr_size(s_c, s_v, k, P0=P) for k in ("teardrop", "lens")}
            floor = 1e-9 * max(abs(P), 1.0)
            n = ratio.size
            return {"e": e.e, "ellipse": analysis.aic(e.rms, n, 2, floor),
                    **{k: analysis.aic(f.rms, n, f.n_params, floor) for k, f in zr.items()}}

        def stat(key, seeds):
            f = fitted(seeds)
            return math.nan if f is None else (f["e"] if key == "e" else f[key] - f["ellipse"])

        full = fitted(seeds) if seeds else None
        rows.append(_stat_row(f"shape_close_to_hibler_2to1_ellipse_{tag}", 14, says_e, q_e,
                              jackknife(lambda s: stat("e", s), seeds), direction="within",
                              reference=2.0, tolerance=tol.aspect_ratio,
                              uncertainty_from=JACKKNIFE, flagged=mark))
        for kind in ("teardrop", "lens"):
            rows.append(_stat_row(
                f"ellipse_fits_better_than_{kind}_{tag}", 14, says_aic,
                f"AIC of the {kind} with fitted size (1 parameter) minus AIC of the ellipse "
                "(2 parameters), mean curve", jackknife(lambda s, k=kind: stat(k, s), seeds),
                uncertainty_from=JACKKNIFE,
                detail=(f"AIC ellipse {full['ellipse']:.4g}, {kind} {full[kind]:.4g}"
                        if full else "fewer than three points"), flagged=mark))
    return rows


# --------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------


def claims_table(curves: Mapping[str, xr.Dataset], sweeps: Iterable = (),
                 divergence: Iterable = (), tolerances: Tolerances = Tolerances()) -> pd.DataFrame:
    """Every claim (:data:`CLAIMS_COLUMNS`, one row per comparison). ``curves``: yield-curve
    datasets by set (``friction``, ``damping``, ``divergence``, ``size_check``; a missing set
    gives rows that are not resolved); ``sweeps``: the sweep experiments (claim 10);
    ``divergence``: the divergence experiments (claim 11's mechanism). Experiments are
    datasets, paths, or already an :func:`interval_table`."""
    fr, dm = curves.get("friction"), curves.get("damping")
    dv, sz = curves.get("divergence"), curves.get("size_check")
    iv_sweep = sweeps if isinstance(sweeps, pd.DataFrame) else interval_table(sweeps)
    iv_div = divergence if isinstance(divergence, pd.DataFrame) else interval_table(divergence)
    rows = [*friction_parts(fr), *friction_breadth(fr), *normality(fr),
            *kv_moves_toward_convergence(dm), *largest_shift_at_uniaxial(dm),
            *uniaxial_stresses(dm, tolerances), *near_infinite_viscosity(dm),
            *failing_fraction_with_K(dm), *contact_network(iv_sweep, tolerances),
            *divergent_stress_fall(dv), *divergence_mechanism(iv_div),
            *divergent_curve_ends(dv, tolerances), *doubled_cell(sz, tolerances),
            *shape(fr, tolerances)]
    ids = [r.claim for r in rows]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ValueError(f"claims: duplicate claim ids {dup}")
    return pd.DataFrame([r.as_dict() for r in rows], columns=list(CLAIMS_COLUMNS))


def write_claims(curves: Mapping[str, xr.Dataset], path, **kw) -> Path:
    """Write :func:`claims_table` as CSV with :data:`CLAIMS_COLUMNS`."""
    return write_csv_atomic(claims_table(curves, **kw), path)


# --------------------------------------------------------------------------------------
# the drift of the kv = 2000 runs
# --------------------------------------------------------------------------------------

DRIFT_COLUMNS = ("ratio", "interval", "time", "n_runs",
                 "sigma_dev", "sigma_dev_std", "sigma_c", "sigma_c_std", "sigma_v", "sigma_v_std",
                 "mean_stress", "mean_stress_std", "isotropic_point",
                 "failing_fraction", "failing_fraction_std", "kinetic_energy", "kinetic_energy_std",
                 "sigma_dev_minus_last", "sigma_dev_minus_last_std",
                 "point_sigma_dev", "point_minus_last", "point_minus_last_std", "flagged")


def kv_drift(sweeps, kv: float, mu: float) -> pd.DataFrame:
    """The drift of the runs at ``kv`` and ``mu`` (normal-size cell) over their intervals:
    per (ratio, interval), mean over the runs (samples x orientations) and standard
    deviation (ddof = 1) of sigma1' = (sigma_c - sigma_v)/2, sigma_c, sigma_v, the mean
    stress (sigma_c + sigma_v)/2 (``isotropic_point``: its value at ratio 1 in that
    interval), the failing fraction, the kinetic energy (J) and sigma1' minus the last
    interval's; and per ratio the yield point's sigma1' (the mean of the intervals after the
    first) and how far it lies from the last interval (``point_minus_last``); ``flagged``: a
    flagged run at that ratio. Stresses in P*/m^2; :data:`DRIFT_COLUMNS`."""
    iv = sweeps if isinstance(sweeps, pd.DataFrame) else interval_table(sweeps)
    if len(iv):
        iv = iv[np.isclose(iv["kv"], kv) & np.isclose(iv["mu"], mu) & (iv["size"] == "normal")]
    if not len(iv):
        raise ValueError(f"kv drift: no experiments at kv = {kv:g}, mu = {mu:g}")
    iv = iv.sort_values([*RUN_KEYS, "interval"]).copy()
    run = iv.groupby(list(RUN_KEYS))
    last_dev = run["sigma_dev"].transform("last")
    iv["sigma_dev_minus_last"] = iv["sigma_dev"] - last_dev
    iv["point_minus_last"] = iv["point_sigma_dev"] - last_dev
    is_last = iv["interval"] == run["interval"].transform("max")
    g = iv.groupby(["ratio", "interval"])
    out = g["time"].mean().to_frame()
    out["n_runs"] = g.size()
    for name in ("sigma_dev", "sigma_c", "sigma_v", "mean_stress", "failing_fraction",
                 "kinetic_energy", "sigma_dev_minus_last"):
        out[name] = g[name].mean()
        out[f"{name}_std"] = g[name].std(ddof=1)
    out["point_sigma_dev"] = g["point_sigma_dev"].mean()
    out["flagged"] = g["flagged"].any() if "flagged" in iv else False
    point = iv[is_last].groupby("ratio")["point_minus_last"].agg(["mean", lambda x: x.std(ddof=1)])
    point.columns = ["point_minus_last", "point_minus_last_std"]
    out = out.reset_index().merge(point, on="ratio", how="left")
    iso = out[np.isclose(out["ratio"], 1.0)].set_index("interval")["mean_stress"]
    out["isotropic_point"] = out["interval"].map(iso)
    return out.sort_values(["ratio", "interval"], ascending=[False, True],
                           ignore_index=True).reindex(columns=list(DRIFT_COLUMNS))


def write_kv_drift(sweeps, path, kv: float, mu: float) -> Path:
    """Write :func:`kv_drift` as CSV with :data:`DRIFT_COLUMNS`."""
    return write_csv_atomic(kv_drift(sweeps, kv, mu), path)
