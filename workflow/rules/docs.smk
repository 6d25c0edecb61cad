# The results page: `snakemake -j1 docs` renders docs/results.md and the README's Table 1
# block from results/published/ only (floedem.workflow.results_page, templates in docs/templates/).
# Not part of `all`; no output files, so it runs whenever it is asked for, and writes a file
# only where its text changes. A missing input names the command that makes it.


rule docs:
    input:
        templates=["docs/templates/results.md.j2", "docs/templates/table1.md.j2"],
    params:
        published="results/published",
        page="docs/results.md",
        readme="README.md",
    log:
        "logs/docs.log",
    localrule: True
    script:
        "../scripts/results_page.py"
