# A user's campaign (config/campaigns/<name>.yaml; docs/running.md, "Your own campaign"):
# `snakemake -j2 --configfile config/campaigns/<name>.yaml campaign` makes
# results/campaigns/<name>/: the samples of each set's preparation ({prep}: its floe-size
# distribution and density), one job per experiment (grouped on a cluster, as the programme's
# are), one yield-curve file per set, the fits, a figure per set and one of them all. The
# helpers: floedem.workflow.campaigns, bound to the config here.
import re

from floedem.workflow import campaigns

campaign_products = partial(campaigns.products, config)
campaign_stage = partial(campaigns.stage_parameters, config)
campaign_compacted = partial(campaigns.compacted_sample, config)
campaign_job = partial(campaigns.experiment_job, config)
campaign_curve_inputs = partial(campaigns.aggregate_inputs, config)
campaign_curve_key = partial(campaigns.curve_key, config)
campaign_times = partial(campaigns.aggregate_times, config)
campaign_fits_inputs = partial(campaigns.fits_inputs, config)
# the campaign wildcard matches the config's campaign only (the helpers read the config's)
CAMPAIGN_CONSTRAINTS = dict(campaign=re.escape(config["campaign"]["name"]) if "campaign" in config
                            else r"(?!)", prep=r"[A-Za-z0-9.+-]+",
                            size=r"normal|doubled", cset=r"[A-Za-z0-9][A-Za-z0-9_-]*")
CAMPAIGN = "results/campaigns/{campaign}"
CAMPAIGN_LOGS = "logs/campaigns/{campaign}"
CAMPAIGN_BENCHMARKS = "benchmarks/campaigns/{campaign}"


def _campaign_params():
    """What the fits and figures need of the config (None without a campaign)."""
    if "campaign" not in config:
        return dict(sets=[], flags=flag_policy())
    return dict(sets=campaigns.set_table(config), flags=campaigns.flag_policy(config))


rule campaign:
    input:
        lambda wildcards: campaign_products(),


rule campaign_fill:
    output:
        CAMPAIGN + "/samples/fill/{prep}_N{n}_seed{seed}.nc",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        stage="fill",
        prep=partial(campaign_stage, "fill"),
        code=SAMPLES_CODE,
    log:
        CAMPAIGN_LOGS + "/samples/fill/{prep}_N{n}_seed{seed}.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/samples/fill/{prep}_N{n}_seed{seed}.tsv"
    script:
        "../scripts/prepare_sample.py"


rule campaign_compact:
    input:
        CAMPAIGN + "/samples/fill/{prep}_N{n}_seed{seed}.nc",
    output:
        CAMPAIGN + "/samples/compact/{prep}_mu{cmu}_N{n}_seed{seed}.nc",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        stage="compact",
        prep=partial(campaign_stage, "compact"),
        code=SAMPLES_CODE,
    log:
        CAMPAIGN_LOGS + "/samples/compact/{prep}_mu{cmu}_N{n}_seed{seed}.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/samples/compact/{prep}_mu{cmu}_N{n}_seed{seed}.tsv"
    threads: job_threads
    script:
        "../scripts/prepare_sample.py"


rule campaign_relax:
    input:
        campaign_compacted,
    output:
        CAMPAIGN + "/samples/relax/{prep}_mu{mu}_N{n}_seed{seed}.nc",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        stage="relax",
        prep=partial(campaign_stage, "relax"),
        code=SAMPLES_CODE,
    log:
        CAMPAIGN_LOGS + "/samples/relax/{prep}_mu{mu}_N{n}_seed{seed}.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/samples/relax/{prep}_mu{mu}_N{n}_seed{seed}.tsv"
    threads: job_threads
    script:
        "../scripts/prepare_sample.py"


rule campaign_experiment:
    input:
        sample=CAMPAIGN + "/samples/relax/{prep}_mu{mu}_N{n}_seed{seed}.nc",
    output:
        CAMPAIGN + "/experiments/{prep}_mu{mu}_kv{kv}_N{n}_{size}_seed{seed}/ev{ev}_{o}.nc",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        runs=campaign_job,
        code=EXPERIMENT_CODE,
    log:
        CAMPAIGN_LOGS + "/experiments/{prep}_mu{mu}_kv{kv}_N{n}_{size}_seed{seed}/ev{ev}_{o}.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/experiments/{prep}_mu{mu}_kv{kv}_N{n}_{size}_seed{seed}/ev{ev}_{o}.tsv"
    threads: job_threads
    group:
        "experiments"
    script:
        "../scripts/run_experiments.py"


rule campaign_curves:
    input:
        campaign_curve_inputs,
    output:
        CAMPAIGN + "/yield_curves/{cset}.nc",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        curve_key=campaign_curve_key,
        times=campaign_times,
        flags=lambda wildcards: _campaign_params()["flags"],
        code=ANALYSIS_CODE,
    log:
        CAMPAIGN_LOGS + "/yield_curves/{cset}.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/yield_curves/{cset}.tsv"
    script:
        "../scripts/aggregate.py"


rule campaign_fits:
    input:
        unpack(campaign_fits_inputs),
    output:
        CAMPAIGN + "/fits.csv",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        sets=lambda wildcards: _campaign_params()["sets"],
        code=ANALYSIS_CODE,
    log:
        CAMPAIGN_LOGS + "/fits.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/fits.tsv"
    script:
        "../scripts/campaign_fits.py"


rule campaign_figure:
    input:
        lambda wildcards: (campaigns.curve_file(config, wildcards.cset)
                           if wildcards.cset != campaigns.OVERLAY
                           else [campaigns.curve_file(config, s) for s in campaigns.set_names(config)]),
    output:
        CAMPAIGN + "/figures/{cset}.png",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        overlay=lambda wildcards: wildcards.cset == campaigns.OVERLAY,
        code=ANALYSIS_CODE,
    log:
        CAMPAIGN_LOGS + "/figures/{cset}.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/figures/{cset}.tsv"
    script:
        "../scripts/campaign_figure.py"


rule campaign_atlas:
    input:
        CAMPAIGN + "/fits.csv",
    output:
        atlas=CAMPAIGN + "/yield_atlas.nc",
        figure=CAMPAIGN + "/yield_atlas.png",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        pstar=float(config["constants"]["pstar"]),
        code=ANALYSIS_CODE,
    log:
        CAMPAIGN_LOGS + "/yield_atlas.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/yield_atlas.tsv"
    script:
        "../scripts/campaign_atlas.py"


rule campaign_concentration:
    input:
        unpack(lambda wildcards: campaigns.concentration_inputs(config)),
    output:
        densities=CAMPAIGN + "/concentration.csv",
        fits=CAMPAIGN + "/concentration_fit.csv",
        figure=CAMPAIGN + "/concentration.png",
    wildcard_constraints:
        **CAMPAIGN_CONSTRAINTS,
    params:
        series=lambda wildcards: campaigns.concentration_params(config),
        flags=lambda wildcards: _campaign_params()["flags"],
        code=ANALYSIS_CODE,
    log:
        CAMPAIGN_LOGS + "/concentration.log",
    benchmark:
        CAMPAIGN_BENCHMARKS + "/concentration.tsv"
    script:
        "../scripts/campaign_concentration.py"
