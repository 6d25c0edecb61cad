"""Fit the stop-pressure scan and choose the calibrated value (checkpoint calibration_fit);
flagged runs are refused unless the config allows them (floedem.runs.flags)."""
from floedem.data import io
from floedem.studies.calibration import fit_root, summarize
from floedem.runs.flags import Advice
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    p = snakemake.params
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    scan = summarize({name: io.open_dataset(path) for name, path in zip(p.scan, snakemake.input.scan)},
                     p.target, p.overlap_limit, allow_flagged=p.flags["allow"],
                     advice=Advice.from_config(p.flags["timing"], p.flags["stability"]))
    fit = fit_root(scan.value, scan.dev_pure_shear, p.target, p.fit_degree, p.significant_digits)
    io.write_json_atomic(fit, snakemake.output[0])
    log(f"fit of degree {fit['degree']} through {len(scan)} scan points (rms {fit['rms']:.3g} "
        f"P*/m^2): root {fit['root']:.6g}, chosen stop_pressure {fit['chosen']:g}")
