# floedem: reproduce Hopkins & Hibler (1991) and go beyond. `snakemake -j2` runs it all.
from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version
from floedem.workflow import preflight

min_version("9.0")


configfile: "config/config.yaml"


try:  # keys written twice, nested aliases, the schema, the values' meaning: before any job
    preflight.check(config, workflow.configfiles,
                    f"{workflow.basedir}/workflow/schemas/config.schema.yaml",
                    workflow.resource_settings)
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
