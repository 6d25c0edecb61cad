"""Claims 5-9, from the damping set (Figure 3): how the normal viscosity kv moves the
points along the curve, where it moves them most, the stresses at uniaxial convergence,
the approach to the infinite-viscosity limit and the failing fraction against K."""

from __future__ import annotations

from typing import Optional

import numpy as np
import xarray as xr

from ..analysis import mean_se, paired
from .geometry import _at, _curves_by_value, _flagged, _pairs, curve_change, per_seed, positions
from .verdicts import PAIRED, Tolerances, _against, _fmt, _missing, _stat_row

UNIAXIAL = 0.0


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


def _failing_fractions(dm: xr.Dataset, kv: dict) -> dict:
    """kv -> per seed the failing fraction, mean over the ratios of the curve."""
    return {k: per_seed(dm, c, "failing_fraction").mean(axis=0, skipna=True) for k, c in kv.items()}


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
    ff = _failing_fractions(dm, kv)
    K = {k: float(np.nanmean(dm["K"].sel(curve=c).values)) for k, c in kv.items()}
    return [_stat_row(f"failing_fraction_increases_with_K_kv{_fmt(a)}_{_fmt(b)}", 9, says,
                      quantity, paired(ff[a], ff[b]), uncertainty_from=PAIRED,
                      detail=(f"K {K[a]:.4g} -> {K[b]:.4g}; mean failing fraction "
                              f"{ff[a].mean():.4g} -> {ff[b].mean():.4g}"),
                      flagged=_flagged(dm, (kv[a], kv[b])))
            for a, b in _pairs(list(kv))]


def failing_rise_beyond_step_error(dm: Optional[xr.Dataset], step_error) -> list:
    """Claim 9 on a quantity the time step cannot explain: per kv pair a < b (paired seeds),
    the per-seed change of the failing fraction (mean over the ratios) less the most the
    step's error can have added to it, f_b - f_a (1 + e_a): ``step_error(kv)`` is the
    relative amount by which the programme's step gives too low a failing fraction (config
    ``claims.failing_step_error``, measured by the run-time-against-error study, low in every
    case measured; docs/claims.md, claim 9), so the converged f_a is at most f_a (1 + e_a) and
    the converged f_b at least f_b. Increase; not resolved where kv a has no configured
    error."""
    says = ("the failing fraction increases with K = <d> e kv / P*, by more than the time "
            "step's error of the failing fraction")
    quantity = ("per-seed change of the failing fraction (mean over the ratios) between two kv, "
                "f_b - f_a (1 + e_a), e_a the most the step lowers the failing fraction at kv a")
    kv = _curves_by_value(dm)
    if len(kv) < 2:
        return [_missing("failing_fraction_rise_beyond_step_error", 9, says, quantity,
                         "fewer than two kv values", uncertainty_from=PAIRED)]
    ff = _failing_fractions(dm, kv)
    rows = []
    for a, b in _pairs(list(kv)):
        ea = step_error(a)
        cid = f"failing_fraction_rise_beyond_step_error_kv{_fmt(a)}_{_fmt(b)}"
        if not np.isfinite(ea):
            rows.append(_missing(cid, 9, says, quantity, f"no configured step error "
                                 f"(claims.failing_step_error) for kv {_fmt(a)}",
                                 uncertainty_from=PAIRED))
            continue
        margin = ff[b] - ff[a] * (1 + ea)
        rows.append(_stat_row(cid, 9, says, quantity, mean_se(margin.dropna().values),
                              uncertainty_from=PAIRED,
                              detail=(f"step error {ea:.3g} at kv = {_fmt(a)}; mean failing "
                                      f"fraction {ff[a].mean():.4g} -> {ff[b].mean():.4g}"),
                              flagged=_flagged(dm, (kv[a], kv[b]))))
    return rows
