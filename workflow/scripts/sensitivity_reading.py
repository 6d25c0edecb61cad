"""Run one reading of the model on the whole friction set (rule sensitivity_reading): from
the workflow's relaxed samples, or, recalibrated, from samples prepared in memory at the
reading's own calibrated stop_pressure (floedem.studies.readings)."""
import pandas as pd

from floedem.data import io
from floedem.runs import samples
from floedem.studies import readings
from floedem.runs.experiment import Experiment
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    v = snakemake.params.settings
    log(f"reading {snakemake.wildcards.reading}: mu {v['mus']}, seeds {v['seeds']}")
    if v["recalibrated"]:
        stop = readings.chosen_stop_pressure(pd.read_csv(snakemake.input.calibration))
        log(f"recalibrated stop_pressure {stop:g}")
        prep = samples.Preparation.from_config({**v["prep"], "stop_pressure": stop})
        by = readings.prepare_friction_samples(prep, v["mus"], v["seeds"])
    else:
        by = {(mu, seed): io.read_sample(snakemake.input[f"mu{mu:g}_seed{seed}"])
              for mu in v["mus"] for seed in v["seeds"]}
    yc = readings.run_friction_set(by, {mu: Experiment(**e) for mu, e in v["experiments"].items()},
                                   v["e_v"], v["orientations"], v["reading"], log=log)
    yc.attrs["variant"] = snakemake.wildcards.reading
    yc.attrs["recalibrated"] = int(v["recalibrated"])
    io.write_atomic(yc, snakemake.output[0], inputs=snakemake.input)
