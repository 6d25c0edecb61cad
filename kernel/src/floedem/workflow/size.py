"""The jobs of the size-convergence study (``size_convergence:``, ``snakemake -j2 size``,
floedem.studies.size): the experiments of one (mu, kv) at a few strain-rate ratios, on the
samples of every N, prepared at the programme's stop criterion (the sample rules take any N);
used by workflow/rules/size.smk, each function taking ``wildcards`` bound to the config with
functools.partial. Built on the programme's helpers (:mod:`floedem.workflow.programme`)."""

from __future__ import annotations

from .programme import configured_row, distinct_names, experiment_job, fmt, run_dir


def section(config: dict) -> dict:
    return config["size_convergence"]


def rates(config: dict) -> list:
    """The variable strain rates of the study's points (its ratios times e_c), as they appear
    in file names."""
    e_c = float(config["experiments"]["e_c"])
    return [fmt(float(r) * e_c) for r in section(config)["ratios"]]


def run_files(config: dict, n, seed) -> list:
    """The experiment files of one sample: every rate and orientation."""
    s = section(config)
    d = run_dir("size", s["mu"], s["kv"], int(n), int(seed))
    return [f"{d}/ev{ev}_{o}.nc" for ev in rates(config)
            for o in config["experiments"]["orientations"]]


def experiment_files(config: dict) -> list:
    """Every experiment file of the study, by N, then seed."""
    s = section(config)
    return [f for n in s["n_disks"] for seed in s["seeds"] for f in run_files(config, n, seed)]


def check(config: dict) -> None:
    """The section's meaning, before the first job (the schema checks its form): its kv has a
    timing row, and its ratios give distinct file names. Raises ValueError naming the key."""
    s = section(config)
    timing = {float(r["kv"]): r for r in config["experiments"]["timing"]}
    configured_row(timing, s["kv"], "size_convergence.kv", "experiments.timing")
    e_c = float(config["experiments"]["e_c"])
    distinct_names("size_convergence.ratios", s["ratios"], lambda r: fmt(float(r) * e_c))


def runs(config: dict, wildcards) -> list:
    """One job runs every rate and orientation of one sample (the programme's experiment at
    the study's kv: its timing row)."""
    return [experiment_job(config, wildcards.mu, wildcards.kv, ev, o)
            for ev in rates(config) for o in config["experiments"]["orientations"]]


def settings(config: dict) -> dict:
    """floedem.studies.size.write_size_tables' tolerance and confidence."""
    s = section(config)
    return dict(tolerance=float(s["tolerance"]), confidence=float(s["confidence"]))
