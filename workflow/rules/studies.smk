# Studies beyond the paper's programme. The sensitivity of the pure-shear stresses to each
# choice the model or the paper leaves open, one change at a time (config `sensitivity:`):
# `snakemake -j2 sensitivity`, not part of `all` (about 2 CPU-minutes at the defaults).
import re

from floedem.sensitivity import Sensitivity, parse_variant

SENSITIVITY = Sensitivity.from_config(config["sensitivity"])
SENSITIVITY_VARIANTS = SENSITIVITY.variants()
SENSITIVITY_CODE = code_hash("kernel", "io", "samples", "experiment", "checks", "step_check",
                             "stress_error", "analysis", "sensitivity", "flags")
SENSITIVITY_PLOT_CODE = code_hash("analysis", "sensitivity", "plots_sensitivity", "plots", "flags")


def sensitivity_samples(wildcards):
    """The workflow's relaxed samples a variant starts from (none where it prepares its own)."""
    key, value = parse_variant(wildcards.variant)
    if key == "stop_pressure_factor":
        return {}
    n = int(value) if key == "n_disks" else n_disks()
    return {f"seed{s}": sample_path("relax", SENSITIVITY.mu, n, s) for s in config["samples"]["seeds"]}


def sensitivity_variant(wildcards):
    """What one variant job runs: its samples' seeds, the inertia factor, the snapshots (the
    default's, for the stress arm) and, for a stop-criterion variant, its preparation."""
    key, value = parse_variant(wildcards.variant)
    prep = None
    if key == "stop_pressure_factor":
        prep = preparation_config(stop_pressure=value * float(config["preparation"]["stop_pressure"]))
    return dict(mu=float(SENSITIVITY.mu), seeds=list(config["samples"]["seeds"]), prep=prep,
                inertia_factor=value if key == "inertia_factor" else 1.0,
                snapshots_per_interval=SENSITIVITY.snapshots_per_interval if key == "default" else 0,
                orientations=list(config["experiments"]["orientations"]))


def sensitivity_experiment(wildcards):
    """Pure shear (e_v = -e_c) at the study's mu and kv, timed by its kv."""
    return experiment_parameters(SENSITIVITY.mu, SENSITIVITY.kv,
                                 -float(config["experiments"]["e_c"]), "x", set="sensitivity")


rule sensitivity_variant:
    input:
        unpack(sensitivity_samples),
    output:
        "results/sensitivity/variants/{variant}.nc",
    wildcard_constraints:
        variant="|".join(re.escape(v) for v in SENSITIVITY_VARIANTS),
    params:
        variant=sensitivity_variant,
        experiment=sensitivity_experiment,
        code=SENSITIVITY_CODE,
    log:
        "logs/sensitivity/{variant}.log",
    benchmark:
        "benchmarks/sensitivity/{variant}.tsv"
    threads: 1
    script:
        "../scripts/sensitivity_variant.py"


rule model_sensitivity:
    input:
        expand("results/sensitivity/variants/{variant}.nc", variant=SENSITIVITY_VARIANTS),
    output:
        table=report("results/tables/model_sensitivity.csv",
                     caption="../report/model_sensitivity.rst", category="Tables"),
        nc="results/sensitivity/model_sensitivity.nc",
        figure=report("results/figures/model_sensitivity.png",
                      caption="../report/model_sensitivity_figure.rst", category="Figures"),
    params:
        variants=SENSITIVITY_VARIANTS,
        windows=list(SENSITIVITY.window),
        flags=flag_policy(),
        code=SENSITIVITY_PLOT_CODE,
    log:
        "logs/sensitivity/model_sensitivity.log",
    benchmark:
        "benchmarks/sensitivity/model_sensitivity.tsv"
    script:
        "../scripts/model_sensitivity.py"


rule sensitivity:
    input:
        "results/tables/model_sensitivity.csv",
        "results/sensitivity/model_sensitivity.nc",
        "results/figures/model_sensitivity.png",
