"""Summarize the calibration variants into the calibration table, the sensitivity table and
its figure (rule calibrate)."""
from floedem import io
from floedem.calibration import choose_stop_pressure, summarize
from floedem.plots_calibration import plot_sensitivity
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    p = snakemake.params
    variants = {name: io.open_dataset(path) for name, path in zip(p.variants, snakemake.input)}
    table = summarize(variants, p.target, p.overlap_limit)
    best = choose_stop_pressure(table)
    scan = table[table.parameter == "stop_pressure"].copy()
    scan["chosen"] = scan.variant == best.variant
    scan["in_config"] = scan.value == float(p.chosen)
    io.write_csv_atomic(scan, snakemake.output.table)
    io.write_csv_atomic(table, snakemake.output.sensitivity)
    plot_sensitivity(table, p.target, p.overlap_limit, snakemake.output.figure)
    log(f"closest sensible stop_pressure: {best.value:g} (deviatoric stress "
        f"{best.dev_pure_shear:.3f} P*/m^2 against the target {p.target}, misfit "
        f"{100 * best.misfit:+.1f}%, mean overlap {best.overlap_mean:.4f} d); config has "
        f"{p.chosen}")
