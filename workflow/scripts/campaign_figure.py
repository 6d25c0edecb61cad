"""A campaign's figure (rule campaign_figure): one set's yield curves, or every set's
overlaid (floedem.plots.campaign)."""
from floedem import analysis
from floedem.data import io
from floedem.plots import campaign
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    curves = [analysis.load_yield_curve(p) for p in snakemake.input]
    out = snakemake.output[0]
    if snakemake.params.overlay:
        campaign.overlay_figure({yc.attrs["set"]: yc for yc in curves}, out)
    else:
        campaign.set_figure(curves[0], out)
    log(f"wrote {out}")
