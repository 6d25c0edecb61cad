"""Hibler's (1979) elliptical yield curve: its geometry and its least-squares fit.

The ellipse (s1 + s2 - P)^2 + e^2 (s1 - s2)^2 = P^2, compression positive, in the plane of
the principal stresses. The fit (:func:`fit_hibler_ellipse`, docs/choices.md,
"Measurement") minimises the **geometric** residual, the signed orthogonal distance from
each point to the ellipse, over P and e (``scipy.optimize.least_squares``, Levenberg-Marquardt,
started from the linear algebraic fit). Fitting the mirrored curve equals fitting the points
with |sigma1 - sigma2| because the ellipse is symmetric about sigma1 = sigma2. The
uncertainty of e is a bootstrap over runs (:func:`bootstrap_aspect_ratio`); a linearised
estimate from the residuals is also returned.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .curves import nanstat

# termination of the fit: tight enough that P and e are those of the minimum to rounding
FIT_TOLERANCE = 1e-14


def hibler_ellipse_point(P, e, ratio):
    """The point (sigma_c, sigma_v) of Hibler's ellipse
    (s1 + s2 - P)^2 + e^2 (s1 - s2)^2 = P^2 where the outward normal is parallel to the
    strain-rate vector (1, ratio), i.e. where the normal flow rule puts strain-rate ratio
    ``ratio``."""
    r = np.asarray(ratio, dtype=float)
    k = 2.0 * P / np.sqrt((1 + r) ** 2 + (1 - r) ** 2 / e ** 2)
    u = P + 0.5 * k * (1 + r)       # s1 + s2
    d = 0.5 * k * (1 - r) / e ** 2  # s1 - s2
    return 0.5 * (u + d), 0.5 * (u - d)


def ellipse_curve(P, e, n: int = 721):
    """Points (s1, s2) around the whole ellipse, for drawing."""
    t = np.linspace(0.0, 2 * np.pi, n)
    x = P / math.sqrt(2) * (1 + np.cos(t))          # along the diagonal
    y = P / (math.sqrt(2) * e) * np.sin(t)           # across it
    return (x + y) / math.sqrt(2), (x - y) / math.sqrt(2)


def _closest_axis_aligned(y0, y1, e0, e1):
    """Closest point (x0, x1) of the ellipse (x0/e0)^2 + (x1/e1)^2 = 1 (e0 >= e1) to points
    (y0, y1) in the first quadrant (D. Eberly, "Distance from a point to an ellipse")."""
    x0 = np.empty_like(y0)
    x1 = np.empty_like(y1)
    a = (y1 > 0) & (y0 > 0)
    b = (y1 > 0) & (y0 <= 0)
    c = y1 <= 0
    if np.any(a):
        z0, z1 = y0[a] / e0, y1[a] / e1
        g = z0 ** 2 + z1 ** 2 - 1
        r0 = (e0 / e1) ** 2
        n0 = r0 * z0
        # G(s) = (n0/(s+r0))^2 + (z1/(s+1))^2 - 1 is convex and decreasing for s > -1, and
        # G(z1 - 1) >= 0: Newton from there climbs to the root without overshooting
        # (Eberly bisects the same bracket, slower)
        hi = np.where(g < 0, 0.0, np.hypot(n0, z1) - 1.0)
        s = np.array(_newton_root(n0, z1, float(r0), hi))
        x0[a] = r0 * y0[a] / (s + r0)
        x1[a] = y1[a] / (s + 1)
    if np.any(b):
        x0[b] = 0.0
        x1[b] = e1
    if np.any(c):
        numer, denom = e0 * y0[c], e0 ** 2 - e1 ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            xde = np.where(numer < denom, numer / np.where(denom > 0, denom, 1.0), 1.0)
        x0[c] = e0 * xde
        x1[c] = e1 * np.sqrt(np.clip(1 - xde ** 2, 0.0, None))
    return x0, x1


def _newton_root(n0, z1, r0: float, hi) -> list:
    """The root s of G(s) = (n0/(s+r0))^2 + (z1/(s+1))^2 - 1 of every point, Newton from
    s = z1 - 1 capped at ``hi``, all points stepped together until every step is below
    1e-15 relative. On Python floats, one point at a time: the same IEEE operations as numpy's
    (x ** 2 in numpy is x * x; min, max and comparisons agree on finite values), at a tenth of
    the cost on the few points of a fit. Where a value is not finite, or a division is by
    zero, the points go through numpy's scalars instead, which follow numpy's rules for
    infinities and NaN."""
    finite = all(np.all(np.isfinite(v)) for v in (n0, z1, hi)) and math.isfinite(r0)
    if finite:
        try:
            return _newton_steps(n0.tolist(), z1.tolist(), r0, hi.tolist(), min, max)
        except ZeroDivisionError:
            pass
    with np.errstate(all="ignore"):
        return _newton_steps(list(n0), list(z1), np.float64(r0), list(hi), np.minimum, np.maximum)


def _newton_steps(n0: list, z1: list, r0, hi: list, minimum, maximum) -> list:
    s = [z - 1.0 for z in z1]
    for _ in range(100):
        done = True
        for i, si in enumerate(s):
            p, q = si + r0, si + 1.0
            a0, a1 = n0[i] / p, z1[i] / q
            a0, a1 = a0 * a0, a1 * a1
            G = a0 + a1 - 1.0
            step = -G / (-2.0 * (a0 / p + a1 / q)) if G > 0 else 0.0
            s[i] = minimum(si + step, hi[i])
            done = done and step <= 1e-15 * maximum(abs(s[i]), 1.0)
        if done:
            break
    return s


def ellipse_closest(s1, s2, P, e):
    """Closest points of Hibler's ellipse to (s1, s2) and the signed orthogonal distance
    (positive outside). Returns ``(c1, c2, distance)``."""
    s1, s2 = np.atleast_1d(np.asarray(s1, float)), np.atleast_1d(np.asarray(s2, float))
    rt2 = math.sqrt(2.0)
    X = (s1 + s2) / rt2 - P / rt2            # along the diagonal, from the centre
    Y = (s1 - s2) / rt2                      # across the diagonal
    A, B = P / rt2, P / (rt2 * e)            # semi-axes
    if A >= B:
        cx, cy = _closest_axis_aligned(np.abs(X), np.abs(Y), A, B)
    else:
        cy, cx = _closest_axis_aligned(np.abs(Y), np.abs(X), B, A)
    cx, cy = np.copysign(cx, X), np.copysign(cy, Y)
    inside = (X / A) ** 2 + (Y / B) ** 2 < 1
    dist = np.hypot(X - cx, Y - cy) * np.where(inside, -1.0, 1.0)
    c1 = ((cx + A) + cy) / rt2
    c2 = ((cx + A) - cy) / rt2
    return c1, c2, dist


def ellipse_normal(s1, s2, P, e):
    """Unit outward normal of Hibler's ellipse at its point closest to (s1, s2)."""
    c1, c2, _ = ellipse_closest(s1, s2, P, e)
    u, d = c1 + c2 - P, c1 - c2
    g1, g2 = u + e ** 2 * d, u - e ** 2 * d   # gradient of the ellipse function / 2
    norm = np.hypot(g1, g2)
    return g1 / norm, g2 / norm


