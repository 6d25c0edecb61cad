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
    benchmark:
        "benchmarks/calibration_fit.tsv"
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
    benchmark:
        "benchmarks/calibration_table.tsv"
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
