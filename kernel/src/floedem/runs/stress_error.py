"""The error of a stress point against a reference: of the mean stress and of sigma1'.

With p = (sigma_c + sigma_v) / 2 the mean stress and s = sigma1' = (sigma_c - sigma_v) / 2 the
deviatoric stress (docs/model.md, section 5), both errors are relative to the reference's
mean stress:

    rel_error_mean = |p - p_ref| / |p_ref|,   rel_error_dev = |s - s_ref| / |p_ref|,
    rel_error = max(rel_error_mean, rel_error_dev)   (the error a tolerance applies to).

Relative to p_ref because sigma1' is near zero in isotropic convergence, and because the
larger principal stress is about three times sigma1' in pure shear. The run-time-against-error
study (:mod:`floedem.studies.convergence`) measures its runs with it, the half-step check
(:mod:`floedem.runs.step_check`) its change at half the step.
"""

from __future__ import annotations

import numpy as np


def stress_differences(sigma_c, sigma_v, ref_c, ref_v) -> tuple:
    """``(|p - p_ref|, |s - s_ref|)``: the differences of the mean stress
    p = (sigma_c + sigma_v) / 2 and of the deviatoric stress s = sigma1' = (sigma_c - sigma_v) / 2."""
    c, v = np.asarray(sigma_c, dtype=float), np.asarray(sigma_v, dtype=float)
    rc, rv = np.asarray(ref_c, dtype=float), np.asarray(ref_v, dtype=float)
    return 0.5 * np.abs((c + v) - (rc + rv)), 0.5 * np.abs((c - v) - (rc - rv))


def relative_to(difference, scale):
    """``difference / |scale|``, 0 where the difference is 0 (also where the scale is)."""
    d = np.asarray(difference, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(d == 0, 0.0, d / np.abs(np.asarray(scale, dtype=float)))


def rel_errors(sigma_c, sigma_v, ref_c, ref_v) -> tuple:
    """The errors of the mean stress p = (sigma_c + sigma_v) / 2 and of the deviatoric stress
    s = sigma1' = (sigma_c - sigma_v) / 2, both relative to the reference's mean stress:
    ``(|p - p_ref| / |p_ref|, |s - s_ref| / |p_ref|)``. Relative to p_ref, not to s_ref,
    because sigma1' is near zero in isotropic convergence, where an error relative to it
    means nothing; not to the larger principal stress, which in pure shear is about three
    times sigma1' and so hides a third of its error. A difference of zero is an error of zero
    (also where p_ref is zero)."""
    scale = 0.5 * (np.asarray(ref_c, dtype=float) + np.asarray(ref_v, dtype=float))
    d_mean, d_dev = stress_differences(sigma_c, sigma_v, ref_c, ref_v)
    return relative_to(d_mean, scale), relative_to(d_dev, scale)


def rel_error(sigma_c, sigma_v, ref_c, ref_v):
    """The error the tolerance applies to: the larger of the two errors of
    :func:`rel_errors` (mean stress and sigma1', both relative to the reference's mean
    stress)."""
    mean, dev = rel_errors(sigma_c, sigma_v, ref_c, ref_v)
    return np.maximum(mean, dev)
