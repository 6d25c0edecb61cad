"""Where a divergent yield curve ends: its crossings of the stress axes and its end point
against the origin (docs/choices.md, "Measurement")."""

from __future__ import annotations

import math

import numpy as np

from .curves import isotropic_strength


def axis_intercepts(s_c, s_v, ratio, origin_tolerance: float = 0.05) -> dict:
    """Where a curve, followed from isotropic convergence towards divergence (ratio
    decreasing), meets the stress axes or the origin.

    ``sigma_c_at_sigma_v_zero``: sigma_c where sigma_v first reaches 0 (linear
    interpolation between neighbouring points; by the mirror symmetry the curve meets the
    sigma1 axis at (x, 0) and the sigma2 axis at (0, x)), with the ratio there;
    ``sigma_v_at_sigma_c_zero`` likewise. Without a crossing, ``extrapolated_*`` continues
    the last segment to sigma_v = 0. The end point, its distance from the origin and its
    stress ratio sigma_v / sigma_c are given. With ``tol`` = ``origin_tolerance`` x P
    (P: :func:`isotropic_strength`), ``crosses_axes`` is true when the curve meets an axis
    farther than ``tol`` from the origin, and ``meets_origin`` when its end point lies
    within ``tol`` of the origin **and** it crosses no axis on the way (a curve that crosses
    an axis far out and comes back to the origin does not end at the origin). A uniaxial
    (arching) end, sigma_v / sigma_c -> 0 with sigma_c finite, ends on the sigma_c axis, not
    at the origin. ``verdict`` says it in words.
    """
    s_c, s_v, ratio = (np.asarray(a, float) for a in (s_c, s_v, ratio))
    ok = np.isfinite(s_c) & np.isfinite(s_v)
    s_c, s_v, ratio = s_c[ok], s_v[ok], ratio[ok]
    order = np.argsort(-ratio, kind="stable")
    s_c, s_v, ratio = s_c[order], s_v[order], ratio[order]
    P = isotropic_strength(s_c, s_v, ratio)
    out = {"P": P}

    def crossing(f, g):
        for k in range(f.size - 1):
            if f[k] > 0 and f[k + 1] <= 0:
                w = f[k] / (f[k] - f[k + 1])
                return g[k] + w * (g[k + 1] - g[k]), ratio[k] + w * (ratio[k + 1] - ratio[k])
        if f.size and f[0] <= 0:
            return g[0], ratio[0]
        return math.nan, math.nan

    out["sigma_c_at_sigma_v_zero"], out["ratio_at_sigma_v_zero"] = crossing(s_v, s_c)
    out["sigma_v_at_sigma_c_zero"], out["ratio_at_sigma_c_zero"] = crossing(s_c, s_v)
    ext = math.nan
    if math.isnan(out["sigma_c_at_sigma_v_zero"]) and s_c.size >= 2 and s_v[-1] != s_v[-2]:
        # the line through the last two points, continued beyond the last one
        w = -s_v[-1] / (s_v[-1] - s_v[-2])
        if w > 0:
            ext = float(s_c[-1] + w * (s_c[-1] - s_c[-2]))
    out["extrapolated_sigma_c_at_sigma_v_zero"] = ext
    if s_c.size:
        out.update(end_ratio=float(ratio[-1]), end_sigma_c=float(s_c[-1]),
                   end_sigma_v=float(s_v[-1]),
                   end_distance_to_origin=float(np.hypot(s_c[-1], s_v[-1])))
    else:
        out.update(end_ratio=math.nan, end_sigma_c=math.nan, end_sigma_v=math.nan,
                   end_distance_to_origin=math.nan)
    end_stress_ratio = (out["end_sigma_v"] / out["end_sigma_c"]
                        if s_c.size and s_c[-1] != 0 else math.nan)
    x = out["sigma_c_at_sigma_v_zero"]
    y = out["sigma_v_at_sigma_c_zero"]
    tol = origin_tolerance * abs(P)
    far = [(v, out[f"ratio_at_{k}"]) for v, k in ((x, "sigma_v_zero"), (y, "sigma_c_zero"))
           if not math.isnan(v) and abs(v) > tol]
    meets_origin = not far and out["end_distance_to_origin"] <= tol
    out["meets_origin"] = bool(meets_origin)
    if meets_origin:
        verdict = "ends at the origin"
    elif far:
        verdict = f"meets the axes at {far[0][0]:.3g} (ratio {far[0][1]:.3g}), not the origin"
    elif abs(out["end_sigma_v"]) <= tol:
        verdict = (f"ends on the sigma_c axis at {out['end_sigma_c']:.3g} (uniaxial: "
                   f"sigma_v/sigma_c = {end_stress_ratio:.3g}), not the origin")
    else:
        verdict = (f"ends before the axes at ({out['end_sigma_c']:.3g}, {out['end_sigma_v']:.3g})"
                   + (f", extrapolated crossing at {ext:.3g}" if not math.isnan(ext) else ""))
    out["verdict"] = verdict
    out["crosses_axes"] = bool(far)
    out["end_stress_ratio"] = end_stress_ratio
    return out
