# The infinite-viscosity limit (docs/implicit.md, "The infinite-viscosity limit"):
# `snakemake -j2 limit`, not part of `all` (config `limit:`; about 5 CPU-minutes at the
# defaults, measured in docs/implicit.md). The implicit scheme's benchmark is here too and
# belongs to the `benchmarks` target.
from snakemake.exceptions import WorkflowError

from floedem.studies.limit import from_programme, programme_section


def limit_study():
    try:
        return from_programme(config)
    except (KeyError, TypeError, ValueError) as e:
        raise WorkflowError(f"config: {e}") from None


LIMIT = limit_study()
LIMIT_CODE = code_hash("kernel", "io", "experiment", "convergence", "step_check", "flags",
                       "analysis", "studies.limit")
IMPLICIT_BENCHMARK_CODE = code_hash("kernel", "io", "samples", "experiment", "convergence",
                                    "step_check", "flags", "analysis", "bench_implicit")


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


def implicit_benchmark_args():
    """The options of `python -m floedem.bench_implicit` from config `limit: benchmark:`."""
    return [a for k, v in sorted(config["limit"]["benchmark"].items())
            for a in (f"--{k.replace('_', '-')}", str(v))]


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
        "../scripts/limit_benchmark.py"
