"""A campaign's yield atlas (rule campaign_atlas): the fits on a grid of mu and kv
(floedem.analysis.yield_atlas)."""
import pandas as pd

from floedem import analysis
from floedem.data import io
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    fits = pd.read_csv(snakemake.input[0])
    atlas = analysis.yield_atlas(fits, snakemake.params.pstar,
                                 title=f"yield atlas of campaign {snakemake.wildcards.campaign}")
    atlas.attrs.update(io.provenance())
    io.write_atomic(atlas, snakemake.output[0], inputs=snakemake.input)
    log(f"wrote {snakemake.output[0]}: mu {list(atlas['mu'].values)}, kv {list(atlas['kv'].values)}")
