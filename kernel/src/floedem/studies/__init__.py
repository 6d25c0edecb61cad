"""The studies of the scheme beyond the paper's programme (``snakemake -j2 benchmarks``):
run time against error (:mod:`.convergence`), how well each flag separates its runs
(:mod:`.flag_quality`), and where the scheme breaks with the safety factors to use
(:mod:`.stability`)."""
