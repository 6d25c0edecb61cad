# Strain-rate sweeps and divergence runs (docs/model.md section 8, steps 2-4): one job per sample and kv runs
# every rate and orientation, so that the per-job overhead stays small.


rule run_sweep:
    input:
        sample="results/samples/relax/mu{mu}_N{n}_seed{seed}.nc",
    output:
        [f"results/experiments/sweep/mu{{mu}}_kv{{kv}}_N{{n}}_seed{{seed}}/ev{ev}_{o}.nc"
         for ev in rates("sweep") for o in config["experiments"]["orientations"]],
    params:
        runs=sweep_runs,
        code=EXPERIMENT_CODE,
    log:
        "logs/experiments/sweep/mu{mu}_kv{kv}_N{n}_seed{seed}.log",
    benchmark:
        "benchmarks/experiments/sweep/mu{mu}_kv{kv}_N{n}_seed{seed}.tsv"
    threads: job_threads
    group:
        "experiments"
    script:
        "../scripts/run_experiments.py"


rule run_divergence:
    input:
        sample="results/samples/relax/mu{mu}_N{n}_seed{seed}.nc",
    output:
        [f"results/experiments/divergence/mu{{mu}}_kv{{kv}}_N{{n}}_seed{{seed}}/ev{ev}_{o}.nc"
         for ev in rates("divergence") for o in config["experiments"]["orientations"]],
    params:
        runs=divergence_runs,
        code=EXPERIMENT_CODE,
    log:
        "logs/experiments/divergence/mu{mu}_kv{kv}_N{n}_seed{seed}.log",
    benchmark:
        "benchmarks/experiments/divergence/mu{mu}_kv{kv}_N{n}_seed{seed}.tsv"
    threads: job_threads
    group:
        "experiments"
    script:
        "../scripts/run_experiments.py"


rule run_snapshot:
    input:
        sample=figure1_sample(),
    output:
        "results/experiments/snapshot/figure1.nc",
    params:
        runs=[figure1_run()],
        code=EXPERIMENT_CODE,
    log:
        "logs/experiments/snapshot/figure1.log",
    benchmark:
        "benchmarks/experiments/snapshot/figure1.tsv"
    script:
        "../scripts/run_experiments.py"
