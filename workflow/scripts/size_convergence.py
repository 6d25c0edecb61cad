"""The size-convergence study's yield curves (one per N) and its two tables (rule
size_convergence, floedem.studies.size); flagged experiments refused unless the config allows
them (floedem.runs.flags)."""
from floedem.analysis import assemble
from floedem.data import io
from floedem.runs.flags import Advice
from floedem.studies.size import kernel_seconds, write_size_tables
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    policy = snakemake.params.flags
    experiments = [io.open_dataset(p) for p in snakemake.input]
    log(f"size convergence: {len(experiments)} experiments")
    yc = assemble(experiments, "size_convergence", "n_disks", allow_flagged=policy["allow"],
                  advice=Advice.from_config(policy["timing"], policy["stability"]))
    own = io.provenance()
    yc.attrs.update({k: v for k, v in own.items() if k != "kernel_hash"},
                    aggregate_kernel_hash=own["kernel_hash"])
    io.write_atomic(yc, snakemake.output.curves, inputs=snakemake.input)
    write_size_tables(yc, snakemake.output.table, snakemake.output.fit,
                      kernel_seconds(experiments), **snakemake.params.settings)
    io.record_inputs([snakemake.output.table, snakemake.output.fit], [snakemake.output.curves])
    for name in ("table", "fit"):
        log(f"{name}:\n" + open(snakemake.output[name]).read())
