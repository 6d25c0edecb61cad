# floedem: reproduce Hopkins & Hibler (1991) and go beyond. `snakemake -j2` runs it all.
from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate
from floedem.workflow.programme import check_programme

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")
try:
    check_programme(config)  # the values' meaning, before the first job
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
include: "workflow/rules/docs.smk"


rule all:
    input:
        final_products(),
