# Every figure of the paper (docs/model.md, section 10), and the analysis beyond it, from stored
# results; which figures, their sets and captions: the figure table, floedem.workflow.figures.


rule fig1:
    input:
        snapshot="results/experiments/snapshot/figure1.nc",
    output:
        png=report("results/figures/fig1.png", caption="../report/figure.rst", category="Figures"),
        pdf="results/figures/fig1.pdf",
    params:
        flags=flag_policy([config["figure1"]["kv"]]),
        code=ANALYSIS_CODE,
        caption=FIGURES["fig1"].caption,
    log:
        "logs/figures/fig1.log",
    benchmark:
        "benchmarks/figures/fig1.tsv"
    script:
        "../scripts/figure.py"


rule yield_curve_figure:
    input:
        unpack(figure_inputs),
    output:
        png=report("results/figures/{figure}.png", caption="../report/figure.rst",
                   category="Figures"),
        pdf="results/figures/{figure}.pdf",
    wildcard_constraints:
        figure="|".join(FIGURE_SETS),
    params:
        flags=figure_flag_policy,
        code=ANALYSIS_CODE,
        caption=figure_caption,
    log:
        "logs/figures/{figure}.log",
    benchmark:
        "benchmarks/figures/{figure}.tsv"
    script:
        "../scripts/figure.py"
