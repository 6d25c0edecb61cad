"""A campaign's fits.csv (rule campaign_fits): every curve's fits with their standard errors
over samples (floedem.analysis.set_fits), beside its set's role, floe-size distribution and
density (the stop criterion's pressure and the relaxed samples' mean area fraction), and
whether the yield atlas holds its curves (in_atlas)."""
import numpy as np
import pandas as pd

from floedem import analysis
from floedem.data import io
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    tables = []
    for s in snakemake.params.sets:
        fits = analysis.set_fits(analysis.load_yield_curve(snakemake.input[s["set"]]))
        density = [float(io.read_sample(p).attrs["area_fraction"])
                   for p in snakemake.input[f"samples_{s['set']}"]]
        fits.insert(1, "role", s["role"])
        fits.insert(2, "size_distribution", s["size_distribution"])
        fits.insert(3, "stop_pressure", s["stop_pressure"])
        fits.insert(4, "sample_area_fraction", float(np.mean(density)))
        fits["in_atlas"] = s["in_atlas"]  # campaign.atlas holds the set's curves
        tables.append(fits)
    io.write_csv_atomic(pd.concat(tables, ignore_index=True), snakemake.output[0])
    io.record_inputs(snakemake.output, snakemake.input)
    log(open(snakemake.output[0]).read())