@dataclass(frozen=True)
class EllipseFit:
    """Least-squares Hibler ellipse. ``residuals`` are signed orthogonal distances (positive
    outside), in the units of the points; ``rms`` their root mean square; ``cov_unit`` the
    covariance of (P, e) per unit residual variance, (J^T J)^-1 at the solution, so
    ``sigma**2 * cov_unit`` is the linearised covariance for points with noise ``sigma``;
    ``converged`` the solver's success and ``iterations`` its evaluations of the residuals."""

    P: float
    e: float
    rms: float
    residuals: np.ndarray
    n_points: int
    cov_unit: np.ndarray
    converged: bool
    iterations: int

    @property
    def P_std(self) -> float:
        """Linearised standard error of P from the residual scatter."""
        return self._std(0)

    @property
    def e_std(self) -> float:
        """Linearised standard error of e from the residual scatter."""
        return self._std(1)

    def _std(self, k: int) -> float:
        dof = self.n_points - 2
        if dof <= 0:
            return math.nan
        s2 = float(np.sum(self.residuals ** 2)) / dof
        return math.sqrt(s2 * self.cov_unit[k, k])


def _algebraic_start(s1, s2):
    """Linear least squares of the expanded ellipse u^2 = 2P u - e^2 w (u = s1 + s2,
    w = (s1 - s2)^2): a starting point for the geometric fit."""
    u, w = s1 + s2, (s1 - s2) ** 2
    (a, b), *_ = np.linalg.lstsq(np.column_stack([u, -w]), u ** 2, rcond=None)
    P = a / 2 if a > 0 else max(float(np.max(u)) / 2, 1e-12)
    e = math.sqrt(b) if b > 0 else 1.0
    return P, e


