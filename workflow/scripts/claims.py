"""Every claim of the paper with its verdict, and the drift of the kv = 2000 runs (rule claims)."""
from floedem import analysis, claims
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    curves = {s: analysis.load_yield_curve(snakemake.input[s])
              for s in ("friction", "damping", "divergence", "size_check")}
    sweeps = claims.interval_table(snakemake.input.sweeps)
    divergence = claims.interval_table(snakemake.input.divergence_runs)
    log(f"{len(snakemake.input.sweeps)} sweep and {len(snakemake.input.divergence_runs)} "
        "divergence experiments")
    tolerances = claims.Tolerances.from_config(snakemake.params.tolerances)
    claims.write_claims(curves, snakemake.output.claims, sweeps=sweeps, divergence=divergence,
                        tolerances=tolerances)
    drift = snakemake.params.drift
    claims.write_kv_drift(sweeps, snakemake.output.kv2000_drift, kv=drift["kv"], mu=drift["mu"])
    for name in ("claims", "kv2000_drift"):
        log(f"{name}:\n" + open(snakemake.output[name]).read())
