"""Check the calibration against the config (rule calibrate): fails naming both numbers when
preparation.stop_pressure is not the chosen value, or when the confirmation misses the
tolerance (unless calibration.enforce is false)."""
import pandas as pd

from floedem.data import io
from floedem.studies.calibration import check_calibration
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]):
    p = snakemake.params
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    check_calibration(pd.read_csv(snakemake.input[0]), p.configured, p.enforce)
