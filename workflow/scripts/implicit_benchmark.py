"""The implicit scheme's benchmark (python -m floedem.bench.implicit), stored as JSON (rule
implicit_benchmark)."""
import contextlib
import io as _io

from floedem.bench import implicit as bench_implicit
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    args = [*snakemake.params.args, "--output", snakemake.output[0]]
    log(f"python -m floedem.bench.implicit {' '.join(args)}")
    out = _io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        bench_implicit.main(args)
    for line in out.getvalue().splitlines():
        log(line)
