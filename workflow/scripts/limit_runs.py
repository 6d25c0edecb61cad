"""The runs of one sample in one scheme for the infinite-viscosity limit (rules
limit_implicit, limit_explicit, limit_long; floedem.studies.limit)."""
import json

from floedem.data import io
from floedem.studies.limit import run_set
from floedem.workflow.limit import from_programme
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    study = from_programme(json.loads(snakemake.params.study))
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    sample = io.read_sample(snakemake.input.sample)
    runs = [tuple(r) for r in snakemake.params.runs]
    log(f"{snakemake.output[0]}: {len(runs)} {snakemake.params.scheme} runs to "
        f"{snakemake.params.duration:g} s")
    ds = run_set(sample, study, runs, snakemake.params.scheme, snakemake.params.duration,
                 sample_file=snakemake.input.sample)
    io.write_atomic(ds, snakemake.output[0], inputs=snakemake.input)
    log(f"{snakemake.output[0]}: kernel {float(ds['kernel_s'].sum()):.2f} s in all")
