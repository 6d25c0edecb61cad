"""Check the calibration against the config (rule calibrate): fails naming both numbers when
preparation.stop_pressure is not the chosen value, or when the confirmation misses the
tolerance (unless calibration.enforce is false)."""
import pandas as pd

from floedem.studies.calibration import check_calibration
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]):
    p = snakemake.params
    check_calibration(pd.read_csv(snakemake.input[0]), p.configured, p.enforce)
