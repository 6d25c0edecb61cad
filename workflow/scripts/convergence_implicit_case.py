"""One implicit case of the run-time-against-error study: a safety-factor sweep of the
implicit scheme at one solver setting, against the explicit case's reference (rule
convergence_implicit_case)."""
from floedem.data import io
from floedem.studies.convergence import ImplicitSettings, run_implicit_case
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    sample = io.read_sample(snakemake.input.sample)
    reference = io.open_dataset(snakemake.input.reference)
    ds = run_implicit_case(sample, dict(snakemake.params.base),
                           ImplicitSettings(**snakemake.params.settings), reference)
    ds.attrs["sample_file"] = str(snakemake.input.sample)
    ds.attrs["reference_file"] = str(snakemake.input.reference)
    ds.attrs.update(io.provenance())
    io.write_atomic(ds, snakemake.output[0], inputs=snakemake.input)
    a = ds.attrs
    log(f"implicit, {a['solver']}: accuracy limit {a['accuracy_limit']:.4g} (next "
        f"{a['accuracy_limit_upper']:.4g}) against the explicit reference at safety factor "
        f"{a['reference_safety_factor']:g}")
