"""One stage of a sample (rules prepare_fill, prepare_compact, prepare_relax)."""

from floedem import io, samples
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    w = snakemake.wildcards
    prep = samples.Preparation(**snakemake.params.prep)
    source = io.read_sample(snakemake.input[0]) if snakemake.input else None
    sample = samples.prepare_stage(snakemake.params.stage, prep, float(w.mu), int(w.seed),
                                   source, log=log)
    io.write_sample(sample, snakemake.output[0])
