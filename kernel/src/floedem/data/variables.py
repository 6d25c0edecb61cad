"""The registry of the netCDF variables floedem writes: per kind of file, name ->
:class:`Var` (dims, units, long_name).

Every writer takes the dimensions and the attributes ``units`` and ``long_name`` of its
variables from here, so that a variable is described once and ``results/README.md`` can be
checked against one table. The groups:

- :data:`STATE`: a stored state (the disks and their contact history) in every sample file;
- :data:`SAMPLE_HISTORY`: a sample's compaction history, stored as ``compaction_<name>``;
- :data:`INTERVAL` and :data:`IMPLICIT`: the per-interval averages of an experiment (the
  second only for the implicit scheme); :data:`RECORD`: its contacts at recorded interval
  ends;
- :data:`POINT`: the yield-curve point of an experiment, the variables of a yield-curve file
  (:func:`floedem.analysis.assemble` adds ``_raw``, ``_std``, ... beside them);
- :data:`SENSITIVITY_RUN`, :data:`SENSITIVITY_SAMPLE` and :data:`SENSITIVITY_VARIANT`: the
  model-sensitivity study's per-run scalars and per-seed samples of a variant, and the
  per-run deviatoric stresses of every variant;
- :data:`FLAG_RUN`: the per-run flag records of in-memory runs (``run_<name>``);
- :data:`STUDY_RUN` and :data:`STUDY_WINDOW`: the run-time-against-error study's runs;
- :data:`ATLAS`: a campaign's yield atlas over mu and kv (each with ``<name>_standard_error``).

A new kind of file adds its own group (a module-level dict of :class:`Var`, named in
:data:`GROUPS`); a name may appear in several groups, with the dims of each file.
"""

from __future__ import annotations

from typing import NamedTuple


class Var(NamedTuple):
    """One netCDF variable: its dimensions, ``units`` and ``long_name`` (unpacks as a tuple)."""

    dims: tuple
    units: str
    long_name: str

    @property
    def attrs(self) -> dict:
        """The attributes written with the variable."""
        return {"units": self.units, "long_name": self.long_name}


STATE = {
    "x": Var(("disk", "axis"), "m", "disk centre position"),
    "v": Var(("disk", "axis"), "m s-1", "peculiar velocity at the half step"),
    "omega": Var(("disk",), "rad s-1", "angular velocity at the half step"),
    "radius": Var(("disk",), "m", "disk radius"),
    "mass": Var(("disk",), "kg", "disk mass (unit thickness)"),
    "inertia": Var(("disk",), "kg m2", "moment of inertia about the disk centre"),
    "cell": Var(("axis",), "m", "periodic cell side length"),
    "pairs": Var(("pair", "pair_end"), "1", "near-neighbour pair (disk indices i < j)"),
    "shifts": Var(("pair", "pair_end"), "1", "periodic image of disk j, in cell lengths"),
    "ft": Var(("pair",), "N", "tangential contact force history (on j along t)"),
    "fstate": Var(("pair",), "1", "normal force state: 0 none, 1 creeping, 2 failing"),
    "disp": Var(("disk", "axis"), "m", "peculiar displacement since the last neighbour refresh"),
    "growth": Var(("axis",), "1", "growth of space since the last neighbour refresh"),
    "fn": Var(("pair",), "N", "normal contact force of the last implicit step (solver warm start)"),
}

# keyed by <name>; the file's variable is compaction_<name>
_COMPACTION = ("compaction_interval",)
SAMPLE_HISTORY = {
    "time": Var(_COMPACTION, "s", "end of compaction interval"),
    "pressure": Var(_COMPACTION, "N m-1",
                    "interval mean pressure (sigma_xx + sigma_yy) / 2 during compaction"),
    "area_fraction": Var(_COMPACTION, "1", "area fraction at the interval end during compaction"),
    "coordination": Var(_COMPACTION, "1", "interval mean coordination number during compaction"),
    "kinetic_energy": Var(_COMPACTION, "J", "kinetic energy at the interval end during compaction"),
}

