"""The model-sensitivity table, its per-run values and its figure (rule model_sensitivity);
flagged runs are refused unless the config allows them (floedem.runs.flags)."""
import pandas as pd

from floedem.data import io
from floedem.studies import readings, sensitivity
from floedem.runs.flags import Advice
from floedem.plots.sensitivity import plot_model_sensitivity
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    p = snakemake.params
    variants = {name: io.open_dataset(path)
                for name, path in zip(p.variants, snakemake.input.variants)}
    policy = p.flags
    table, per_run = sensitivity.summarize(
        variants, windows=p.windows, allow_flagged=policy["allow"],
        advice=Advice.from_config(policy["timing"], policy["stability"]))
    curves = {name: io.open_dataset(path) for name, path in zip(p.readings, snakemake.input.readings)}
    calibrations = {r: pd.read_csv(path) for r, path in zip(p.recalibrate, snakemake.input.calibrations)}
    rows = readings.reading_table(curves, calibrations)
    readings.check_recalibrated(rows, p.recalibrate, p.mu, p.threshold)
    table = readings.combined(table, rows, sensitivity.TABLE_COLUMNS, p.mu)
    sensitivity.write(table, per_run, snakemake.output.table, snakemake.output.nc,
                      snakemake.input)
    io.record_inputs(snakemake.output, snakemake.input)
    plot_model_sensitivity(table, snakemake.output.figure)
    for row in table.itertuples():
        log(f"{row.variant} (mu {row.mu:g}): normal {row.sigma1_dev_normal:.4f} ({row.delta_normal:+.4f} "
            f"+- {row.delta_normal_se:.4f}), tangential {row.sigma1_dev_tangential:.4f} "
            f"({row.delta_tangential:+.4f} +- {row.delta_tangential_se:.4f}) P*/m^2")
    log("stress arm, radius-arm snapshots against the kernel: " + ", ".join(
        f"{k} {v:.4g}" for k, v in per_run.attrs.items() if k.startswith(("snapshot_", "arm_ratio"))))
