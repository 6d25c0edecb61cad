"""One figure from stored results (rules fig1 and yield_curve_figure), drawn as the figure
table says (floedem.workflow.figures). The experiments it reads directly (the snapshot, the
series) are refused when flagged, unless the config allows them; flagged points are marked
(floedem.runs.flags)."""
from floedem import analysis
from floedem.runs import flags
from floedem.data import io
from floedem.runs.experiment import snapshot
from floedem.plots import draw
from floedem.workflow.figures import FIGURES
from floedem.workflow.support import job_log

with job_log(snakemake.log[0]) as log:
    io.check_inputs(snakemake.input)  # each is as it was made (floedem.data.digests)
    figure = FIGURES[snakemake.wildcards.get("figure", "fig1")]
    inp = snakemake.input
    policy = snakemake.params.flags
    experiments = {k: io.open_dataset(inp[k]) for k in inp.keys()
                   if k == "snapshot" or k.startswith("series_")}
    flags.check(flags.flagged_runs(experiments.values()), policy["allow"], f"figure {figure.name}",
                flags.Advice.from_config(policy["timing"], policy["stability"]))
    out = snakemake.output.png
    draw(figure, out, curves={s: analysis.load_yield_curve(inp[s]) for s in figure.sets},
         snapshot=snapshot(experiments["snapshot"]) if "snapshot" in experiments else None,
         series=[experiments[k] for k in inp.keys() if k.startswith("series_")])
    log(f"wrote {out} and its PDF")