INTERVAL = {
    "time": Var(("interval",), "s", "end of the averaging interval"),
    "stress": Var(("interval", "i", "j"), "N m-1", "average stress tensor (compression positive)"),
    "stress_normal": Var(("interval", "i", "j"), "N m-1",
                         "average stress tensor, normal-force part"),
    "stress_tangential": Var(("interval", "i", "j"), "N m-1",
                             "average stress tensor, tangential-force part"),
    "contacts": Var(("interval",), "1", "mean number of contacts"),
    "coordination": Var(("interval",), "1", "mean coordination number 2 contacts / N"),
    "failing_fraction": Var(("interval",), "1", "fraction of contacts at the plastic limit"),
    "chatter": Var(("interval",), "1",
                   "mean number per step of contacts whose normal force flipped between 0 and P*"),
    "chatter_fraction": Var(("interval",), "1", "chatter over the mean number of contacts"),
    "kinetic_energy": Var(("interval",), "J", "mean kinetic energy (peculiar and rotational)"),
    "area_fraction": Var(("interval",), "1", "area fraction at the interval end"),
    "cell": Var(("interval", "axis"), "m", "cell side lengths at the interval end"),
    # the contact network at the interval end (results/README.md)
    "overlaps": Var(("interval",), "1",
                    "overlapping pairs (centre distance below r_i + r_j) at the interval end"),
    "unloaded_overlaps": Var(("interval",), "1",
                             "overlapping pairs at the interval end with no normal force: "
                             "separating, so eq. (4) gives none at the end state"),
    "overlap_mean": Var(("interval",), "1",
                        "mean overlap r_i + r_j - distance of the overlapping pairs at the "
                        "interval end, over the sample's mean diameter (0 if none)"),
    "open_area": Var(("interval",), "m2",
                     "void area at the interval end: cell area minus disk areas plus the "
                     "pairwise lens areas"),
    "open_area_fraction": Var(("interval",), "1", "open_area over the cell area"),
}

# the implicit scheme's solver, per interval (floedem.core.Phase.scheme = "implicit")
IMPLICIT = {
    "solver_sweeps": Var(("interval",), "1", "mean number of solver sweeps per step"),
    "solver_sweeps_max": Var(("interval",), "1", "most solver sweeps in one step"),
    "solver_residual": Var(("interval",), "1",
                           "largest final solver residual of a step, in units of P*"),
    "slip_reversal": Var(("interval",), "1",
                         "mean number per step of contacts whose tangential force jumped from "
                         "one Coulomb cap to the opposite one"),
    "slip_reversal_fraction": Var(("interval",), "1",
                                  "slip_reversal over the mean number of contacts"),
}

# the contacts recorded at interval ends (floedem.runs.experiment.Experiment.record_intervals), a
# CF contiguous ragged array: record_count(record) counts each record's rows of record_contact
_RECORD_CONTACT = ("record_contact",)
RECORD = {
    "record_interval": Var(("record",), "1", "interval at whose last step the contacts are "
                                             "recorded (0 the first)"),
    "record_time": Var(("record",), "s", "time at the start of the recorded step"),
    "record_count": Var(("record",), "1", "contacts recorded at the step: overlapping pairs "
                                          "(centre distance below r_i + r_j)"),
    "record_pairs": Var(_RECORD_CONTACT + ("pair_end",), "1", "disks in contact (i, j)"),
    "record_normal": Var(_RECORD_CONTACT + ("axis",), "1", "unit normal from i to j"),
    "record_fn": Var(_RECORD_CONTACT, "N", "normal contact force (P* where failing)"),
}

