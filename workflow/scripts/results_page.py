"""docs/results.md and the README's Table 1 block from results/published/ (rule docs)."""
import sys
from pathlib import Path

from floedem.workflow.results_page import MissingInputError, build

p = snakemake.params
with open(snakemake.log[0], "w") as log:
    try:
        templates = Path(snakemake.input.templates[0]).parent  # docs/templates
        changed = build(Path(p.published), templates, Path(p.page), Path(p.readme))
    except MissingInputError as e:
        log.write(f"{e}\n")
        sys.exit(f"rule docs: {e}")
    message = "\n".join(f"wrote {c}" for c in changed) or f"{p.page} and {p.readme} unchanged"
    log.write(message + "\n")
    print(message)
