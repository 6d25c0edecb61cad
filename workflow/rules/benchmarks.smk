# Speed benchmarks: `snakemake -j2 benchmarks` prints and stores the measured numbers (the
# kernel, LIGGGHTS side by side) and, from studies.smk, the run time against error and the
# stability limits.
from floedem.workflow import limit as limit_workflow

KERNEL_BENCHMARK_CODE = code_hash("core", "data.io", "data.digests", "runs.samples", "bench.kernel")
LIGGGHTS_BENCHMARK_CODE = code_hash("core", "data.io", "data.digests", "runs.samples", "bench.kernel", "bench.liggghts", "bench.vs_liggghts")
IMPLICIT_BENCHMARK_CODE = code_hash("core", "data.io", "data.digests", "data.variables", "runs.samples", "runs.experiment", "runs.checks",
                                    "runs.step_check", "runs.stress_error", "runs.flags", "analysis",
                                    "bench.implicit")


implicit_benchmark_args = partial(limit_workflow.implicit_benchmark_args, config)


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


rule implicit_benchmark:
    output:
        "results/benchmarks/implicit.json",
    params:
        args=implicit_benchmark_args(),
        code=IMPLICIT_BENCHMARK_CODE,
    log:
        "logs/benchmarks/implicit.log",
    benchmark:
        "benchmarks/benchmarks/implicit.tsv"
    threads: 1
    script:
        "../scripts/implicit_benchmark.py"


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
