"""floedem side by side with LIGGGHTS (python -m floedem.bench_liggghts), stored as JSON with
the LIGGGHTS cases (input scripts, data files, logs) beside it (rule liggghts_benchmark)."""
from floedem import bench_liggghts
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]):
    bench_liggghts.store(snakemake.output.json, workdir=snakemake.output.cases)
