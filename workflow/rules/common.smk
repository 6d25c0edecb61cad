# Helpers: the programme as file lists, and the parameters each job needs, all from config.
import json
from functools import partial

from floedem import programme
from floedem.calibration import variant_name
from floedem.plots.figures import FIGURES as FIGURE_TABLE, made_by
from floedem.workflow_support import code_hash

# Code versions as params: a job reruns when the kernel or the modules it runs change.
KERNEL = code_hash("kernel", "numbers")
SAMPLES_CODE = code_hash("kernel", "io", "variables", "samples", "numbers")
EXPERIMENT_CODE = code_hash("kernel", "io", "variables", "experiment", "checks", "step_check",
                            "stress_error", "analysis", "flags", "numbers")
CALIBRATION_CODE = code_hash("kernel", "io", "variables", "samples", "experiment", "checks",
                             "step_check", "stress_error", "analysis", "calibration", "flags",
                             "numbers")
CALIBRATION_TABLE_CODE = code_hash("calibration", "plots", "flags")
ANALYSIS_CODE = code_hash("analysis", "variables", "plots", "experiment", "flags")
CLAIMS_CODE = code_hash("analysis", "claims", "experiment", "flags", "numbers")
FLAGS_CODE = code_hash("flags", "io", "checks", "numbers")

wildcard_constraints:
    mu=r"[0-9.]+",
    cmu=r"[0-9.]+",
    kv=r"[0-9.]+",
    n=r"\d+",
    seed=r"\d+",
    stage=r"fill|compact|relax",
    ev=r"-?[0-9.]+",
    o=r"x|y",
    set=r"friction|damping|divergence|size_check",


# The config-to-job helpers live in floedem.programme, bound to this config here.
fmt = programme.fmt
n_disks = partial(programme.n_disks, config)
preparation_config = partial(programme.preparation_config, config)
fill_parameters = partial(programme.stage_preparation, config, "fill")
compact_parameters = partial(programme.stage_preparation, config, "compact")
relax_parameters = partial(programme.stage_preparation, config, "relax")
sample_path = partial(programme.sample_path, config)
compacted_sample = partial(programme.compacted_sample, config)
flag_policy = partial(programme.flag_policy, config)
rates = partial(programme.rates, config)
run_files = partial(programme.run_files, config)
experiment_parameters = partial(programme.experiment_job, config)
sweep_runs = partial(programme.experiment_runs, config, "sweep")
divergence_runs = partial(programme.experiment_runs, config, "divergence")
set_experiments = partial(programme.set_experiments, config)
figure1_sample = partial(programme.figure1_sample, config)
figure1_run = partial(programme.figure1_run, config)


SETS = ("friction", "damping", "divergence", "size_check")
FIGURES = made_by("fig1", "yield_curve_figure")  # the programme's, from floedem.plots.figures
TABLES = ("table1", "yield_fits", "size_check", "point_vs_last", "divergence_intercepts")
CLAIMS_TABLES = ("claims", "kv2000_drift")


def final_products():
    out = [f"results/yield_curves/{s}.nc" for s in SETS]
    out += [f"results/figures/{f}.{ext}" for f in FIGURES for ext in ("png", "pdf")]
    out += [f"results/tables/{t}.csv" for t in TABLES + CLAIMS_TABLES]
    out.append("results/tables/experiment_flags.csv")
    return out


def all_experiments():
    """Every experiment file of the programme: the sets' (all sweeps and divergence runs) and
    the Figure 1 snapshot."""
    files = {f for s in SETS for f in set_experiments(s)}
    return sorted(files) + ["results/experiments/snapshot/figure1.nc"]


calibration_scan = partial(programme.calibration_scan, config)
calibration_defaults = partial(programme.calibration_defaults, config)
calibration_variants = partial(programme.calibration_variants, config)
calibration_roles = partial(programme.calibration_roles, config)
calibration_variant = partial(programme.calibration_variant, config)
calibration_defaults_values = partial(programme.calibration_defaults_values, config)
calibration_experiment = partial(programme.calibration_experiment, config)


def calibration_confirmation(wildcards):
    """The variant at the chosen stop_pressure (known once the checkpoint calibration_fit ran)."""
    with open(checkpoints.calibration_fit.get().output[0]) as f:
        return variant_name("stop_pressure", json.load(f)["chosen"])


def calibration_table_inputs(wildcards):
    return dict(variants=[f"results/calibration/variants/{v}.nc" for v in calibration_variants()],
                fit="results/calibration/fit.json",
                confirmation=f"results/calibration/variants/{calibration_confirmation(wildcards)}.nc")


FIGURE_SETS = {name: FIGURE_TABLE[name].sets for name in made_by("yield_curve_figure")}


def figure_inputs(wildcards):
    """The yield-curve files a figure reads (and, for the time series, a few experiments)."""
    inputs = curves(*FIGURE_SETS[wildcards.figure])
    if FIGURE_TABLE[wildcards.figure].series:
        seed = config["samples"]["seeds"][0]
        for kv in config["sets"]["damping"]["kv"]:
            inputs[f"series_kv{fmt(kv)}"] = run_files(
                "sweep", config["sets"]["damping"]["mu"][0], kv, n_disks(), seed)[-2]
    return inputs


def figure_caption(wildcards):
    """The report's caption of a figure (workflow/report/figure.rst), from the figure table."""
    return FIGURE_TABLE[wildcards.figure].caption


CURVE_KEY = {"friction": "mu", "damping": "kv", "divergence": "time", "size_check": "size"}


def aggregate_inputs(wildcards):
    return set_experiments(wildcards.set)


def aggregate_times(wildcards):
    return config["sets"]["divergence"]["times"] if wildcards.set == "divergence" else None


def aggregate_curve_key(wildcards):
    return CURVE_KEY[wildcards.set]


def curves(*sets):
    return {s: f"results/yield_curves/{s}.nc" for s in sets}


def claims_inputs(wildcards):
    """The yield curves of every set, the sweeps of the friction and damping sets (the
    contact network over a run, the kv = 2000 drift) and the divergence runs (their
    mechanism)."""
    d = config["sets"]["divergence"]
    inputs = curves(*SETS)
    inputs["sweeps"] = sorted(set(set_experiments("friction") + set_experiments("damping")))
    inputs["divergence_runs"] = [f for seed in config["samples"]["seeds"]
                                 for f in run_files("divergence", d["mu"], d["kv"], n_disks(), seed)]
    return inputs


def drift_runs():
    """The kv and mu of the runs whose drift over their intervals is reported (the
    divergence set's, kv = 2000)."""
    d = config["sets"]["divergence"]
    return {"kv": float(d["kv"]), "mu": float(d["mu"])}


def claims_tolerances():
    """The claims tolerances in a fixed order (a param compares by its text)."""
    return dict(sorted(config["claims"].items()))
