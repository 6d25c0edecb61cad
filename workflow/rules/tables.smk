# The tables of the paper and of its claims, from stored results; and the flags of every
# experiment (floedem.runs.flags), listed, never refused.


rule tables:
    input:
        **curves(*SETS),
    output:
        table1=report("results/tables/table1.csv", caption="../report/table1.rst",
                      category="Tables"),
        yield_fits=report("results/tables/yield_fits.csv", caption="../report/yield_fits.rst",
                          category="Tables"),
        size_check=report("results/tables/size_check.csv", caption="../report/size_check_table.rst",
                          category="Tables"),
        point_vs_last=report("results/tables/point_vs_last.csv",
                             caption="../report/point_vs_last.rst", category="Tables"),
        divergence_intercepts=report("results/tables/divergence_intercepts.csv",
                                     caption="../report/divergence_intercepts.rst",
                                     category="Tables"),
    params:
        code=ANALYSIS_CODE,
    log:
        "logs/figures/tables.log",
    benchmark:
        "benchmarks/tables/tables.tsv"
    script:
        "../scripts/tables.py"


rule claims:
    input:
        unpack(claims_inputs),
    output:
        claims=report("results/tables/claims.csv", caption="../report/claims.rst",
                      category="Tables"),
        kv2000_drift=report("results/tables/kv2000_drift.csv",
                            caption="../report/kv2000_drift.rst", category="Tables"),
    params:
        tolerances=claims_tolerances(),
        drift=drift_runs(),
        flags=flag_policy(),
        code=CLAIMS_CODE,
    log:
        "logs/tables/claims.log",
    benchmark:
        "benchmarks/tables/claims.tsv"
    script:
        "../scripts/claims.py"


rule table1_vs_paper:
    input:
        friction="results/yield_curves/friction.nc",
    output:
        report("results/tables/table1_vs_paper.csv", caption="../report/table1_vs_paper.rst",
               category="Tables"),
    params:
        code=CLAIMS_CODE,
    log:
        "logs/tables/table1_vs_paper.log",
    benchmark:
        "benchmarks/tables/table1_vs_paper.tsv"
    script:
        "../scripts/table1_vs_paper.py"


# `snakemake -j2 strong`: the claims at strong.seeds (the friction, damping and divergence
# sets), their yield curves in results/samples_<n>/, the samples and runs those of the
# programme (the shared seeds' files are the same files).
rule strong:
    input:
        strong_products(),


rule aggregate_strong:
    input:
        strong_set_inputs,
    output:
        f"{STRONG_DIR}/yield_curves/{{set}}.nc",
    params:
        curve_key=aggregate_curve_key,
        times=aggregate_times,
        flags=flag_policy(),
        code=ANALYSIS_CODE,
    log:
        f"logs/{STRONG_DIR}/aggregation/{{set}}.log",
    benchmark:
        f"benchmarks/{STRONG_DIR}/aggregation/{{set}}.tsv"
    script:
        "../scripts/aggregate.py"


rule claims_strong:
    input:
        unpack(strong_claims_inputs),
    output:
        claims=strong_products()[0],
        kv2000_drift=f"{STRONG_DIR}/tables/kv2000_drift.csv",
    params:
        tolerances=claims_tolerances(),
        drift=drift_runs(),
        flags=flag_policy(),
        code=CLAIMS_CODE,
    log:
        f"logs/{STRONG_DIR}/claims.log",
    benchmark:
        f"benchmarks/{STRONG_DIR}/claims.tsv"
    script:
        "../scripts/claims.py"


rule experiment_flags:
    input:
        all_experiments(),
    output:
        report("results/tables/experiment_flags.csv", caption="../report/experiment_flags.rst",
               category="Tables"),
    params:
        code=FLAGS_CODE,
    log:
        "logs/tables/experiment_flags.log",
    benchmark:
        "benchmarks/tables/experiment_flags.tsv"
    script:
        "../scripts/experiment_flags.py"
