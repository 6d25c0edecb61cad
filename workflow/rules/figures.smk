# Every figure of the paper (SPEC 9), and the analysis beyond it, from stored results.


rule fig1:
    input:
        snapshot="results/experiments/snapshot/figure1.nc",
    output:
        png=report("results/figures/fig1.png", caption="../report/fig1.rst", category="Figures"),
        pdf="results/figures/fig1.pdf",
    params:
        flags=flag_policy(),
        code=ANALYSIS_CODE,
    log:
        "logs/figures/fig1.log",
    script:
        "../scripts/figure.py"


rule yield_curve_figure:
    input:
        unpack(figure_inputs),
    output:
        png=report("results/figures/{figure}.png", caption="../report/yield_curve_figure.rst",
                   category="Figures"),
        pdf="results/figures/{figure}.pdf",
    wildcard_constraints:
        figure="fig2|fig3|fig4|normality|failing_fraction|size_check",
    params:
        flags=flag_policy(),
        code=ANALYSIS_CODE,
    log:
        "logs/figures/{figure}.log",
    script:
        "../scripts/figure.py"