# the yield-curve point (floedem.analysis.yield_point), as the mean over the runs of a
# (curve, ratio) in a yield-curve file
_CURVE_RATIO = ("curve", "ratio")
POINT = {
    "sigma_c": Var(_CURVE_RATIO, "N m-1", "principal stress on the constant-strain-rate axis"),
    "sigma_v": Var(_CURVE_RATIO, "N m-1", "principal stress on the variable-strain-rate axis"),
    "sigma_dev": Var(_CURVE_RATIO, "N m-1", "deviatoric principal stress (sigma_c - sigma_v)/2"),
    "sigma_c_normal": Var(_CURVE_RATIO, "N m-1", "normal-force part of sigma_c"),
    "sigma_v_normal": Var(_CURVE_RATIO, "N m-1", "normal-force part of sigma_v"),
    "sigma_dev_normal": Var(_CURVE_RATIO, "N m-1",
                            "normal-force part of the deviatoric principal stress"),
    "sigma_c_tangential": Var(_CURVE_RATIO, "N m-1", "tangential-force part of sigma_c"),
    "sigma_v_tangential": Var(_CURVE_RATIO, "N m-1", "tangential-force part of sigma_v"),
    "sigma_dev_tangential": Var(_CURVE_RATIO, "N m-1",
                                "tangential-force part of the deviatoric principal stress"),
    "angle": Var(_CURVE_RATIO, "degree", "rotation of the principal stress axes from the x/y axes"),
    "failing_fraction": Var(_CURVE_RATIO, "1", "fraction of contacts at the plastic limit P*"),
    "coordination": Var(_CURVE_RATIO, "1", "coordination number 2 contacts / N"),
    "sigma_c_last": Var(_CURVE_RATIO, "N m-1", "sigma_c of the last averaging interval alone"),
    "sigma_v_last": Var(_CURVE_RATIO, "N m-1", "sigma_v of the last averaging interval alone"),
    "sigma_dev_last": Var(_CURVE_RATIO, "N m-1",
                          "deviatoric principal stress of the last interval alone"),
    "e_c": Var(_CURVE_RATIO, "s-1", "constant principal strain rate (convergence positive)"),
    "e_v": Var(_CURVE_RATIO, "s-1", "variable principal strain rate (convergence positive)"),
}

# the per-run scalars a sensitivity variant keeps from each experiment's attributes
_SEED_ORIENTATION = ("seed", "orientation")
SENSITIVITY_RUN = {
    "dt": Var(_SEED_ORIENTATION, "s", "time step"),
    "steps": Var(_SEED_ORIENTATION, "1", "time steps"),
    "chatter_flagged": Var(_SEED_ORIENTATION, "1",
                           "1 where the experiment flagged chatter (past the step limit)"),
    "wall_time_s": Var(_SEED_ORIENTATION, "s", "kernel wall time of the experiment"),
}

# the relaxed sample of each seed of a sensitivity variant
SENSITIVITY_SAMPLE = {
    "sample_area_fraction": Var(("seed",), "1", "area fraction of the relaxed sample"),
    "sample_coordination": Var(("seed",), "1", "coordination number of the relaxed sample"),
    "sample_overlap_mean": Var(("seed",), "1", "mean overlap of the relaxed sample over <d>"),
}

# the sensitivity study's per-run deviatoric stress of every variant, sigma_dev_<part>
_VARIANT_RUN = ("variant", "seed", "orientation")
SENSITIVITY_VARIANT = {
    "sigma_dev_normal": Var(_VARIANT_RUN, "N m-1", "normal-force part of the deviatoric "
                            "principal stress (sigma_c - sigma_v)/2"),
    "sigma_dev_tangential": Var(_VARIANT_RUN, "N m-1", "tangential-force part of the "
                                "deviatoric principal stress (sigma_c - sigma_v)/2"),
    "sigma_dev_total": Var(_VARIANT_RUN, "N m-1",
                           "deviatoric principal stress (sigma_c - sigma_v)/2"),
}

# the per-run records of in-memory runs (the calibration's and sensitivity's experiments):
# variables run_<name>, read back by floedem.runs.flags.runs_of
_RUN = ("run",)
FLAG_RUN = {
    "kv": Var(_RUN, "N s m-1", "viscous coefficient of the run"),
    "ratio": Var(_RUN, "1", "strain-rate ratio e_v / e_c of the run"),
    "orientation": Var(_RUN, "1", "axis of the constant strain rate of the run"),
    "seed": Var(_RUN, "1", "sample seed of the run"),
    "safety_factor": Var(_RUN, "1", "time-step safety factor of the run"),
    "chatter": Var(_RUN, "1", "chatter statistic of the run: largest chatter_fraction after the "
                              "first interval"),
    "step_check_flagged": Var(_RUN, "1", "1 where the run's half-step check exceeds its threshold "
                                         "in a run that chatters (floedem.runs.step_check)"),
    "chatter_flagged": Var(_RUN, "1", "1 where the run's chatter exceeds the threshold "
                                      "(floedem.runs.checks.CHATTER_THRESHOLD)"),
    "above_stable_limit": Var(_RUN, "1", "1 where the run's safety factor exceeds 1 (eq. 10)"),
    "slip_flagged": Var(_RUN, "1", "1 where the run's slip reversals exceed the implicit scheme's "
                                   "threshold (floedem.runs.checks.SLIP_THRESHOLD)"),
    "step_checked": Var(_RUN, "1", "1 where the run had the half-step check (then chatter_flagged "
                                   "does not flag it)"),
}

