"""The kernel benchmark (python -m floedem.bench), stored as JSON (rule kernel_benchmark)."""
import json

from floedem import bench, io
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    result = bench.run()
    io.write_json_atomic(result, snakemake.output[0])
    log(json.dumps(result))
