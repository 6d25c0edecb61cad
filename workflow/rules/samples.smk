# Sample preparation (SPEC 8 step 1): fill -> compact -> relax, one file per stage. The fill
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
    script:
        "../scripts/prepare_sample.py"


# Calibration of the densest state against the one published value, and the sensitivity of
# the experiment stresses to the preparation's choices: `snakemake -j2 calibrate`. The scan's
# fit (a checkpoint) chooses the value; the confirmation variant runs at it.
rule calibration_variant:
    output:
        "results/calibration/variants/{variant}.nc",
    params:
        variant=calibration_variant,
        experiment=calibration_experiment,
        code=CALIBRATION_CODE,
    log:
        "logs/calibration/{variant}.log",
    benchmark:
        "benchmarks/calibration/{variant}.tsv"
    script:
        "../scripts/calibration_variant.py"


checkpoint calibration_fit:
    input:
        # the fit reads the scan; every variant is an input so that they all run before it
        scan=expand("results/calibration/variants/{variant}.nc", variant=calibration_scan()),
        others=expand("results/calibration/variants/{variant}.nc", variant=calibration_variants()),
    output:
        "results/calibration/fit.json",
    params:
        scan=calibration_scan(),
        target=config["calibration"]["target"],
        overlap_limit=config["calibration"]["overlap_limit"],
        fit_degree=config["calibration"]["fit_degree"],
        significant_digits=config["calibration"]["significant_digits"],
        flags=flag_policy(),
        code=CALIBRATION_TABLE_CODE,
    log:
        "logs/calibration/fit.log",
    script:
        "../scripts/calibration_fit.py"


rule calibration_table:
    input:
        unpack(calibration_table_inputs),
    output:
        table=config["calibration"]["result"],
        sensitivity="results/tables/preparation_sensitivity.csv",
        figure="results/figures/preparation_sensitivity.png",
    params:
        variants=calibration_variants(),
        roles=calibration_roles(),
        confirmation=calibration_confirmation,
        baseline=calibration_defaults(),
        defaults=calibration_defaults_values(),
        target=config["calibration"]["target"],
        overlap_limit=config["calibration"]["overlap_limit"],
        tolerance=config["calibration"]["tolerance"],
        configured=config["preparation"]["stop_pressure"],
        mu=config["calibration"]["mu"],
        kv=config["calibration"]["kv"],
        flags=flag_policy(),
        code=CALIBRATION_TABLE_CODE,
    log:
        "logs/calibration/table.log",
    script:
        "../scripts/calibration_table.py"


# The check: the config must hold the chosen value, and the confirmation must meet the
# tolerance (calibration.enforce: false only logs it, for a programme too small to calibrate).
rule calibrate:
    input:
        config["calibration"]["result"],
    params:
        configured=config["preparation"]["stop_pressure"],
        enforce=config["calibration"]["enforce"],
        code=CALIBRATION_TABLE_CODE,
    log:
        "logs/calibration/calibrate.log",
    script:
        "../scripts/calibrate.py"
