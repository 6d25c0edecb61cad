# Helpers: the programme as file lists, and the parameters each job needs, all from config.
import json

from floedem.calibration import variant_name, variant_preparation
from floedem.samples import Preparation, compaction_friction, sample_name, source_keys
from floedem.workflow_support import code_hash

# Code versions as params: a job reruns when the kernel or the modules it runs change.
KERNEL = code_hash("kernel")
SAMPLES_CODE = code_hash("kernel", "io", "samples")
EXPERIMENT_CODE = code_hash("kernel", "io", "experiment", "checks", "step_check", "stress_error",
                            "analysis", "flags")
CALIBRATION_CODE = code_hash("kernel", "io", "samples", "experiment", "checks", "step_check",
                             "stress_error", "analysis", "calibration", "flags")
CALIBRATION_TABLE_CODE = code_hash("calibration", "plots_calibration", "plots", "flags")
ANALYSIS_CODE = code_hash("analysis", "plots", "experiment", "flags")
CLAIMS_CODE = code_hash("analysis", "claims", "experiment", "flags")
FLAGS_CODE = code_hash("flags", "io", "checks")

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


def fmt(value):
    """Numbers in file names: 0.5 -> '0.5', 100.0 -> '100', -0.02 -> '-0.02'."""
    return f"{float(value):g}"


def n_disks(size="normal"):
    n = config["preparation"]["n_disks"]
    return 2 * n if size == "doubled" else n


def preparation_config(**changes):
    """The preparation section with the SPEC constants it shares (mean diameter, rho, ks, P*)."""
    return {**config["preparation"], **config["constants"], **changes}


def preparation(stage, n):
    """The preparation parameters of one stage and the stages before it (which the identity
    check compares with its source; a changed parameter reruns only the stages from the first
    that uses it)."""
    prep = Preparation.from_config(preparation_config(n_disks=int(n)))
    return {k: getattr(prep, k) for k in source_keys(stage)}


def fill_parameters(wildcards):
    return preparation("fill", wildcards.n)


def compact_parameters(wildcards):
    return preparation("compact", wildcards.n)


def relax_parameters(wildcards):
    return preparation("relax", wildcards.n)


def sample_path(stage, mu, n, seed):
    """A stage's file for the sample of friction mu: the fill carries no mu, the compaction
    its own friction (compaction_friction), the relaxation the sample's mu."""
    key = dict(fill=None, relax=float(mu),
               compact=compaction_friction(Preparation.from_config(preparation_config()), float(mu)))
    return f"results/samples/{stage}/{sample_name(key[stage], int(n), int(seed))}"


def compacted_sample(wildcards):
    return sample_path("compact", wildcards.mu, wildcards.n, wildcards.seed)


def timing(kv):
    for row in config["experiments"]["timing"]:
        if float(row["kv"]) == float(kv):
            return row
    raise ValueError(f"experiments.timing has no entry for kv = {kv}")


def flag_policy():
    """What a product does with flagged experiments (floedem.flags): refuse them unless
    experiments.allow_flagged; the timing and the stability table name the fix. The timing
    rows in a fixed key order (a param compares by its text)."""
    return dict(allow=bool(config["experiments"]["allow_flagged"]),
                timing=[dict(sorted(row.items())) for row in config["experiments"]["timing"]],
                stability="results/tables/stability.csv")


def rates(kind):
    """The variable rates of a kind of run, as they appear in file names."""
    e_v = config["experiments"]["e_v"] if kind == "sweep" else config["sets"]["divergence"]["e_v"]
    return [fmt(e) for e in e_v]


def run_dir(kind, mu, kv, n, seed):
    return f"results/experiments/{kind}/mu{fmt(mu)}_kv{fmt(kv)}_N{n}_seed{seed}"


def run_files(kind, mu, kv, n, seed):
    d = run_dir(kind, mu, kv, n, seed)
    return [f"{d}/ev{ev}_{o}.nc" for ev in rates(kind) for o in config["experiments"]["orientations"]]


def experiment_parameters(mu, kv, e_v, orientation, **extra):
    """The parameters of one experiment (floedem.experiment.Experiment), timed by its kv."""
    t = timing(kv)
    return dict(mu=float(mu), kv=float(kv), e_c=float(config["experiments"]["e_c"]),
                e_v=float(e_v), orientation=orientation, duration=float(t["duration"]),
                interval=float(t["interval"]), safety_factor=float(t["safety_factor"]),
                margin=float(config["experiments"]["margin"]), ks=float(config["constants"]["ks"]),
                pstar=float(config["constants"]["pstar"]), **extra)


