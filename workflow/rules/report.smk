# `snakemake --report results/report.html`: the figures and tables with their captions.

report: "../report/workflow.rst"
