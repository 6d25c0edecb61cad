"""floedem side by side with LIGGGHTS (python -m floedem.bench.vs_liggghts), stored as JSON with
the LIGGGHTS cases (input scripts, data files, logs) beside it (rule liggghts_benchmark)."""
from floedem.bench import vs_liggghts as bench_liggghts
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]):
    bench_liggghts.store(snakemake.output.json, workdir=snakemake.output.cases)
