"""The paper's Table 1 beside floedem's, with the standard error over samples (rule
table1_vs_paper)."""
from floedem import analysis, claims
from floedem.data import io
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    friction = analysis.load_yield_curve(snakemake.input.friction)
    claims.write_table1_vs_paper(friction, snakemake.output[0])
    io.record_inputs(snakemake.output, snakemake.input)
    log("table1_vs_paper:\n" + open(snakemake.output[0]).read())
