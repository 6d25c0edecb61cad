"""Table 1, the yield-curve fits and the size check as CSV (rule tables)."""
import pandas as pd

from floedem import analysis
from floedem.data import io
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    curves = {s: analysis.load_yield_curve(p) for s, p in snakemake.input.items()}
    analysis.write_table1(curves["friction"], snakemake.output.table1)
    analysis.write_yield_fits(list(curves.values()), snakemake.output.yield_fits)
    analysis.write_size_check(curves["size_check"], snakemake.output.size_check)
    io.write_csv_atomic(pd.concat([analysis.point_vs_last(c) for c in curves.values()]),
                        snakemake.output.point_vs_last)
    analysis.write_divergence_intercepts(curves["divergence"], snakemake.output.divergence_intercepts)
    io.record_inputs(snakemake.output, snakemake.input)
    for name in ("table1", "yield_fits", "size_check", "point_vs_last", "divergence_intercepts"):
        log(f"{name}:\n" + open(snakemake.output[name]).read())