# the run-time-against-error study (floedem.studies.convergence): per run, and the half-step
# check at each candidate window
_RUN_WINDOW = ("run", "window")
STUDY_RUN = {
    "kind": Var(_RUN, "1", "sweep, bisection, margin or perturbed"),
    "scheme": Var(_RUN, "1", "time scheme: explicit or implicit (floedem.Phase.scheme)"),
    "solver_max_sweeps": Var(_RUN, "1", "implicit solver: most sweeps per step (0 for explicit)"),
    "solver_relaxation": Var(_RUN, "1", "implicit solver: over-relaxation omega (NaN for explicit)"),
    "solver_tolerance": Var(_RUN, "1", "implicit solver: residual that ends a step's sweeps, "
                                       "units of P* (NaN for explicit)"),
    "solver_sweeps_mean": Var(_RUN, "1", "implicit solver: mean sweeps per step (NaN for explicit)"),
    "solver_tangential": Var(_RUN, "1", "implicit solver: the tangential force lagged or implicit "
                                        "(empty for explicit)"),
    "solver_residual_max": Var(_RUN, "1", "implicit solver: largest final residual of a step, "
                                          "units of P* (NaN for explicit)"),
    "slip": Var(_RUN, "1", "slip statistic: largest slip_reversal_fraction after the first "
                           "interval (floedem.runs.checks.slip_statistic; 0 for explicit)"),
    "kv": Var(_RUN, "N s m-1", "viscous coefficient"),
    "ratio": Var(_RUN, "1", "strain-rate ratio e_v / e_c"),
    "N": Var(_RUN, "1", "number of disks"),
    "safety_factor": Var(_RUN, "1", "time-step safety factor"),
    "neighbour_margin": Var(_RUN, "1", "neighbour-list skin over the mean diameter"),
    "perturbation": Var(_RUN, "1", "relative perturbation of the initial positions"),
    "wall_s": Var(_RUN, "s", "kernel wall time of the experiment"),
    "steps": Var(_RUN, "1", "time steps"),
    "dt": Var(_RUN, "s", "time step"),
    "dt_limit": Var(_RUN, "s", "stable step of the scheme: eq. (10) for the lightest disk "
                               "(explicit), floedem.implicit_time_step (implicit)"),
    "refreshes": Var(_RUN, "1", "neighbour-list refreshes"),
    "sigma_c": Var(_RUN, "N m-1", "principal stress on the constant-rate axis (yield-curve point)"),
    "sigma_v": Var(_RUN, "N m-1", "principal stress on the variable-rate axis (yield-curve point)"),
    "sigma_c_last": Var(_RUN, "N m-1", "sigma_c of the last interval alone"),
    "sigma_v_last": Var(_RUN, "N m-1", "sigma_v of the last interval alone"),
    "failing_fraction": Var(_RUN, "1", "fraction of contacts at P* (intervals after the first)"),
    "coordination": Var(_RUN, "1", "coordination number (intervals after the first)"),
    "chatter": Var(_RUN, "1", "chatter statistic: largest chatter_fraction after the first "
                              "interval"),
    "chatter_mean": Var(_RUN, "1", "mean chatter_fraction after the first interval"),
    "kinetic_energy": Var(_RUN, "J", "mean kinetic energy (intervals after the first)"),
    "chatter_flagged": Var(_RUN, "1", "1 where the chatter statistic exceeds CHATTER_THRESHOLD"),
    "step_check_change": Var(_RUN, "1", "half-step check: change of the stresses at half the step "
                                        "(floedem.runs.step_check)"),
    "step_check_failing_change": Var(_RUN, "1", "half-step check: relative change of the failing "
                                                "fraction"),
    "step_check_wall_s": Var(_RUN, "s", "wall time of the half-step check"),
    "step_check_flagged": Var(_RUN, "1", "1 where the half-step check flags the run "
                                         "(floedem.runs.step_check.check_step, per scheme)"),
    "above_stable_limit": Var(_RUN, "1", "1 where the safety factor exceeds 1, the limit of eq. "
                                         "(10) or of floedem.implicit_time_step"),
    "slip_flagged": Var(_RUN, "1", "1 where the run's slip reversals exceed the implicit scheme's "
                                   "threshold"),
    "flagged": Var(_RUN, "1", "the experiment's flag (floedem.runs.flags.is_flagged): "
                              "step_check_flagged, above_stable_limit or slip_flagged"),
    "rel_error_mean": Var(_RUN, "1", "|p - p_ref| / |p_ref|, p = (sigma_c + sigma_v) / 2 "
                                     "(yield-curve point)"),
    "rel_error_dev": Var(_RUN, "1", "|s - s_ref| / |p_ref|, s = sigma1' = (sigma_c - sigma_v) / 2"),
    "rel_error": Var(_RUN, "1", "max(rel_error_mean, rel_error_dev): the error the tolerance "
                                "applies to"),
    "rel_error_last": Var(_RUN, "1", "rel_error of the last interval alone against the "
                                     "reference's last interval (relative to its mean stress)"),
    "failing_error": Var(_RUN, "1", "relative deviation of the failing fraction from the "
                                    "reference's"),
    "stress_deviation": Var(_RUN, "1", "largest relative difference of the interval stress "
                                       "tensors from the run it is compared with (margin: the "
                                       "sweep margin at the same safety factor; perturbed: the "
                                       "unperturbed run); 0 otherwise"),
    "twin_difference": Var(_RUN, "1", "rel_error of the run against its own twin from "
                                      "positions scaled by 1 + the case's twin perturbation "
                                      "(its chaos floor; NaN where it has no twin)"),
}