def experiment_runs(kind, wildcards):
    """One job runs every rate and orientation of one sample and kv (per-job overhead)."""
    size = "doubled" if int(wildcards.n) == n_disks("doubled") else "normal"
    return [experiment_parameters(wildcards.mu, wildcards.kv, ev, o, size=size)
            for ev in rates(kind) for o in config["experiments"]["orientations"]]


def sweep_runs(wildcards):
    return experiment_runs("sweep", wildcards)


def divergence_runs(wildcards):
    return experiment_runs("divergence", wildcards)


def set_experiments(set_name):
    """Every experiment file a set's yield curves are assembled from."""
    seeds = config["samples"]["seeds"]
    s = config["sets"][set_name]
    files = []
    if set_name in ("friction", "damping"):
        for mu in s["mu"]:
            for kv in s["kv"]:
                for seed in seeds:
                    files += run_files("sweep", mu, kv, n_disks(), seed)
    elif set_name == "divergence":
        for seed in seeds:
            files += run_files("sweep", s["mu"], s["kv"], n_disks(), seed)
            files += run_files("divergence", s["mu"], s["kv"], n_disks(), seed)
    else:  # size_check: the normal and the doubled cell
        for size in ("normal", "doubled"):
            for seed in seeds:
                files += run_files("sweep", s["mu"], s["kv"], n_disks(size), seed)
    return files


SETS = ("friction", "damping", "divergence", "size_check")
FIGURES = ("fig1", "fig2", "fig3", "fig4", "normality", "failing_fraction", "size_check")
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


def figure1_sample():
    f = config["figure1"]
    return sample_path("relax", f["mu"], n_disks(), f["seed"])


def figure1_run():
    f = config["figure1"]
    return experiment_parameters(f["mu"], f["kv"], f["e_v"], f["orientation"],
                                 snapshot_times=(float(f["time"]),))


def calibration_scan():
    return [variant_name("stop_pressure", v) for v in config["calibration"]["stop_pressure"]]


def calibration_defaults():
    """The variant of the defaults themselves: the config's own stop_pressure."""
    return variant_name("stop_pressure", config["preparation"]["stop_pressure"])


def calibration_sensitivity():
    return [variant_name(k, v) for k, values in config["calibration"]["sensitivity"].items()
            for v in values]


def calibration_variants():
    """Every variant the calibration runs before its fit (each once)."""
    return list(dict.fromkeys([*calibration_scan(), calibration_defaults(),
                               *calibration_sensitivity()]))


def calibration_roles():
    return dict(scan=calibration_scan(), defaults=[calibration_defaults()],
                sensitivity=calibration_sensitivity())


def calibration_variant(wildcards):
    """The preparation of one calibration variant: the defaults with one parameter changed."""
    return dict(prep=variant_preparation(preparation_config(), wildcards.variant),
                mu=float(config["calibration"]["mu"]), seeds=config["samples"]["seeds"])


def calibration_confirmation(wildcards):
    """The variant at the chosen stop_pressure (known once the checkpoint calibration_fit ran)."""
    with open(checkpoints.calibration_fit.get().output[0]) as f:
        return variant_name("stop_pressure", json.load(f)["chosen"])


def calibration_table_inputs(wildcards):
    return dict(variants=[f"results/calibration/variants/{v}.nc" for v in calibration_variants()],
                fit="results/calibration/fit.json",
                confirmation=f"results/calibration/variants/{calibration_confirmation(wildcards)}.nc")


def calibration_defaults_values():
    """Each varied parameter's default (None: the sample's own friction), for the figure."""
    prep = Preparation.from_config(preparation_config())
    return {k: getattr(prep, k) for k in config["calibration"]["sensitivity"]}


def calibration_experiment(wildcards):
    """Pure shear at the calibration's mu and kv (run_variant runs both orientations)."""
    c = config["calibration"]
    return experiment_parameters(c["mu"], c["kv"], -float(config["experiments"]["e_c"]), "x")


FIGURE_SETS = {
    "fig2": ("friction",),
    "fig3": ("damping",),
    "fig4": ("divergence",),
    "normality": SETS,
    "failing_fraction": SETS,
    "size_check": ("size_check",),
}


def figure_inputs(wildcards):
    """The yield-curve files a figure reads (and, for the time series, a few experiments)."""
    sets = FIGURE_SETS[wildcards.figure]
    inputs = curves(*sets)
    if wildcards.figure == "failing_fraction":
        seed = config["samples"]["seeds"][0]
        for kv in config["sets"]["damping"]["kv"]:
            inputs[f"series_kv{fmt(kv)}"] = run_files(
                "sweep", config["sets"]["damping"]["mu"][0], kv, n_disks(), seed)[-2]
    return inputs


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
