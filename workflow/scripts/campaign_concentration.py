"""A campaign's strength against concentration (rule campaign_concentration): the isotropic
and pure-shear points of one (mu, kv) at each density of campaign.concentration, their area
fraction over the yield point's window, the exponential and power-law fits
(floedem.analysis.concentration) and the figure (floedem.plots.campaign.concentration_figure);
flagged experiments refused unless the config allows them (floedem.runs.flags)."""
from floedem import analysis
from floedem.data import io
from floedem.plots import campaign
from floedem.runs.flags import Advice, check, flagged_runs
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    series, policy = snakemake.params.series, snakemake.params.flags
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    runs = {name: [io.open_dataset(p) for p in snakemake.input[name]]
            for name in series["stop_pressure"]}
    check(flagged_runs([ds for exps in runs.values() for ds in exps]), policy["allow"],
          "the concentration series", Advice.from_config(policy["timing"], policy["stability"]))
    samples = analysis.sample_values(runs, series["stop_pressure"])
    densities, fits, laws = analysis.concentration_fits(samples)
    io.write_csv_atomic(densities, snakemake.output.densities)
    io.write_csv_atomic(fits, snakemake.output.fits)
    io.record_inputs([snakemake.output.densities, snakemake.output.fits], snakemake.input)
    campaign.concentration_figure(samples, densities, fits, laws, series,
                                  snakemake.output.figure)
    log(fits.to_string())
