# Yield curves per set: principal stresses per strain-rate ratio, averaged over samples and
# both orientations, with their spread and the raw per-run values.

CURVE_KEY = {"friction": "mu", "damping": "kv", "divergence": "time", "size_check": "size"}


def aggregate_inputs(wildcards):
    return set_experiments(wildcards.set)


def aggregate_times(wildcards):
    return config["sets"]["divergence"]["times"] if wildcards.set == "divergence" else None


def aggregate_curve_key(wildcards):
    return CURVE_KEY[wildcards.set]


rule aggregate:
    input:
        aggregate_inputs,
    output:
        "results/yield_curves/{set}.nc",
    params:
        curve_key=aggregate_curve_key,
        times=aggregate_times,
        code=ANALYSIS_CODE,
    log:
        "logs/aggregation/{set}.log",
    script:
        "../scripts/aggregate.py"
