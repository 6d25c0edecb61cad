"""Yield curves from the experiments: principal stresses, yield-curve points and curves, and
their comparison with Hibler's ellipse, Rothrock-type curves and the normal flow rule.

Every function here is pure (numpy / xarray in, numbers out) and works from the stored
results alone: one experiment is one netCDF file with per-interval averaged stress tensors
(``stress``, ``stress_normal``, ``stress_tangential`` on dims ``interval, i, j``); one set is
one yield-curve file ``results/yield_curves/<set>.nc`` made by :func:`assemble`.
Compression and convergence are positive (docs/model.md, section 1); the measurement
choices are listed in docs/choices.md ("Measurement"). One concept per module:

- :mod:`.stresses`: principal stresses of the averaged tensors, named by role;
- :mod:`.points`: the yield-curve point of one experiment;
- :mod:`.curves`: the yield curves of one set, assembled, read back, and their points;
- :mod:`.ellipse`: Hibler's ellipse and its geometric least-squares fit;
- :mod:`.rothrock`: the teardrop and the lens (Zhang & Rothrock 2005);
- :mod:`.normality`: the normal flow rule;
- :mod:`.intercepts`: where a divergent curve meets the axes or the origin;
- :mod:`.comparison`: every comparison of one curve;
- :mod:`.tables`: the tables of ``results/tables/``;
- :mod:`.sample_fits`: the fits of every curve with their uncertainty over samples (a
  campaign's ``fits.csv``);
- :mod:`.atlas`: those fits on a grid of mu and kv (a campaign's ``yield_atlas.nc``);
- :mod:`.concentration`: strength against the area fraction over several densities (a
  campaign's ``concentration.csv``);
- :mod:`.statistics`: means and standard errors over samples, paired and unpaired
  differences, the jackknife, Richardson extrapolation.

Every public name of these modules is importable from ``floedem.analysis`` itself.
"""

from .stresses import (check_orientation, experiment_principal, interval_tensors, principal_axes,
                       principal_stresses, project_on_axes, role_stresses, symmetric_part)
from .points import NoIntervalError, interval_at, point_window, yield_point
from .curves import (CURVE_KEYS, CurvePoints, assemble, curve_flagged, curve_label, curve_points,
                     isotropic_strength, load_yield_curve, mirrored, nanstat, point_flags,
                     run_ratio)
from .ellipse import (FIT_TOLERANCE, EllipseFit, bootstrap_aspect_ratio, ellipse_closest,
                      ellipse_curve, ellipse_normal, fit_hibler_ellipse, hibler_ellipse_point)
from .rothrock import (ZR_KINDS, ZRFit, aic, fit_zr_size, polyline_distance, zr_curve, zr_misfit,
                       zr_q, zr_signed_distance)
from .normality import normality_angles, normality_floor, outward_normals
from .intercepts import axis_intercepts
from .comparison import CurveAnalysis, analyse_curve, fit_comparison
from .tables import (SIZE_CHECK_COLUMNS, TABLE1_COLUMNS, YIELD_FITS_COLUMNS,
                     divergence_intercepts, per_sample, point_vs_last, size_check,
                     size_check_verdict, table1, write_divergence_intercepts,
                     write_point_vs_last, write_size_check, write_table1, write_yield_fits,
                     yield_fits)
from .sample_fits import FITS_COLUMNS, one_sample, set_fits
from .atlas import yield_atlas
from .concentration import (HIBLER_C, PowerLaw, concentration_fits, power_law, run_values,
                            sample_values)
from .statistics import Estimate, Richardson, jackknife, mean_se, paired, richardson, unpaired

__all__ = [
    "check_orientation", "experiment_principal", "interval_tensors", "principal_axes",
    "principal_stresses", "project_on_axes", "role_stresses", "symmetric_part",
    "NoIntervalError", "interval_at", "point_window", "yield_point",
    "CURVE_KEYS", "CurvePoints", "assemble", "curve_flagged", "curve_label", "curve_points",
    "isotropic_strength", "load_yield_curve", "mirrored", "nanstat", "point_flags", "run_ratio",
    "FIT_TOLERANCE", "EllipseFit", "bootstrap_aspect_ratio", "ellipse_closest",
    "ellipse_curve", "ellipse_normal", "fit_hibler_ellipse", "hibler_ellipse_point",
    "ZR_KINDS", "ZRFit", "aic", "fit_zr_size", "polyline_distance", "zr_curve", "zr_misfit",
    "zr_q", "zr_signed_distance",
    "normality_angles", "normality_floor", "outward_normals",
    "axis_intercepts",
    "CurveAnalysis", "analyse_curve", "fit_comparison",
    "SIZE_CHECK_COLUMNS", "TABLE1_COLUMNS", "YIELD_FITS_COLUMNS", "divergence_intercepts",
    "per_sample", "point_vs_last", "size_check", "size_check_verdict", "table1",
    "write_divergence_intercepts", "write_point_vs_last", "write_size_check", "write_table1",
    "write_yield_fits", "yield_fits",
    "FITS_COLUMNS", "one_sample", "set_fits", "yield_atlas",
    "HIBLER_C", "PowerLaw", "concentration_fits", "power_law", "run_values", "sample_values",
    "Estimate", "Richardson", "jackknife", "mean_se", "paired", "richardson", "unpaired",
]
