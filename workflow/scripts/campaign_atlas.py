"""A campaign's yield atlas (rule campaign_atlas): the fits on a grid of mu and kv
(floedem.analysis.yield_atlas) and its figure, e and P against mu per kv
(floedem.plots.campaign.atlas_figure)."""
import pandas as pd

from floedem import analysis
from floedem.data import io
from floedem.plots import campaign
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    fits = pd.read_csv(snakemake.input[0])
    fits = fits[fits["in_atlas"]]  # the curves of the atlas's sets (campaign.atlas)
    atlas = analysis.yield_atlas(fits, snakemake.params.pstar,
                                 title=f"yield atlas of campaign {snakemake.wildcards.campaign}")
    atlas.attrs.update(io.provenance())
    io.write_atomic(atlas, snakemake.output.atlas, inputs=snakemake.input)
    campaign.atlas_figure(atlas, snakemake.output.figure)
    log(f"wrote {snakemake.output.atlas} and its figure: mu {list(atlas['mu'].values)}, "
        f"kv {list(atlas['kv'].values)}")
