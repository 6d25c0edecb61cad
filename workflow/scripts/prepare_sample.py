"""One stage of a sample (rules prepare_fill, prepare_compact, prepare_relax), on the rule's
threads (the same bits on any count)."""

from floedem.data import io
from floedem.runs import samples
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]):
    w = snakemake.wildcards
    stage = snakemake.params.stage
    prep = samples.Preparation(**snakemake.params.prep)
    if stage == "compact":
        # the file name's mu is the compaction's friction (the sample's own where compaction_mu
        # is null): it must be the one this preparation compacts with
        mu = float(w.cmu)
        if samples.compaction_friction(prep, mu) != mu:
            raise ValueError(f"{snakemake.output[0]}: a compaction with friction {mu:g} was "
                             f"asked for, but preparation.compaction_mu is {prep.compaction_mu:g}")
    else:
        mu = float(w.mu) if stage == "relax" else None
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    source = io.read_sample(snakemake.input[0]) if snakemake.input else None
    sample = samples.prepare_stage(stage, prep, mu, int(w.seed), source, snakemake.threads)
    io.write_sample(sample, snakemake.output[0], inputs=snakemake.input)
