"""Recalibrate the preparation's stop_pressure for one reading of the model (rule
reading_calibration; floedem.studies.readings.recalibrate)."""
from floedem.data import io
from floedem.studies import readings
from floedem.runs.experiment import Experiment
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    v = snakemake.params.settings
    table = readings.recalibrate(v["prep"], v["reading"], Experiment(**v["experiment"]),
                                 v["seeds"], v["scan"], v["settings"], log=log)
    io.write_csv_atomic(table, snakemake.output[0])
    io.record_inputs(snakemake.output, snakemake.input)
    c = table[table.role == "confirmation"].iloc[0]
    log(f"{v['reading']}: stop_pressure {c.stop_pressure:g} gives {c.dev_pure_shear:.3f} +- "
        f"{c.dev_pure_shear_se:.3f} P*/m^2 (meets the tolerance: {bool(c.meets_tolerance)})")
