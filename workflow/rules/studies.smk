# Studies beyond the paper's programme, none of them part of `all`: the sensitivity of the
# pure-shear stresses to each choice the model or the paper leaves open, one change at a time
# (config `sensitivity:`; `snakemake -j2 sensitivity`, about 2 CPU-minutes at the defaults);
# run time against error and the stability limits (config `convergence:`; in `snakemake -j2
# benchmarks`); the infinite-viscosity limit (config `limit:`; `snakemake -j2 limit`).
import re
from functools import partial

from snakemake.exceptions import WorkflowError

from floedem import workflow_convergence as study
from floedem.sensitivity import Sensitivity, parse_variant
from floedem.studies.limit import from_programme, programme_section

SENSITIVITY = Sensitivity.from_config(config["sensitivity"])
SENSITIVITY_VARIANTS = SENSITIVITY.variants()
SENSITIVITY_CODE = code_hash("kernel", "io", "variables", "samples", "experiment", "checks",
                             "step_check", "stress_error", "analysis", "sensitivity", "flags",
                             "numbers")
SENSITIVITY_PLOT_CODE = code_hash("analysis", "sensitivity", "plots", "flags", "numbers")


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
                             "checks", "step_check", "stress_error", "flags", "numbers")
PLOT_CONVERGENCE_CODE = code_hash("studies", "checks", "step_check", "plots", "flags", "numbers")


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


rule convergence_implicit_case:
    input:
        sample=partial(study.case_sample, config),
        reference=partial(study.implicit_reference, config),
    output:
        "results/benchmarks/convergence/implicit_kv{kv}_ratio{ratio}_N{n}_solver{solver}.nc",
    wildcard_constraints:
        ratio=r"-?[0-9.]+",
        solver=r"[0-9]+",
    params:
        base=partial(study.case_base, config),
        settings=partial(study.implicit_settings, config),
        code=CONVERGENCE_CODE,
    log:
        "logs/benchmarks/convergence/implicit_kv{kv}_ratio{ratio}_N{n}_solver{solver}.log",
    benchmark:
        "benchmarks/benchmarks/convergence/implicit_kv{kv}_ratio{ratio}_N{n}_solver{solver}.tsv"
    threads: 1
    script:
        "../scripts/convergence_implicit_case.py"


rule runtime_vs_error:
    input:
        study.case_files(config) + study.implicit_case_files(config),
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


# The infinite-viscosity limit (docs/implicit.md, "The infinite-viscosity limit"):
# `snakemake -j2 limit`, not part of `all` (config `limit:`; about 5 CPU-minutes at the
# defaults, measured in docs/implicit.md).


def limit_study():
    try:
        return from_programme(config)
    except (KeyError, TypeError, ValueError) as e:
        raise WorkflowError(f"config: {e}") from None


LIMIT = limit_study()
LIMIT_CODE = code_hash("kernel", "io", "variables", "experiment", "checks", "step_check",
                       "stress_error", "flags", "analysis", "studies.limit", "plots", "numbers")


def limit_kv_name(kv):
    """kv in file names without an exponent: 1e+05 -> '100000'."""
    return f"{float(kv):.0f}" if float(kv) == int(float(kv)) else fmt(kv)


def limit_sample(wildcards):
    return sample_path("relax", LIMIT.mu, n_disks(), wildcards.seed)


def limit_explicit_runs(wildcards):
    kv = next(k for k, s in LIMIT.explicit_jobs()
              if limit_kv_name(k) == wildcards.kv and s == int(wildcards.seed))
    return [list(r) for r in LIMIT.explicit_runs(kv, int(wildcards.seed))]


def limit_files(kind):
    if kind == "explicit":
        return [f"results/limit/explicit_kv{limit_kv_name(k)}_seed{s}.nc" for k, s in LIMIT.explicit_jobs()]
    return [f"results/limit/{kind}_seed{s}.nc" for s in LIMIT.seeds]


def limit_config():
    """What the study reads of the config, in a fixed key order (a param compares by its
    text)."""
    return json.dumps(programme_section(config), sort_keys=True)


rule limit_implicit:
    input:
        sample=limit_sample,
    output:
        "results/limit/implicit_seed{seed}.nc",
    params:
        scheme="implicit",
        runs=[list(r) for r in LIMIT.implicit_runs()],
        duration=LIMIT.duration,
        study=limit_config(),
        code=LIMIT_CODE,
    log:
        "logs/limit/implicit_seed{seed}.log",
    benchmark:
        "benchmarks/limit/implicit_seed{seed}.tsv"
    threads: 1
    script:
        "../scripts/limit_runs.py"


rule limit_explicit:
    input:
        sample=limit_sample,
    output:
        "results/limit/explicit_kv{kv}_seed{seed}.nc",
    wildcard_constraints:
        kv=r"[0-9.]+",
    params:
        scheme="explicit",
        runs=limit_explicit_runs,
        duration=LIMIT.duration,
        study=limit_config(),
        code=LIMIT_CODE,
    log:
        "logs/limit/explicit_kv{kv}_seed{seed}.log",
    benchmark:
        "benchmarks/limit/explicit_kv{kv}_seed{seed}.tsv"
    threads: 1
    script:
        "../scripts/limit_runs.py"


rule limit_long:
    input:
        sample=limit_sample,
    output:
        "results/limit/long_seed{seed}.nc",
    params:
        scheme="implicit",
        runs=[[LIMIT.reference_kv, r] for r in LIMIT.ratios],
        duration=LIMIT.long_duration,
        study=limit_config(),
        code=LIMIT_CODE,
    log:
        "logs/limit/long_seed{seed}.log",
    benchmark:
        "benchmarks/limit/long_seed{seed}.tsv"
    threads: 1
    script:
        "../scripts/limit_runs.py"


rule limit_products:
    input:
        implicit=limit_files("implicit"),
        explicit=limit_files("explicit"),
        long=limit_files("long"),
    output:
        table="results/tables/kv_limit.csv",
        fits="results/tables/kv_limit_fit.csv",
        checks="results/tables/kv_limit_checks.csv",
        long="results/tables/kv2000_long.csv",
        nc="results/limit/kv_limit.nc",
        figure="results/figures/kv_limit.png",
        claim="results/tables/kv_limit_claim.csv",
    params:
        study=limit_config(),
        code=LIMIT_CODE,
    log:
        "logs/limit/products.log",
    benchmark:
        "benchmarks/limit/products.tsv"
    script:
        "../scripts/limit_products.py"


rule limit:
    input:
        rules.limit_products.output,
