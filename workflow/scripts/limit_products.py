"""The tables, the netCDF and the figure of the infinite-viscosity limit, and claim 8's
direct test (results/tables/kv_limit_claim.csv, the claims table's columns) with its verdict
in the log (rule limit_products; floedem.studies.limit)."""
import json

import pandas as pd

from floedem.data import io
from floedem.claims import CLAIMS_COLUMNS
from floedem.plots import plot_kv_limit
from floedem.studies import limit
from floedem.workflow.limit import from_programme
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    study = from_programme(json.loads(snakemake.params.study))
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    runs = [io.open_dataset(p) for p in [*snakemake.input.implicit, *snakemake.input.explicit]]
    pts = limit.points(runs, study.pstar)
    fits = limit.fit_table(pts, study)
    table = limit.limit_table(pts, fits, study)
    checks = limit.check_table(pts)
    long = limit.long_table([io.open_dataset(p) for p in snakemake.input.long], study)
    io.write_csv_atomic(table, snakemake.output.table)
    io.write_csv_atomic(fits, snakemake.output.fits)
    io.write_csv_atomic(checks, snakemake.output.checks)
    io.write_csv_atomic(long, snakemake.output.long)
    io.write_atomic(limit.combined(runs, study), snakemake.output.nc, inputs=snakemake.input)
    plot_kv_limit(table, fits, study, snakemake.output.figure)
    row = limit.claim_row(table, study.reference_kv, tolerance=study.tolerance)
    io.write_csv_atomic(pd.DataFrame([row.as_dict()], columns=list(CLAIMS_COLUMNS)),
                        snakemake.output.claim)
    io.record_inputs(snakemake.output, snakemake.input)
    v = limit.limit_verdict(table, study.reference_kv)
    log(f"kv {v.kv:g} from the limit: {v.distance:.4g} P*/m^2 rms ({100 * v.relative:.3g}% of "
        f"the mean stress) = {v.z:.3g} standard errors of the seeds "
        f"({v.standard_error:.4g} P*/m^2): {v.verdict}; claim 8 {row.verdict} (within "
        f"{study.tolerance:g} of the mean stress)")
    for _, f in fits.iterrows():
        log(f"ratio {f['ratio']:+g} {f['quantity']}: limit {f['limit']:.5g} ({f['method']}), "
            f"rate {f['rate']:.3g}, kv {f['reference_kv']:g} off by "
            f"{100 * f['reference_relative']:.3g}% of the mean stress")
    if len(checks):
        log(f"explicit against implicit, largest |change| of the mean stress: "
            f"{100 * checks['mean_stress_change'].abs().max():.3g}%, of sigma1': "
            f"{100 * checks['sigma_dev_change'].abs().max():.3g}% ({len(checks)} runs)")
