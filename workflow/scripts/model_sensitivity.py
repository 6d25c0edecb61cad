"""The model-sensitivity table, its per-run values and its figure (rule model_sensitivity);
flagged runs are refused unless the config allows them (floedem.runs.flags)."""
from floedem.data import io
from floedem.studies import sensitivity
from floedem.runs.flags import Advice
from floedem.plots.sensitivity import plot_model_sensitivity
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    variants = {name: io.open_dataset(path)
                for name, path in zip(snakemake.params.variants, snakemake.input)}
    policy = snakemake.params.flags
    table, per_run = sensitivity.summarize(
        variants, windows=snakemake.params.windows, allow_flagged=policy["allow"],
        advice=Advice.from_config(policy["timing"], policy["stability"]))
    sensitivity.write(table, per_run, snakemake.output.table, snakemake.output.nc)
    io.record_inputs(snakemake.output, snakemake.input)
    plot_model_sensitivity(table, snakemake.output.figure)
    for row in table.itertuples():
        log(f"{row.variant}: normal {row.sigma1_dev_normal:.4f} ({row.delta_normal:+.4f} "
            f"+- {row.delta_normal_se:.4f}), tangential {row.sigma1_dev_tangential:.4f} "
            f"({row.delta_tangential:+.4f} +- {row.delta_tangential_se:.4f}) P*/m^2")
    log("stress arm, radius-arm snapshots against the kernel: " + ", ".join(
        f"{k} {v:.4g}" for k, v in per_run.attrs.items() if k.startswith(("snapshot_", "arm_ratio"))))
