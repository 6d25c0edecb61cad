"""One case of the run-time-against-error study: a safety-factor sweep at one kv, ratio and N
(rule convergence_case)."""
from floedem.data import io
from floedem.studies.convergence import CaseSettings, run_case
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    sample = io.read_sample(snakemake.input.sample)
    ds = run_case(sample, dict(snakemake.params.base), CaseSettings(**snakemake.params.settings))
    ds.attrs["sample_file"] = str(snakemake.input.sample)
    ds.attrs.update(io.provenance())
    io.write_atomic(ds, snakemake.output[0], inputs=snakemake.input)
    a = ds.attrs
    log(f"reference safety factor {a['reference_safety_factor']:g}: Richardson (first order) "
        f"{a['richardson_first_order']:.3g}, chaos floor {a['chaos_floor']:.3g}, sensitivity floor "
        f"{a['sensitivity_floor']:.3g}; accuracy limit "
        f"{a['accuracy_limit']:.4g} (next {a['accuracy_limit_upper']:.4g}); margins agree to "
        f"round-off: {bool(a['margin_agrees_to_roundoff'])} ({a['margin_max_deviation']:.3g})")
