"""Every experiment of one job, from one relaxed sample (rules run_sweep, run_divergence,
run_snapshot), on the rule's threads (the same bits on any count)."""
from floedem.data import io
from floedem.runs.experiment import Experiment, run_experiment
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    sample = io.read_sample(snakemake.input.sample)
    for run, path in zip(snakemake.params.runs, snakemake.output):
        exp = Experiment(**run, threads=snakemake.threads)
        log(f"{path}: mu {exp.mu:g}, kv {exp.kv:g}, e_c {exp.e_c:g}, e_v {exp.e_v:g}, "
            f"orientation {exp.orientation}")
        ds = run_experiment(sample, exp, progress=log, sample_file=snakemake.input.sample)
        io.write_atomic(ds, path, inputs=snakemake.input)
        log(f"{path}: {ds.attrs['steps']} steps, dt {ds.attrs['dt']:.4g} s, "
            f"kernel {ds.attrs['wall_time_s']:.2f} s")
