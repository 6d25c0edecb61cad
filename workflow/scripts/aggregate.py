"""Assemble one set's yield curves from its experiments (rule aggregate); flagged experiments
are refused unless the config allows them (floedem.runs.flags)."""
from floedem.data import io
from floedem.analysis import assemble
from floedem.runs.flags import Advice
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    # a set of the programme ({set}) or of a campaign ({cset})
    set_name = getattr(snakemake.wildcards, "set", None) or snakemake.wildcards.cset
    policy = snakemake.params.flags
    log(f"{set_name}: {len(snakemake.input)} experiments")
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    yc = assemble([io.open_dataset(p) for p in snakemake.input], set_name,
                  snakemake.params.curve_key, times=snakemake.params.times,
                  allow_flagged=policy["allow"],
                  advice=Advice.from_config(policy["timing"], policy["stability"]))
    # kernel_hash stays the experiments' list (assemble); this process's own kernel beside it
    own = io.provenance()
    yc.attrs.update({k: v for k, v in own.items() if k != "kernel_hash"},
                    aggregate_kernel_hash=own["kernel_hash"])
    io.write_atomic(yc, snakemake.output[0], inputs=snakemake.input)
    log(f"{set_name}: curves {list(yc['curve'].values)}, ratios {list(yc['ratio'].values)}, "
        f"{yc.attrs['flagged_experiments']} flagged experiments")
