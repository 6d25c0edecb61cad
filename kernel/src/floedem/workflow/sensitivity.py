"""The model-sensitivity study (:mod:`floedem.studies.sensitivity`) from the workflow's config:
each variant job's samples, settings and experiment; bound to the config in
workflow/rules/studies.smk."""

from __future__ import annotations

from typing import Mapping

from .programme import experiment_job, n_disks, preparation_config, sample_path
from ..studies.readings import split_name
from ..studies.sensitivity import Sensitivity, parse_variant


def study(config: Mapping) -> Sensitivity:
    """The study of the config, which the other functions take as ``s``."""
    return Sensitivity.from_config(config["sensitivity"])


def variant_samples(config: Mapping, s: Sensitivity, wildcards) -> dict:
    """The workflow's relaxed samples a variant starts from (none where it prepares its own)."""
    key, value = parse_variant(wildcards.variant)
    if key == "stop_pressure_factor":
        return {}
    n = int(value) if key == "n_disks" else n_disks(config)
    return {f"seed{seed}": sample_path(config, "relax", s.mu, n, seed)
            for seed in config["samples"]["seeds"]}


def variant_settings(config: Mapping, s: Sensitivity, wildcards) -> dict:
    """What one variant job runs: its samples' seeds, the inertia factor, the snapshots (the
    default's, for the stress arm) and, for a stop-criterion variant, its preparation."""
    key, value = parse_variant(wildcards.variant)
    prep = None
    if key == "stop_pressure_factor":
        prep = preparation_config(config,
                                  stop_pressure=value * float(config["preparation"]["stop_pressure"]))
    return dict(mu=float(s.mu), seeds=list(config["samples"]["seeds"]), prep=prep,
                inertia_factor=value if key == "inertia_factor" else 1.0,
                snapshots_per_interval=s.snapshots_per_interval if key == "default" else 0,
                orientations=list(config["experiments"]["orientations"]))


def variant_experiment(config: Mapping, s: Sensitivity, wildcards) -> dict:
    """Pure shear (e_v = -e_c) at the study's mu and kv, timed by its kv."""
    return experiment_job(config, s.mu, s.kv, -float(config["experiments"]["e_c"]), "x",
                          set="sensitivity")


# The readings of the model, each on the whole friction set (floedem.studies.readings)

def _friction_mus(config: Mapping) -> list:
    return [float(mu) for mu in config["sets"]["friction"]["mu"]]


def reading_calibration_path(reading: str) -> str:
    return f"results/sensitivity/readings/calibration_{reading}.csv"


def reading_inputs(config: Mapping, s: Sensitivity, wildcards) -> dict:
    """A reading's friction-set job starts from the workflow's relaxed samples of every mu
    and seed, or, recalibrated, from its own calibration (its samples prepared in memory)."""
    reading, recalibrated = split_name(wildcards.reading)
    if recalibrated:
        return {"calibration": reading_calibration_path(reading)}
    return {f"mu{mu:g}_seed{seed}": sample_path(config, "relax", mu, n_disks(config), seed)
            for mu in _friction_mus(config) for seed in config["samples"]["seeds"]}


def reading_settings(config: Mapping, s: Sensitivity, wildcards) -> dict:
    """What a reading's friction-set job runs: every mu of the friction set at the study's kv,
    every rate of the sweeps and orientation, each mu's pure-shear experiment (its e_v and
    orientation replaced per run), and the preparation (for a recalibrated reading)."""
    reading, recalibrated = split_name(wildcards.reading)
    e_c = float(config["experiments"]["e_c"])
    return dict(reading=reading, recalibrated=recalibrated, mus=_friction_mus(config),
                seeds=list(config["samples"]["seeds"]),
                e_v=[float(v) for v in config["experiments"]["e_v"]],
                orientations=list(config["experiments"]["orientations"]),
                experiments={mu: experiment_job(config, mu, s.kv, -e_c, "x", set="friction")
                             for mu in _friction_mus(config)},
                prep=preparation_config(config))


def reading_calibration_settings(config: Mapping, s: Sensitivity, wildcards) -> dict:
    """A reading's recalibration: the calibration's case (config ``calibration``: mu, kv,
    target, fit), the reading's scan of stop_pressure (``sensitivity.recalibrate``), every
    seed."""
    c = config["calibration"]
    e_c = float(config["experiments"]["e_c"])
    return dict(reading=wildcards.reading, prep=preparation_config(config),
                seeds=list(config["samples"]["seeds"]),
                scan=[float(v) for v in s.recalibrate[wildcards.reading]],
                experiment=experiment_job(config, c["mu"], c["kv"], -e_c, "x", set="calibration"),
                settings={k: c[k] for k in ("target", "fit_degree", "significant_digits",
                                            "tolerance", "overlap_limit")})
