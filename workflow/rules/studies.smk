# Studies beyond the paper's programme, none of them part of `all`: the sensitivity of the
# pure-shear stresses to each choice the model or the paper leaves open, one change at a time
# (config `sensitivity:`; `snakemake -j2 sensitivity`, about 7 CPU-minutes at the defaults with
# the readings on the friction set and their recalibrations, the samples not counted);
# run time against error and the stability limits (config `convergence:`; in `snakemake -j2
# benchmarks`); the infinite-viscosity limit (config `limit:`; `snakemake -j2 limit`).
import re
from functools import partial


from floedem.workflow import convergence as study, limit as limit_study
from floedem.workflow import sensitivity as sensitivity_study

SENSITIVITY = sensitivity_study.study(config)
SENSITIVITY_VARIANTS = SENSITIVITY.variants()
SENSITIVITY_CODE = code_hash("core", "data.io", "data.digests", "data.variables", "runs.samples", "runs.experiment", "runs.checks",
                             "runs.step_check", "runs.stress_error", "analysis", "studies.sensitivity", "runs.flags")
SENSITIVITY_PLOT_CODE = code_hash("analysis", "studies.sensitivity", "studies.readings", "plots", "runs.flags",
                                  "core.numbers", "data.paper")
READING_VARIANTS = SENSITIVITY.reading_variants()
READING_CODE = code_hash("core", "data.io", "data.variables", "data.paper", "runs.samples", "runs.experiment",
                         "runs.checks", "runs.step_check", "runs.stress_error", "analysis", "studies.readings",
                         "studies.calibration", "runs.flags")


sensitivity_samples = partial(sensitivity_study.variant_samples, config, SENSITIVITY)
sensitivity_variant = partial(sensitivity_study.variant_settings, config, SENSITIVITY)
sensitivity_experiment = partial(sensitivity_study.variant_experiment, config, SENSITIVITY)
reading_inputs = partial(sensitivity_study.reading_inputs, config, SENSITIVITY)
reading_settings = partial(sensitivity_study.reading_settings, config, SENSITIVITY)
reading_calibration_settings = partial(sensitivity_study.reading_calibration_settings, config,
                                       SENSITIVITY)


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


# A reading of the model on the whole friction set (floedem.studies.readings), from the
# programme's samples, or recalibrated (sensitivity.recalibrate) from its own calibration.
rule sensitivity_reading:
    input:
        unpack(reading_inputs),
    output:
        "results/sensitivity/readings/{reading}.nc",
    wildcard_constraints:
        reading="|".join(re.escape(v) for v in READING_VARIANTS),
    params:
        settings=reading_settings,
        code=READING_CODE,
    log:
        "logs/sensitivity/readings/{reading}.log",
    benchmark:
        "benchmarks/sensitivity/readings/{reading}.tsv"
    threads: 1
    script:
        "../scripts/sensitivity_reading.py"


rule reading_calibration:
    output:
        "results/sensitivity/readings/calibration_{reading}.csv",
    wildcard_constraints:
        reading="|".join(re.escape(v) for v in SENSITIVITY.recalibrate) or "^$",
    params:
        settings=reading_calibration_settings,
        code=READING_CODE,
    log:
        "logs/sensitivity/readings/calibration_{reading}.log",
    benchmark:
        "benchmarks/sensitivity/readings/calibration_{reading}.tsv"
    threads: 1
    script:
        "../scripts/reading_calibration.py"


rule model_sensitivity:
    input:
        variants=expand("results/sensitivity/variants/{variant}.nc", variant=SENSITIVITY_VARIANTS),
        readings=expand("results/sensitivity/readings/{reading}.nc", reading=READING_VARIANTS),
        calibrations=expand("results/sensitivity/readings/calibration_{reading}.csv",
                            reading=SENSITIVITY.recalibrate),
    output:
        table=report("results/tables/model_sensitivity.csv",
                     caption="../report/model_sensitivity.rst", category="Tables"),
        nc="results/sensitivity/model_sensitivity.nc",
        figure=report("results/figures/model_sensitivity.png", caption="../report/figure.rst",
                      category="Figures"),
    params:
        variants=SENSITIVITY_VARIANTS,
        readings=READING_VARIANTS,
        recalibrate=list(SENSITIVITY.recalibrate),
        threshold=SENSITIVITY.recalibration_threshold,
        mu=SENSITIVITY.mu,
        windows=list(SENSITIVITY.window),
        flags=flag_policy(),
        code=SENSITIVITY_PLOT_CODE,
        caption=FIGURES["model_sensitivity"].caption,  # the figure's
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
CONVERGENCE_CODE = code_hash("core", "data.io", "data.digests", "data.variables", "runs.experiment", "analysis", "studies",
                             "runs.checks", "runs.step_check", "runs.stress_error", "runs.flags")
PLOT_CONVERGENCE_CODE = code_hash("studies", "runs.checks", "runs.step_check", "plots", "runs.flags", "core.numbers")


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
        domains=study.flag_domains(config),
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


LIMIT = limit_study.from_programme(config)  # checked before the first job (workflow.preflight)
LIMIT_CODE = code_hash("core", "data.io", "data.digests", "data.variables", "runs.experiment", "runs.checks", "runs.step_check",
                       "runs.stress_error", "runs.flags", "analysis", "studies.limit", "plots")
limit_sample = partial(limit_study.sample, config, LIMIT)
limit_explicit_runs = partial(limit_study.explicit_runs, LIMIT)
limit_files = partial(limit_study.files, LIMIT)
limit_config = partial(limit_study.study_params, config)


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
