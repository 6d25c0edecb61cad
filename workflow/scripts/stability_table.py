"""The stability table: limits, recommended safety factors, chatter threshold (rule
stability)."""
from floedem.data import io
from floedem.studies.stability import stability_table
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    study = io.open_dataset(snakemake.input.study)
    stab = io.open_dataset(snakemake.input.stability)
    t = stability_table(study, stab, dict(snakemake.params.defaults))
    io.write_csv_atomic(t, snakemake.output[0])
    io.record_inputs(snakemake.output, snakemake.input)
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
    for name in ("chatter", "flag"):  # the old chatter flag; the experiments' flag
        log(f"{name} threshold {r[name + '_threshold']:.3g}: missed {r[name + '_missed']} of "
            f"{r[name + '_n_high']} runs past 1% error, false flags on {r[name + '_false_flags']} "
            f"of {r[name + '_n_quiet']} under 0.5% ({r[name + '_false_flags_below_limit']} of them "
            f"below their case's accuracy limit); largest value under 0.5% "
            f"{r[name + '_quiet_max']:.3g}, smallest past 1% {r[name + '_high_min']:.3g}")
