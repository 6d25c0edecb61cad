"""Every case of the study in one file and its table (rule runtime_vs_error)."""
from floedem.data import io
from floedem.studies import convergence
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    cases = [io.open_dataset(path) for path in snakemake.input]
    ds = convergence.combine(cases, snakemake.params.main_n)
    io.write_atomic(ds, snakemake.output.nc, inputs=snakemake.input)
    table = convergence.table(ds)
    io.write_csv_atomic(table, snakemake.output.table)
    io.record_inputs(snakemake.output, snakemake.input)
    log(f"{len(cases)} cases, {len(table)} settings")
