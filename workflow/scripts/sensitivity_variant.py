"""Run one variant of the model-sensitivity study (rule sensitivity_variant): from the
workflow's relaxed samples, or from samples prepared in memory with the variant's preparation."""
from floedem.data import io
from floedem.runs import samples
from floedem.studies import sensitivity
from floedem.runs.experiment import Experiment
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    v = snakemake.params.variant
    log(f"variant {snakemake.wildcards.variant}: mu {v['mu']}, seeds {v['seeds']}")
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    if v["prep"] is None:
        by_seed = {s: io.read_sample(snakemake.input[f"seed{s}"]) for s in v["seeds"]}
    else:
        prep = samples.Preparation.from_config(v["prep"])
        by_seed = {s: samples.prepare(prep, v["mu"], s) for s in v["seeds"]}
    ds = sensitivity.run_variant(by_seed, Experiment(**snakemake.params.experiment),
                                 orientations=v["orientations"],
                                 inertia_factor=v["inertia_factor"],
                                 snapshots_per_interval=v["snapshots_per_interval"])
    ds.attrs["variant"] = snakemake.wildcards.variant
    io.write_atomic(ds, snakemake.output[0], inputs=snakemake.input)
