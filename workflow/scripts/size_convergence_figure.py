"""The size-convergence figure from its two tables (rule size_convergence_figure)."""
import pandas as pd

from floedem.data import io
from floedem.plots import plot_size_convergence
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    plot_size_convergence(pd.read_csv(snakemake.input.table), pd.read_csv(snakemake.input.fit),
                          snakemake.output[0])
    log(f"wrote {snakemake.output[0]}")
