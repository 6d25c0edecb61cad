"""The studies beyond the paper's programme, one module each: run time against error
(:mod:`.convergence`), how well each flag separates its runs (:mod:`.flag_quality`), where
the scheme breaks with the safety factors to use (:mod:`.stability`), all in
``snakemake -j2 benchmarks``; and the infinite-viscosity limit of the implicit scheme
(:mod:`.limit`, ``snakemake -j2 limit``)."""
