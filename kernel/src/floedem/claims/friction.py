"""Claims 1-4 and 14, from the friction set (Figure 2, Table 1): how friction sets the
parts of the deviatoric stress, the breadth of the curve, the normality of the strain
rates, and the curve's shape against the lens, the teardrop and Hibler's ellipse."""

from __future__ import annotations

import itertools
import math
from typing import Optional

import numpy as np
import xarray as xr

from .. import analysis
from ..analysis import jackknife, mean_se, paired
from .geometry import (_at, _curves_by_value, _flagged, _mean_curve, _seeds, between_index,
                       half_breadth, per_seed)
from .significance import sign_flip
from .verdicts import JACKKNIFE, PAIRED, Tolerances, _fmt, _missing, _stat_row

PURE_SHEAR = -1.0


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


def friction_breadth(fr: Optional[xr.Dataset]) -> list:
    """Claim 3: the breadth of the yield curve perpendicular to sigma1 = sigma2 increases
    with friction, per pair of mu values (paired seeds; the half-breadth is a maximum over
    the ratios, so the sign-flip test of the per-seed changes)."""
    says = "the yield curve broadens (perpendicular to sigma1 = sigma2) with friction"
    quantity = ("per-seed change of the half-breadth, max over ratios of "
                "|sigma_c - sigma_v|/sqrt(2), between two mu values")
    curves = _curves_by_value(fr)
    if len(curves) < 2:
        return [_missing("breadth_increases", 3, says, quantity, "fewer than two mu values",
                         unit="P*/m^2", uncertainty_from=PAIRED)]
    breadth = {m: half_breadth(per_seed(fr, c, "sigma_c"), per_seed(fr, c, "sigma_v"))
               for m, c in curves.items()}
    # a maximum over the ratios per seed: the sign-flip test, not a t test
    return [_stat_row(f"breadth_increases_mu{_fmt(a)}_{_fmt(b)}", 3, says, quantity,
                      paired(breadth[a], breadth[b]), unit="P*/m^2", uncertainty_from=PAIRED,
                      detail=f"mean mu = {_fmt(a)}: {breadth[a].mean():.4g}, "
                             f"mu = {_fmt(b)}: {breadth[b].mean():.4g}",
                      flagged=_flagged(fr, (curves[a], curves[b])),
                      test=sign_flip((breadth[b] - breadth[a]).dropna().values))
            for a, b in itertools.combinations(curves, 2)]


def normality(fr: Optional[xr.Dataset], by: str = "mu") -> list:
    """Claim 4: the strain-rate vectors are not normal to the yield curve: per curve (``by``:
    ``mu`` for the friction set, Figure 2; ``kv`` for the damping set, Figure 3, "violated
    again"), the mean absolute angle between the strain-rate vector and the curve's normal
    minus the mean absolute angle the same estimate gives on an exactly normal curve (the
    estimator's floor, :func:`analysis.normality_floor`), on the mean curve; jackknife over
    seeds."""
    says = ("the strain-rate vectors are not normal to the yield curve" if by == "mu" else
            "the normal flow rule is violated again with kv (the damping set)")
    quantity = ("mean over points of |angle(strain-rate vector, outward normal)| minus the "
                "same on an exactly normal ellipse (estimator floor)")
    curves = _curves_by_value(fr)
    if not curves:
        name = "strain_rates_not_normal" if by == "mu" else "strain_rates_not_normal_damping"
        return [_missing(name, 4, says, quantity,
                         f"no {'friction' if by == 'mu' else 'damping'} set", unit="degree",
                         uncertainty_from=JACKKNIFE)]
    rows = []
    for value, curve in curves.items():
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
        rows.append(_stat_row(f"strain_rates_not_normal_{by}{_fmt(value)}", 4, says, quantity,
                              jackknife(excess, seeds), unit="degree",
                              uncertainty_from=JACKKNIFE, detail=detail,
                              flagged=_flagged(fr, (curve,))))
    return rows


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
