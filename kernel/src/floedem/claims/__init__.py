"""Every claim of the paper, measured, with a verdict computed from the data
(``results/tables/claims.csv``; the definitions are in ``docs/claims.md``).

One row per claim, or per pair of friction values, per kv pair, per strain-rate ratio or per
curve where the claim is made of several comparisons. A row gives what the paper says, the
quantity measured, its value and one standard error, the test (:mod:`.significance`: a t
test with n_samples - 1 degrees of freedom, Welch's t, the two one-sided tests of a
tolerance, a permutation test over samples), its one-sided p value and the verdict at the
configured confidence (95% by default): ``holds`` when p < 1 - confidence in the claimed
direction, ``fails`` when the same holds in the opposite one, ``not resolved`` otherwise (and
whenever the uncertainty is unknown, e.g. with a single sample).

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

One concept per module:

- :mod:`.significance`: the tests and the verdict at a confidence;
- :mod:`.verdicts`: the effect, the settings (tolerances, confidence, stress floor), a row of
  the table;
- :mod:`.geometry`: a set's per-seed values and the geometry of its curves;
- :mod:`.series`: the experiments' per-interval series;
- :mod:`.contacts`: the contacts the experiments record at their first and last interval
  ends;
- :mod:`.friction` (claims 1-4, 14), :mod:`.viscosity` (5-9), :mod:`.divergence` (10-12),
  :mod:`.size` (13), :mod:`.network` (10 by the network), :mod:`.similarity` (15-16),
  :mod:`.orientation` (17): the claims, by what they test;
- :mod:`.table`: the claims table; :mod:`.drift`: the kv = 2000 drift table;
  :mod:`.paper_table`: the paper's Table 1 beside floedem's.
"""

from .significance import (LABEL_PERMUTATION, SIGN_FLIP, T_TESTS, TESTS, Test, decide,
                           label_permutation, sign_flip, t_p, welch_df)
from .verdicts import (DIRECTIONS, JACKKNIFE, PAIRED, SEEDS, VERDICTS, Row, Settings, Tolerances,
                       effect, verdict)
from .geometry import between_index, curve_change, half_breadth, per_seed, position_angle, positions
from .series import DIAGNOSTICS, RUN_KEYS, interval_table
from .friction import PURE_SHEAR, friction_breadth, friction_parts, normality, shape
from .viscosity import (UNIAXIAL, failing_fraction_with_K, failing_rise_beyond_step_error,
                        kv_moves_toward_convergence, largest_shift_at_uniaxial,
                        near_infinite_viscosity, uniaxial_stresses)
from .divergence import (contact_network, divergence_mechanism, divergent_curve_ends,
                         divergent_stress_fall, fall_rates, stress_fall_fastest)
from .size import doubled_cell
from .contacts import contact_table, count_by_orientation, turnover
from .network import network_control, network_kept
from .orientation import failing_by_orientation
from .similarity import (curve_distance, isotropic_points, kv_changes_shape, scaled_curve,
                         shape_distance, similar_across_mu)
from .table import CLAIMS_COLUMNS, claims_table, write_claims
from .paper_table import TABLE1_VS_PAPER_COLUMNS, table1_vs_paper, write_table1_vs_paper
from .drift import DRIFT_COLUMNS, kv_drift, write_kv_drift

__all__ = [
    "LABEL_PERMUTATION", "SIGN_FLIP", "T_TESTS", "TESTS", "Test", "decide", "label_permutation",
    "sign_flip", "t_p", "welch_df",
    "DIRECTIONS", "JACKKNIFE", "PAIRED", "SEEDS", "VERDICTS", "Row", "Settings", "Tolerances",
    "effect", "verdict",
    "between_index", "curve_change", "half_breadth", "per_seed", "position_angle", "positions",
    "DIAGNOSTICS", "RUN_KEYS", "interval_table",
    "PURE_SHEAR", "friction_breadth", "friction_parts", "normality", "shape",
    "UNIAXIAL", "failing_fraction_with_K", "kv_moves_toward_convergence",
    "largest_shift_at_uniaxial", "near_infinite_viscosity", "uniaxial_stresses",
    "contact_network", "divergence_mechanism", "divergent_curve_ends", "divergent_stress_fall",
    "fall_rates", "stress_fall_fastest",
    "doubled_cell",
    "contact_table", "count_by_orientation", "turnover", "network_control", "network_kept",
    "failing_by_orientation", "curve_distance", "isotropic_points", "kv_changes_shape",
    "scaled_curve", "shape_distance", "similar_across_mu", "failing_rise_beyond_step_error",
    "CLAIMS_COLUMNS", "claims_table", "write_claims",
    "TABLE1_VS_PAPER_COLUMNS", "table1_vs_paper", "write_table1_vs_paper",
    "DRIFT_COLUMNS", "kv_drift", "write_kv_drift",
]
