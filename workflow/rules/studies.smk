# Studies beyond the paper's programme. The sensitivity of the pure-shear stresses to each
# choice the model or the paper leaves open, one change at a time (config `sensitivity:`):
# `snakemake -j2 sensitivity`, not part of `all` (about 2 CPU-minutes at the defaults).
import re
from functools import partial

from floedem import workflow_convergence as study
from floedem.sensitivity import Sensitivity, parse_variant

SENSITIVITY = Sensitivity.from_config(config["sensitivity"])
SENSITIVITY_VARIANTS = SENSITIVITY.variants()
SENSITIVITY_CODE = code_hash("kernel", "io", "variables", "samples", "experiment", "checks",
                             "step_check", "stress_error", "analysis", "sensitivity", "flags")
SENSITIVITY_PLOT_CODE = code_hash("analysis", "sensitivity", "plots", "flags")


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
        figure=report("results/figures/model_sensitivity.png", caption="../report/figure.rst",
                      category="Figures"),
    params:
        variants=SENSITIVITY_VARIANTS,
        windows=list(SENSITIVITY.window),
        flags=flag_policy(),
        code=SENSITIVITY_PLOT_CODE,
        caption=FIGURE_TABLE["model_sensitivity"].caption,  # the figure's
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


# Run time against error and the stability limits (docs/choices.md, the safety factors):
# config `convergence:`, products under results/benchmarks/, part of the `benchmarks` target.
CONVERGENCE_CODE = code_hash("kernel", "io", "variables", "experiment", "analysis", "studies",
                             "checks", "step_check", "stress_error", "flags")
PLOT_CONVERGENCE_CODE = code_hash("studies", "checks", "step_check", "plots", "flags")


rule convergence_case:
    input:
        sample=partial(study.case_sample, config),
    output:
        "results/benchmarks/convergence/kv{kv}_ratio{ratio}_N{n}.nc",
    wildcard_constraints:
        ratio=r"-?[0-9.]+",
    params:
        base=partial(study.case_base, config),
        settings=partial(study.case_settings, config),
        code=CONVERGENCE_CODE,
    log:
        "logs/benchmarks/convergence/kv{kv}_ratio{ratio}_N{n}.log",
    benchmark:
        "benchmarks/benchmarks/convergence/kv{kv}_ratio{ratio}_N{n}.tsv"
    threads: 1
    script:
        "../scripts/convergence_case.py"


rule runtime_vs_error:
    input:
        study.case_files(config),
    output:
        nc="results/benchmarks/runtime_vs_error.nc",
        table="results/tables/runtime_vs_error.csv",
    params:
        main_n=int(config["convergence"]["n_disks"][0]),
        code=CONVERGENCE_CODE,
    log:
        "logs/benchmarks/runtime_vs_error.log",
    benchmark:
        "benchmarks/benchmarks/runtime_vs_error.tsv"
    script:
        "../scripts/runtime_vs_error.py"


rule runtime_vs_error_figure:
    input:
        "results/benchmarks/runtime_vs_error.nc",
    output:
        "results/figures/runtime_vs_error.png",
    params:
        code=PLOT_CONVERGENCE_CODE,
    log:
        "logs/benchmarks/runtime_vs_error_figure.log",
    benchmark:
        "benchmarks/benchmarks/runtime_vs_error_figure.tsv"
    script:
        "../scripts/runtime_vs_error_figure.py"


rule stability_runs:
    input:
        sample=study.sample_file(config, config["convergence"]["n_disks"][0]),
    output:
        "results/benchmarks/stability.nc",
    params:
        blowup=study.blowup_parameters(config),
        code=CONVERGENCE_CODE,
    log:
        "logs/benchmarks/stability_runs.log",
    benchmark:
        "benchmarks/benchmarks/stability_runs.tsv"
    threads: 1
    script:
        "../scripts/stability_runs.py"


rule stability:
    input:
        study="results/benchmarks/runtime_vs_error.nc",
        stability="results/benchmarks/stability.nc",
    output:
        "results/tables/stability.csv",
    params:
        defaults=study.configured_safety_factors(config),
        code=CONVERGENCE_CODE,
    log:
        "logs/benchmarks/stability.log",
    benchmark:
        "benchmarks/benchmarks/stability.tsv"
    script:
        "../scripts/stability_table.py"


rule flag_quality:
    input:
        "results/benchmarks/runtime_vs_error.nc",
    output:
        table="results/tables/flag_quality.csv",
        figure="results/figures/flag_quality.png",
    params:
        code=PLOT_CONVERGENCE_CODE,
    log:
        "logs/benchmarks/flag_quality.log",
    benchmark:
        "benchmarks/benchmarks/flag_quality.tsv"
    script:
        "../scripts/flag_quality.py"
