"""Wall time per experiment against error (rule runtime_vs_error_figure)."""
from floedem.data import io
from floedem.plots.convergence import plot_runtime_vs_error
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    plot_runtime_vs_error(io.open_dataset(snakemake.input[0]), snakemake.output[0])
    log(f"wrote {snakemake.output[0]}")
