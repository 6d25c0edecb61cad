"""The programme's products as file lists and the inputs and params of the rules that make
them, from the workflow's config: what ``workflow/rules/common.smk`` binds to the config with
``functools.partial`` (a function taking ``wildcards`` is an input or params function)."""

from __future__ import annotations

import json

from .campaigns import ROLE_KEYS, ROLES, programme_sets, role_curves
from .figures import FIGURES, made_by
from .programme import calibration_variants, fmt, n_disks, ordered, run_files, set_experiments
from ..studies.calibration import variant_name

# the programme's sets, each named by its role (floedem.workflow.campaigns.programme_sets)
SETS = ROLES
PROGRAMME_FIGURES = made_by("fig1", "yield_curve_figure")
TABLES = ("table1", "yield_fits", "size_check", "point_vs_last", "divergence_intercepts")
CLAIMS_TABLES = ("claims", "kv2000_drift", "table1_vs_paper")
# the yield-curve figures and the sets each reads
FIGURE_SETS = {name: FIGURES[name].sets for name in made_by("yield_curve_figure")}
# the coordinate along which a set's curves differ: its role's
CURVE_KEY = ROLE_KEYS


def final_products() -> list:
    """Everything ``rule all`` makes: the yield curves, figures and tables."""
    out = [f"results/yield_curves/{s}.nc" for s in SETS]
    out += [f"results/figures/{f}.{ext}" for f in PROGRAMME_FIGURES for ext in ("png", "pdf")]
    out += [f"results/tables/{t}.csv" for t in TABLES + CLAIMS_TABLES]
    out.append("results/tables/experiment_flags.csv")
    return out


def all_experiments(config: dict) -> list:
    """Every experiment file of the programme: the sets' (all sweeps and divergence runs) and
    the Figure 1 snapshot."""
    files = {f for s in SETS for f in set_experiments(config, s)}
    return sorted(files) + ["results/experiments/snapshot/figure1.nc"]


def curves(*sets: str) -> dict:
    """set -> its yield-curve file."""
    return {s: f"results/yield_curves/{s}.nc" for s in sets}


def figure_inputs(config: dict, wildcards) -> dict:
    """The yield-curve files a figure reads (and, for the time series, a few experiments)."""
    inputs = curves(*FIGURE_SETS[wildcards.figure])
    if FIGURES[wildcards.figure].series:
        seed = config["samples"]["seeds"][0]
        damping = config["sets"]["damping"]
        for kv in damping["kv"]:
            inputs[f"series_kv{fmt(kv)}"] = run_files(
                config, "sweep", damping["mu"][0], kv, n_disks(config), seed)[-2]
    return inputs


def figure_caption(wildcards) -> str:
    """The report's caption of a figure (workflow/report/figure.rst), from the figure table."""
    return FIGURES[wildcards.figure].caption


def aggregate_inputs(config: dict, wildcards) -> list:
    return set_experiments(config, wildcards.set)


def aggregate_times(config: dict, wildcards):
    """The read-out times of the divergence set (None for the equilibrium sets)."""
    return config["sets"]["divergence"]["times"] if wildcards.set == "divergence" else None


def aggregate_curve_key(wildcards) -> str:
    return CURVE_KEY[wildcards.set]


def claims_inputs(config: dict, wildcards) -> dict:
    """The yield curves of every set, the sweeps of the friction and damping sets (the
    contact network over a run, the kv = 2000 drift) and the divergence runs (their
    mechanism)."""
    d = config["sets"]["divergence"]
    inputs = role_curves(programme_sets(config), lambda name: curves(name)[name])
    inputs["sweeps"] = sorted(set(set_experiments(config, "friction")
                                  + set_experiments(config, "damping")))
    inputs["divergence_runs"] = [f for seed in config["samples"]["seeds"]
                                 for f in run_files(config, "divergence", d["mu"], d["kv"],
                                                    n_disks(config), seed)]
    return inputs


def strong_config(config: dict) -> dict:
    """The config of ``snakemake -j2 strong``: the programme at the samples ``strong.seeds``
    (the seeds it shares with ``samples.seeds`` are the same files)."""
    return {**config, "samples": {**config["samples"], "seeds": list(config["strong"]["seeds"])}}


def strong_dir(config: dict) -> str:
    """Where the strong target's own products lie: ``results/samples_<n>``."""
    return f"results/samples_{len(config['strong']['seeds'])}"


def strong_products(config: dict) -> list:
    """What ``snakemake -j2 strong`` makes: the claims at ``strong.seeds``,
    ``results/tables/claims_<n>_samples.csv``."""
    return [f"results/tables/claims_{len(config['strong']['seeds'])}_samples.csv"]


def strong_curves(config: dict) -> dict:
    """set -> the yield-curve file of the strong target's sets (``strong.sets``)."""
    return {s: f"{strong_dir(config)}/yield_curves/{s}.nc" for s in config["strong"]["sets"]}


def strong_set_inputs(config: dict, wildcards) -> list:
    return set_experiments(strong_config(config), wildcards.set)


def strong_claims_inputs(config: dict, wildcards) -> dict:
    """:func:`claims_inputs` at ``strong.seeds``, the curves those of ``strong.sets`` (a set
    not among them is left out, and its claims are not resolved)."""
    inputs = claims_inputs(strong_config(config), wildcards)
    for s in SETS:
        inputs.pop(s)
    return {**strong_curves(config), **inputs}


def drift_runs(config: dict) -> dict:
    """The kv and mu of the runs whose drift over their intervals is reported (the
    divergence set's, kv = 2000)."""
    d = config["sets"]["divergence"]
    return {"kv": float(d["kv"]), "mu": float(d["mu"])}


def claims_tolerances(config: dict) -> dict:
    """The claims tolerances in a fixed order, the keys of nested rows too
    (:func:`.programme.ordered`)."""
    return ordered(config["claims"])


def calibration_confirmation(checkpoints, wildcards) -> str:
    """The variant at the chosen stop_pressure, known once the checkpoint calibration_fit ran
    (``checkpoints``: the workflow's)."""
    with open(checkpoints.calibration_fit.get().output[0]) as f:
        return variant_name("stop_pressure", json.load(f)["chosen"])


def calibration_table_inputs(config: dict, checkpoints, wildcards) -> dict:
    variants = calibration_variants(config)
    return dict(variants=[f"results/calibration/variants/{v}.nc" for v in variants],
                fit="results/calibration/fit.json",
                confirmation="results/calibration/variants/"
                             f"{calibration_confirmation(checkpoints, wildcards)}.nc")
