"""One figure from stored results (rules fig1 and yield_curve_figure). The experiments it
reads directly (the snapshot, the series) are refused when flagged, unless the config allows
them; flagged points are marked (floedem.flags)."""
from floedem import analysis, flags, io, plots
from floedem.experiment import snapshot
from floedem.workflow_support import job_log

with job_log(snakemake.log[0]) as log:
    name = snakemake.wildcards.get("figure", "fig1")
    inp = snakemake.input
    policy = snakemake.params.flags
    curves = lambda: [analysis.load_yield_curve(inp[s]) for s in inp.keys()  # noqa: E731
                      if not s.startswith("series_")]
    experiments = {k: io.open_dataset(inp[k]) for k in inp.keys()
                   if k == "snapshot" or k.startswith("series_")}
    flags.check(flags.flagged_runs(experiments.values()), policy["allow"], f"figure {name}",
                flags.Advice.from_config(policy["timing"], policy["stability"]))
    out = snakemake.output.png
    if name == "fig1":
        plots.fig1(snapshot(experiments["snapshot"]), out)
    elif name == "fig2":
        plots.fig2(analysis.load_yield_curve(inp.friction), out)
    elif name == "fig3":
        plots.fig3(analysis.load_yield_curve(inp.damping), out)
    elif name == "fig4":
        plots.fig4(analysis.load_yield_curve(inp.divergence), out)
    elif name == "normality":
        plots.fig_normality(curves(), out)
    elif name == "failing_fraction":
        series = [experiments[k] for k in inp.keys() if k.startswith("series_")]
        plots.fig_failing_fraction(curves(), series, out)
    elif name == "size_check":
        plots.fig_size_check(analysis.load_yield_curve(inp.size_check), out)
    else:
        raise ValueError(f"unknown figure {name!r}")
    log(f"wrote {out} and its PDF")
