"""The stability table: limits, recommended safety factors, chatter threshold (rule
stability)."""
from floedem import convergence, io
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    study = io.open_dataset(snakemake.input.study)
    stab = io.open_dataset(snakemake.input.stability)
    t = convergence.stability_table(study, stab, dict(snakemake.params.defaults))
    t.to_csv(snakemake.output[0], index=False, float_format="%.6g")
    for _, r in t.iterrows():
        log(f"kv {r.kv:g}: accuracy limit {r.sf_accuracy:.4g}, fastest under the tolerance "
            f"{r.sf_fastest_stress_only:g} (error {r.error_at_fastest:.3g}, chatter "
            f"{r.chatter_at_fastest:.3g}), recommended {r.sf_recommended:g} "
            f"(error {r.error_at_recommended:.3g}), configured {r.sf_config:g} (error "
            f"{r.error_at_config:.3g}, flagged {bool(r.flagged)}; {r.n_flagged_runs} flagged runs in "
            f"the study); elastic blow-up {r.sf_blowup_exception:.4g} (half-radius check alone "
            f"{r.sf_blowup_displacement:.4g}), energy {r.sf_blowup_energy:.4g}, oscillator 1, two "
            f"disks {r.sf_two_disks:.3g}")
    r = t.iloc[0]
    verdict = "separates" if r.chatter_ok else "does NOT separate"
    log(f"chatter threshold {r.chatter_threshold:.3g} {verdict} the study: largest chatter "
        f"under 0.5% error {r.chatter_quiet_max:.3g}, smallest over 1% {r.chatter_high_min:.3g}, "
        f"missed {r.chatter_missed}, false alarms {r.chatter_false_alarms}")
