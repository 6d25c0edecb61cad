"""The model-sensitivity study (:mod:`floedem.studies.sensitivity`) from the workflow's config:
each variant job's samples, settings and experiment; bound to the config in
workflow/rules/studies.smk."""

from __future__ import annotations

from typing import Mapping

from .programme import experiment_job, n_disks, preparation_config, sample_path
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
