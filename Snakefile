# floedem: reproduce Hopkins & Hibler (1991) and go beyond. `snakemake -j2` runs it all.
from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version
from floedem.workflow import config_file, memory
from floedem.workflow.campaigns import check_campaign
from floedem.workflow.programme import check_programme

min_version("9.0")


configfile: "config/config.yaml"


try:
    config_file.check_files(workflow.configfiles)  # keys written twice, nested aliases
    config_file.validate(config, f"{workflow.basedir}/workflow/schemas/config.schema.yaml")
    # the values' meaning, before the first job
    check_programme(config, memory.job_memory_mb(workflow.resource_settings))
    if "campaign" in config:  # a user's campaign (config/campaigns/<name>.yaml)
        check_campaign(config, memory.job_memory_mb(workflow.resource_settings))
except ValueError as e:
    raise WorkflowError(f"config: {e}") from None


include: "workflow/rules/common.smk"
include: "workflow/rules/samples.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/experiments.smk"
include: "workflow/rules/aggregation.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/benchmarks.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/size.smk"
include: "workflow/rules/campaigns.smk"
include: "workflow/rules/docs.smk"


rule all:
    input:
        final_products(),
