"""Assemble one set's yield curves from its experiments (rule aggregate)."""
from floedem import io
from floedem.analysis import assemble
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    set_name = snakemake.wildcards.set
    log(f"{set_name}: {len(snakemake.input)} experiments")
    yc = assemble([io.open_dataset(p) for p in snakemake.input], set_name,
                  snakemake.params.curve_key, times=snakemake.params.times)
    yc.attrs.update(io.provenance())
    io.write_atomic(yc, snakemake.output[0])
    log(f"{set_name}: curves {list(yc['curve'].values)}, ratios {list(yc['ratio'].values)}")
