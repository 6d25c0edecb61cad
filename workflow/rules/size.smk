# Size convergence (floedem.studies.size, docs/model.md "Size convergence"): `snakemake -j2
# size`, not part of `all`. The points of one (mu, kv) against N, three samples each, every
# sample prepared by the programme's sample rules at the calibrated stop criterion.
from floedem.workflow import size as size_study

# its section is checked with the rest before the first job (floedem.workflow.preflight)
SIZE_CODE = code_hash("analysis", "studies.size", "plots", "runs.flags", "core.numbers")


rule run_size:
    input:
        sample="results/samples/relax/mu{mu}_N{n}_seed{seed}.nc",
    output:
        [f"results/experiments/size/mu{{mu}}_kv{{kv}}_N{{n}}_seed{{seed}}/ev{ev}_{o}.nc"
         for ev in size_study.rates(config) for o in config["experiments"]["orientations"]],
    params:
        runs=partial(size_study.runs, config),
        code=EXPERIMENT_CODE,
    log:
        "logs/experiments/size/mu{mu}_kv{kv}_N{n}_seed{seed}.log",
    benchmark:
        "benchmarks/experiments/size/mu{mu}_kv{kv}_N{n}_seed{seed}.tsv"
    threads: job_threads
    group:
        "experiments"
    script:
        "../scripts/run_experiments.py"


rule size_convergence:
    input:
        size_study.experiment_files(config),
    output:
        curves="results/size/yield_curves.nc",
        table="results/tables/size_convergence.csv",
        fit="results/tables/size_convergence_fit.csv",
    params:
        settings=size_study.settings(config),
        flags=flag_policy(),
        code=SIZE_CODE,
    log:
        "logs/size/size_convergence.log",
    benchmark:
        "benchmarks/size/size_convergence.tsv"
    script:
        "../scripts/size_convergence.py"


rule size_convergence_figure:
    input:
        table="results/tables/size_convergence.csv",
        fit="results/tables/size_convergence_fit.csv",
    output:
        "results/figures/size_convergence.png",
    params:
        code=SIZE_CODE,
    log:
        "logs/size/size_convergence_figure.log",
    script:
        "../scripts/size_convergence_figure.py"


rule size:
    input:
        "results/size/yield_curves.nc",
        "results/tables/size_convergence.csv",
        "results/tables/size_convergence_fit.csv",
        "results/figures/size_convergence.png",
