"""Every claim of the paper with its verdict, and the drift of the kv = 2000 runs (rule claims).
The experiments it reads directly are refused when flagged, unless the config allows them."""
from floedem import analysis, claims
from floedem.runs import flags
from floedem.data import io
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    # the strong target has no size-check set: its claims say not resolved
    curves = {s: analysis.load_yield_curve(snakemake.input[s])
              for s in ("friction", "damping", "divergence", "size_check")
              if s in snakemake.input.keys()}
    runs = {k: [io.open_dataset(p) for p in snakemake.input[k]] for k in ("sweeps", "divergence_runs")}
    policy = snakemake.params.flags
    flags.check(flags.flagged_runs(runs["sweeps"] + runs["divergence_runs"]), policy["allow"],
                "claims", flags.Advice.from_config(policy["timing"], policy["stability"]))
    sweeps = claims.interval_table(runs["sweeps"])
    divergence = claims.interval_table(runs["divergence_runs"])
    log(f"{len(snakemake.input.sweeps)} sweep and {len(snakemake.input.divergence_runs)} "
        "divergence experiments")
    settings = claims.Settings.from_config(snakemake.params.tolerances)
    # the contacts the runs recorded at their first and last interval ends (claims 10, 17)
    contacts = claims.contact_table(runs["sweeps"] + runs["divergence_runs"],
                                    settings.orientation_bins)
    log(f"{len(contacts)} experiments with contact records")
    claims.write_claims(curves, snakemake.output.claims, sweeps=sweeps, divergence=divergence,
                        settings=settings, contacts=contacts)
    drift = snakemake.params.drift
    claims.write_kv_drift(sweeps, snakemake.output.kv2000_drift, kv=drift["kv"], mu=drift["mu"])
    io.record_inputs(snakemake.output, snakemake.input)
    for name in ("claims", "kv2000_drift"):
        log(f"{name}:\n" + open(snakemake.output[name]).read())
