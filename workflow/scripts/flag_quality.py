"""Misses and false flags of every candidate indicator against its threshold (rule
flag_quality)."""
from floedem.data import io
from floedem.plots.convergence import plot_flag_quality
from floedem.studies.flag_quality import flag_quality
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    study = io.open_dataset(snakemake.input[0])
    table = flag_quality(study, domains=snakemake.params.domains)  # the programme's runs
    io.write_csv_atomic(table, snakemake.output.table)
    io.record_inputs(snakemake.output, snakemake.input)
    plot_flag_quality(table, snakemake.output.figure)
    for _, r in table[table.own == 1].iterrows():
        log(f"{r.scheme} ({r.domain}): {r.indicator} at {r.threshold:.3g}: missed {r.missed} of "
            f"{r.n_high} runs past 1% error ({r.missed_within_chaos} within their chaos floor), "
            f"false flags on {r.false_flags} of {r.n_quiet} under 0.5%")
