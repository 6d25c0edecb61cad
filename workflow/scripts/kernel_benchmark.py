"""The kernel benchmark (python -m floedem.bench.kernel), stored as JSON (rule kernel_benchmark)."""
import json

from floedem.bench import kernel as bench
from floedem.data import io
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    result = bench.run()
    io.write_json_atomic(result, snakemake.output[0])
    log(json.dumps(result))
