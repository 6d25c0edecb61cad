"""The flags of every experiment of the programme (rule experiment_flags): listed, never
refused."""
from floedem.runs import flags
from floedem.data import io
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    table = flags.flag_table(snakemake.input)
    io.write_csv_atomic(table, snakemake.output[0])
    io.record_inputs(snakemake.output, snakemake.input)
    log(f"{len(table)} experiments, {int(table.flagged.sum())} flagged; largest chatter "
        f"{table.chatter.max():.3g} ({table.file[table.chatter.idxmax()]})")
