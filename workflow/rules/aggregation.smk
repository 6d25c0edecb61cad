# Yield curves per set: principal stresses per strain-rate ratio, averaged over samples and
# both orientations, with their spread and the raw per-run values; flagged experiments refused
# unless experiments.allow_flagged, then marked (floedem.runs.flags).

rule aggregate:
    input:
        aggregate_inputs,
    output:
        "results/yield_curves/{set}.nc",
    params:
        curve_key=aggregate_curve_key,
        times=aggregate_times,
        flags=set_flag_policy,
        code=ANALYSIS_CODE,
    log:
        "logs/aggregation/{set}.log",
    benchmark:
        "benchmarks/aggregation/{set}.tsv"
    script:
        "../scripts/aggregate.py"