def fit_hibler_ellipse(s1, s2, max_iter: int = 200) -> EllipseFit:
    """Fit (s1 + s2 - P)^2 + e^2 (s1 - s2)^2 = P^2 to points (compression positive).

    Geometric least squares: the sum of squared orthogonal distances, over log P and log e
    (positive by construction) by Levenberg-Marquardt (``scipy.optimize.least_squares``,
    MINPACK, tolerances :data:`FIT_TOLERANCE`, at most ``max_iter`` evaluations), started from
    the algebraic fit. The derivative of a signed distance d is dF/dtheta / |grad F| at the
    closest point, F the ellipse function. NaN points are dropped; needs at least two points.

    Give each measured point once: the mirrored curve has the same least-squares solution
    (the ellipse is symmetric about s1 = s2, so a mirror lies as far from it as its point)
    but would count every point twice in the residual-based standard errors."""
    s1, s2 = np.asarray(s1, float).ravel(), np.asarray(s2, float).ravel()
    ok = np.isfinite(s1) & np.isfinite(s2)
    s1, s2 = s1[ok], s2[ok]
    if s1.size < 2:
        raise ValueError(f"fit_hibler_ellipse needs at least 2 points, got {s1.size}")
    P0, e0 = _algebraic_start(s1, s2)
    last = {}

    def closest(th):
        """ellipse_closest at the log parameters ``th``: MINPACK asks for the residuals and
        the Jacobian at the same parameters, so the last one is kept."""
        key = (float(th[0]), float(th[1]))
        if last.get("th") != key:
            last.update(th=key, closest=ellipse_closest(s1, s2, math.exp(key[0]), math.exp(key[1])))
        return last["closest"]

    def res(th):
        return closest(th)[2].copy()

    def jac(th):
        P, e = math.exp(th[0]), math.exp(th[1])
        c1, c2, _ = closest(th)
        u, d = c1 + c2, c1 - c2
        grad = 2 * np.hypot((u - P) + e ** 2 * d, (u - P) - e ** 2 * d)
        # dF/dP = -2u, dF/de = 2 e d^2; times P, e for the log parameters
        return np.column_stack([-2 * u * P / grad, 2 * e * d ** 2 * e / grad])

    sol = least_squares(res, np.log([P0, e0]), jac=jac, method="lm", xtol=FIT_TOLERANCE,
                        ftol=FIT_TOLERANCE, gtol=FIT_TOLERANCE, max_nfev=max_iter)
    th, r = sol.x, sol.fun
    P, e = math.exp(th[0]), math.exp(th[1])
    J = jac(th)
    # from log parameters to (P, e)
    D = np.diag([P, e])
    with np.errstate(all="ignore"):
        try:
            cov_log = np.linalg.inv(J.T @ J)
        except np.linalg.LinAlgError:
            cov_log = np.full((2, 2), np.nan)
    return EllipseFit(P=P, e=e, rms=float(np.sqrt(np.mean(r ** 2))), residuals=r,
                      n_points=int(s1.size), cov_unit=D @ cov_log @ D,
                      converged=bool(sol.success), iterations=int(sol.nfev))


def bootstrap_aspect_ratio(raw_c: np.ndarray, raw_v: np.ndarray, ratio: np.ndarray,
                           n_boot: int = 200, seed: int = 0) -> np.ndarray:
    """Aspect ratios e of ellipses fitted to bootstrap replicates of a curve: the runs
    (sample x orientation, the columns of ``raw_c``/``raw_v``) are resampled with
    replacement, and each point is the mean over the runs drawn (a point with none of its
    runs drawn is left out of that replicate). Empty with fewer than two runs."""
    n_run = raw_c.shape[1]
    if n_run < 2 or n_boot <= 0:
        return np.array([])
    rng = np.random.default_rng(seed)
    es = []
    for _ in range(n_boot):
        k = rng.integers(0, n_run, n_run)
        c, v = nanstat(raw_c[:, k], "mean"), nanstat(raw_v[:, k], "mean")
        if np.sum(np.isfinite(c) & np.isfinite(v)) < 3:
            continue
        es.append(fit_hibler_ellipse(c, v).e)
    return np.array(es)
