"""The kernel benchmark (python -m floedem.bench), stored as JSON (rule kernel_benchmark)."""
import json

from floedem import bench
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    result = bench.run(log=log)
    with open(snakemake.output[0], "w") as f:
        json.dump(result, f, indent=2)
    log(json.dumps(result))
