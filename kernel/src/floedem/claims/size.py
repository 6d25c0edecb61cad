"""Claim 13, from the size-check set: the doubled control area against the normal-size
samples."""

from __future__ import annotations

import math
import warnings
from typing import Optional

import numpy as np
import pandas as pd
import xarray as xr

from ..analysis import mean_se, unpaired
from .geometry import _flagged, per_seed
from .significance import LABEL_PERMUTATION, WELCH_T, Test, label_permutation, welch_df
from .verdicts import Row, Tolerances, _missing, _stat_row


def _samples(values: np.ndarray) -> np.ndarray:
    """The rows (samples) of ``values`` with a finite point."""
    return values[np.isfinite(values).any(axis=1)]


def share_inside(normal: np.ndarray, doubled: np.ndarray) -> float:
    """The share of the finite points of ``doubled`` (samples x points) inside [min, max] of
    ``normal`` (samples x points) at the same point."""
    with warnings.catch_warnings():  # a point no normal sample has is left out
        warnings.simplefilter("ignore", RuntimeWarning)
        lo, hi = np.nanmin(normal, axis=0), np.nanmax(normal, axis=0)
    valid = np.isfinite(doubled) & np.isfinite(lo)
    inside = (doubled >= lo) & (doubled <= hi)
    return float(inside[valid].mean()) if valid.any() else math.nan


def doubled_cell(sz: Optional[xr.Dataset], tol: Tolerances,
                 normal: str = "size=normal", doubled: str = "size=doubled") -> list:
    """Claim 13, like for like (per-sample values, orientations averaged, at each ratio).
    (a) The paper's range test: the share of the doubled samples' points (sigma_c and
    sigma_v at every ratio) inside [min, max] of the normal samples' values, minus the share
    (n - 1)/(n + 1) that an exchangeable draw would reach with n normal samples; its standard
    error is binomial under that null over the doubled samples, sqrt(q (1 - q) / n_doubled);
    the test permutes the labels normal and doubled over the samples (exchangeable under the
    claim; :func:`.significance.label_permutation` of :func:`share_inside`).
    (b) The size effect: per sample, the mean over the ratios of sigma / (normal mean at that
    ratio) - 1; doubled mean minus normal mean, standard error of the difference of two
    means, within ``tol.size``: Welch's t, the two one-sided tests."""
    says = "the doubled control area stays within the range of the normal-size samples"
    q_range = ("share of the doubled samples' points inside the normal samples' range, minus "
               "the exchangeable expectation (n - 1)/(n + 1)")
    q_size = "relative size effect, doubled minus normal samples, mean over ratios"
    names = ("doubled_cell_within_normal_range", "doubled_cell_size_effect_sigma_c",
             "doubled_cell_size_effect_sigma_v")
    if sz is None or normal not in sz["curve"].values or doubled not in sz["curve"].values:
        return [_missing(names[0], 13, says, q_range, "no size-check set",
                         uncertainty_from="binomial, exchangeable draws",
                         test=Test(LABEL_PERMUTATION)),
                *(_missing(n, 13, says, q_size, "no size-check set", direction="within",
                           tolerance=tol.size, uncertainty_from="seeds (two samples)",
                           test=Test(WELCH_T)) for n in names[1:])]
    inside, counts, points = [], [], []
    rows = []
    mark = _flagged(sz, (normal, doubled))
    for stress in ("sigma_c", "sigma_v"):
        nrm, dbl = per_seed(sz, normal, stress), per_seed(sz, doubled, stress)
        ratios = nrm.index.intersection(dbl.index)
        nrm, dbl = nrm.loc[ratios], dbl.loc[ratios]
        lo, hi = nrm.min(axis=1), nrm.max(axis=1)
        inside.append((dbl.ge(lo, axis=0) & dbl.le(hi, axis=0)).where(dbl.notna()))
        points.append((nrm.T.values, dbl.T.values))
        counts.append(nrm.notna().sum(axis=1).min())
        ref = nrm.mean(axis=1)
        u_n = nrm.div(ref, axis=0).mean(axis=0) - 1
        u_d = dbl.div(ref, axis=0).mean(axis=0) - 1
        e_n, e_d = mean_se(u_n.values), mean_se(u_d.values)
        rows.append(_stat_row(f"doubled_cell_size_effect_{stress}", 13, says, q_size,
                              unpaired(e_n, e_d), direction="within",
                              tolerance=tol.size, uncertainty_from="seeds (two samples)",
                              detail=f"{e_n.n} normal, {e_d.n} doubled samples", flagged=mark,
                              test=Test(WELCH_T, df=welch_df(e_n.se, e_n.n, e_d.se, e_d.n))))
    inside_all = pd.concat(inside)
    n_norm = int(min(counts)) if counts else 0
    q = (n_norm - 1) / (n_norm + 1) if n_norm > 0 else math.nan
    flags = inside_all.values.astype(float)
    flags = flags[np.isfinite(flags)]
    share = float(flags.mean()) if flags.size else math.nan
    n_dbl = int(inside_all.notna().any(axis=0).sum())
    se = math.sqrt(q * (1 - q) / n_dbl) if n_dbl and n_norm > 1 else math.nan
    k, m = int(flags.sum()), int(flags.size)
    normal_points, doubled_points = (_samples(np.hstack([p[k] for p in points])) for k in (0, 1))
    test = label_permutation(share_inside, normal_points, doubled_points)
    rows.insert(0, Row(names[0], 13, says, q_range, value=share - q, uncertainty=se,
                       n=n_dbl, uncertainty_from="binomial, exchangeable draws", test=test,
                       detail=(f"{k} of {m} doubled per-sample points inside the range of "
                               f"{n_norm} normal samples; an exchangeable draw falls inside "
                               f"with probability {q:.3g}"), flagged=mark))
    return rows
