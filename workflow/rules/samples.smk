# Sample preparation (docs/model.md, section 8): fill -> compact -> relax, one file per stage. The fill
# depends on N and the seed; the compaction also on its friction ({cmu}: 0, the paper's normal
# force alone, unless preparation.compaction_mu is null, then the sample's own mu), so every
# friction value of a seed relaxes from the same compacted sample.


rule prepare_fill:
    output:
        "results/samples/fill/N{n}_seed{seed}.nc",
    params:
        stage="fill",
        prep=fill_parameters,
        code=SAMPLES_CODE,
    log:
        "logs/samples/fill/N{n}_seed{seed}.log",
    benchmark:
        "benchmarks/samples/fill/N{n}_seed{seed}.tsv"
    script:
        "../scripts/prepare_sample.py"


rule prepare_compact:
    input:
        "results/samples/fill/N{n}_seed{seed}.nc",
    output:
        "results/samples/compact/mu{cmu}_N{n}_seed{seed}.nc",
    params:
        stage="compact",
        prep=compact_parameters,
        code=SAMPLES_CODE,
    log:
        "logs/samples/compact/mu{cmu}_N{n}_seed{seed}.log",
    benchmark:
        "benchmarks/samples/compact/mu{cmu}_N{n}_seed{seed}.tsv"
    threads: job_threads
    script:
        "../scripts/prepare_sample.py"


rule prepare_relax:
    input:
        compacted_sample,
    output:
        "results/samples/relax/mu{mu}_N{n}_seed{seed}.nc",
    params:
        stage="relax",
        prep=relax_parameters,
        code=SAMPLES_CODE,
    log:
        "logs/samples/relax/mu{mu}_N{n}_seed{seed}.log",
    benchmark:
        "benchmarks/samples/relax/mu{mu}_N{n}_seed{seed}.tsv"
    threads: job_threads
    script:
        "../scripts/prepare_sample.py"