STUDY_WINDOW = {
    "window_change": Var(_RUN_WINDOW, "1", "half-step check at this window: step_check_change"),
    "window_change_mean": Var(_RUN_WINDOW, "1", "half-step check at this window: change of the "
                                                "mean stress"),
    "window_change_dev": Var(_RUN_WINDOW, "1", "half-step check at this window: change of sigma1'"),
    "window_failing_change": Var(_RUN_WINDOW, "1", "half-step check at this window: change of the "
                                                   "failing fraction"),
    "window_chatter": Var(_RUN_WINDOW, "1", "chatter fraction of the window at the experiment's "
                                            "step"),
    "window_chatter_half": Var(_RUN_WINDOW, "1", "chatter fraction of the window at half the step"),
    "window_kinetic_change": Var(_RUN_WINDOW, "1", "|KE(dt) / KE(dt / 2) - 1| over the window"),
    "window_wall_s": Var(_RUN_WINDOW, "s", "wall time of the half-step check at this window"),
}

# a campaign's yield atlas (results/campaigns/<name>/yield_atlas.nc, floedem.analysis.atlas):
# the fits of each (mu, kv) curve, stresses in N m-1, each with its standard error over samples
_MU_KV = ("mu", "kv")
ATLAS = {
    "ellipse_aspect_ratio": Var(_MU_KV, "1", "aspect ratio e of the fitted Hibler ellipse"),
    "ellipse_strength": Var(_MU_KV, "N m-1", "strength P of the fitted Hibler ellipse"),
    "pure_shear_strength": Var(_MU_KV, "N m-1",
                               "deviatoric principal stress (sigma_c - sigma_v)/2 in pure shear"),
    "flow_rule_angle": Var(_MU_KV, "degree",
                           "mean angle of the strain rate from the yield curve's outward normal"),
    "n_samples": Var(_MU_KV, "1", "number of samples behind the point"),
}

GROUPS = {
    "state": STATE,
    "sample_history": SAMPLE_HISTORY,
    "interval": INTERVAL,
    "implicit": IMPLICIT,
    "record": RECORD,
    "point": POINT,
    "sensitivity_run": SENSITIVITY_RUN,
    "sensitivity_sample": SENSITIVITY_SAMPLE,
    "sensitivity_variant": SENSITIVITY_VARIANT,
    "flag_run": FLAG_RUN,
    "study_run": STUDY_RUN,
    "study_window": STUDY_WINDOW,
    "atlas": ATLAS,
}
