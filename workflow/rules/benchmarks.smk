# Benchmarks: `snakemake -j2 benchmarks` prints and stores the measured numbers.
# Run time against error and the stability limits (SPEC 6, 10): config `convergence:`.

from functools import partial

from floedem import workflow_convergence as study

CONVERGENCE_CODE = code_hash("kernel", "io", "experiment", "analysis", "convergence", "step_check",
                             "flags")
PLOT_CONVERGENCE_CODE = code_hash("convergence", "step_check", "plots_convergence", "plots", "flags")
KERNEL_BENCHMARK_CODE = code_hash("kernel", "io", "samples", "bench")
LIGGGHTS_BENCHMARK_CODE = code_hash("kernel", "io", "samples", "bench", "bench_liggghts")


rule kernel_benchmark:
    output:
        "results/benchmarks/kernel.json",
    params:
        kernel=KERNEL,
        code=KERNEL_BENCHMARK_CODE,
    log:
        "logs/benchmarks/kernel.log",
    benchmark:
        "benchmarks/benchmarks/kernel.tsv"
    threads: 1
    script:
        "../scripts/kernel_benchmark.py"


rule liggghts_benchmark:
    output:
        json="results/benchmarks/liggghts.json",
        cases=directory("results/benchmarks/liggghts"),
    params:
        kernel=KERNEL,
        code=LIGGGHTS_BENCHMARK_CODE,
    log:
        "logs/benchmarks/liggghts.log",
    benchmark:
        "benchmarks/benchmarks/liggghts.tsv"
    threads: 1
    script:
        "../scripts/liggghts_benchmark.py"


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


rule benchmarks:
    input:
        "results/benchmarks/kernel.json",
        "results/benchmarks/liggghts.json",
        "results/benchmarks/runtime_vs_error.nc",
        "results/tables/runtime_vs_error.csv",
        "results/figures/runtime_vs_error.png",
        "results/tables/stability.csv",
        "results/tables/flag_quality.csv",
        "results/figures/flag_quality.png",
        "results/benchmarks/implicit.json",
