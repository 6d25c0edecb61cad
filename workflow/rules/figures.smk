# Every figure and table of the paper (SPEC 9), and the analysis beyond it, from stored results.


rule fig1:
    input:
        snapshot="results/experiments/snapshot/figure1.nc",
    output:
        png=report("results/figures/fig1.png", caption="../report/fig1.rst", category="Figures"),
        pdf="results/figures/fig1.pdf",
    params:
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
        code=ANALYSIS_CODE,
    log:
        "logs/figures/{figure}.log",
    script:
        "../scripts/figure.py"


rule tables:
    input:
        **curves(*SETS),
    output:
        table1=report("results/tables/table1.csv", caption="../report/table1.rst",
                      category="Tables"),
        yield_fits=report("results/tables/yield_fits.csv", caption="../report/yield_fits.rst",
                          category="Tables"),
        size_check=report("results/tables/size_check.csv", caption="../report/size_check_table.rst",
                          category="Tables"),
        point_vs_last=report("results/tables/point_vs_last.csv",
                             caption="../report/point_vs_last.rst", category="Tables"),
        divergence_intercepts=report("results/tables/divergence_intercepts.csv",
                                     caption="../report/divergence_intercepts.rst",
                                     category="Tables"),
    params:
        code=ANALYSIS_CODE,
    log:
        "logs/figures/tables.log",
    script:
        "../scripts/tables.py"
