# Benchmarks: `snakemake -j2 benchmarks` prints and stores the measured numbers.


rule kernel_benchmark:
    output:
        "results/benchmarks/kernel.json",
    params:
        kernel=KERNEL,
    log:
        "logs/benchmarks/kernel.log",
    benchmark:
        "benchmarks/benchmarks/kernel.tsv"
    threads: 1
    script:
        "../scripts/kernel_benchmark.py"


rule benchmarks:
    input:
        "results/benchmarks/kernel.json",
