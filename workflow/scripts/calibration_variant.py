"""Prepare and shear the samples of one calibration variant (rule calibration_variant)."""
from floedem.data import io
from floedem.studies.calibration import run_variant
from floedem.runs.experiment import Experiment
from floedem.runs.samples import Preparation
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    v = snakemake.params.variant
    prep = Preparation.from_config(v["prep"])
    log(f"variant {snakemake.wildcards.variant}: mu {v['mu']}, seeds {v['seeds']}")
    ds = run_variant(prep, v["mu"], v["seeds"], Experiment(**snakemake.params.experiment))
    ds.attrs["variant"] = snakemake.wildcards.variant
    io.write_atomic(ds, snakemake.output[0], inputs=snakemake.input)
