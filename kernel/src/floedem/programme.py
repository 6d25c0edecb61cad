"""The meaning of a workflow config (the programme), checked before the first job runs: what
the schema (workflow/schemas/config.schema.yaml) checks is the types; this checks that the
numbers are finite, that every interval divides its duration, that every time asked for lies
at an interval end within its run, and that every kv a run uses has exactly one timing row.

The Snakefile calls :func:`check_programme` right after validating the schema. Each error is
one ``ValueError`` naming the key path, e.g. ``experiments.timing[1].interval``.
"""

from __future__ import annotations

import math

from .calibration import variant_name, variant_preparation
from .kernel import whole_multiple
from .samples import Preparation


def check_programme(config: dict) -> None:
    """Raise ``ValueError`` naming the first key whose value makes no sense."""
    _check_finite(config, "")
    _check_preparation(config)
    timing = _timing_rows(config["experiments"]["timing"], "experiments.timing")
    sets = config["sets"]
    for name in ("friction", "damping"):
        for k, kv in enumerate(sets[name]["kv"]):
            _row(timing, kv, f"sets.{name}.kv[{k}]", "experiments.timing")
    for key in ("sets.divergence.kv", "sets.size_check.kv", "figure1.kv", "calibration.kv"):
        section, _, leaf = key.rpartition(".")
        _row(timing, _get(config, section)[leaf], key, "experiments.timing")

    div = sets["divergence"]
    row = timing[float(div["kv"])]
    for k, t in enumerate(div["times"]):
        _check_interval_end(t, row, f"sets.divergence.times[{k}]", "sets.divergence.kv")
    fig = config["figure1"]
    row = timing[float(fig["kv"])]
    if not 0 <= fig["time"] <= row["duration"]:
        raise ValueError(f"figure1.time = {fig['time']!r} s lies beyond the run: the duration "
                         f"for figure1.kv = {fig['kv']!r} is {row['duration']!r} s")

    conv = config["convergence"]
    conv_timing = _timing_rows(conv["timing"], "convergence.timing")
    for k, kv in enumerate(conv["kv"]):
        _row(conv_timing, kv, f"convergence.kv[{k}]", "convergence.timing")


def _get(config: dict, dotted: str):
    for key in dotted.split("."):
        config = config[key]
    return config


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_finite(node, path: str) -> None:
    """Every number finite: NaN passes the schema's bounds (every comparison with NaN is
    false), and an infinite kv would need an implicit scheme."""
    if isinstance(node, dict):
        for key, value in node.items():
            _check_finite(value, f"{path}.{key}" if path else str(key))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            _check_finite(value, f"{path}[{k}]")
    elif _is_number(node) and not math.isfinite(node):
        why = ""
        if math.isinf(node) and path.rpartition(".")[2].startswith("kv"):
            why = (": the explicit scheme needs a finite kv (its time step shrinks as kv grows; "
                   "the infinite-viscosity limit needs an implicit scheme)")
        raise ValueError(f"{path} must be a finite number, got {node!r}{why}")


def _timing_rows(rows: list, path: str) -> dict:
    """kv -> row, each row's interval dividing its duration, each kv once."""
    out = {}
    for k, row in enumerate(rows):
        kv = float(row["kv"])
        if kv in out:
            raise ValueError(f"{path}[{k}].kv = {row['kv']!r} repeats the kv of an earlier row: "
                             f"one row per kv")
        if not whole_multiple(row["duration"], row["interval"]):
            raise ValueError(f"{path}[{k}].interval = {row['interval']!r} s does not divide "
                             f"{path}[{k}].duration = {row['duration']!r} s a whole number of times")
        out[kv] = row
    return out


def _row(timing: dict, kv, key: str, table: str) -> dict:
    if float(kv) not in timing:
        raise ValueError(f"{key} = {kv!r} has no row in {table} (rows for kv = "
                         f"{sorted(timing)})")
    return timing[float(kv)]


def _check_interval_end(t, row: dict, key: str, kv_key: str) -> None:
    dt = row["interval"]
    if not (whole_multiple(t, dt) and round(t / dt) <= round(row["duration"] / dt)):
        raise ValueError(f"{key} = {t!r} s is not the end of an averaging interval of the runs at "
                         f"{kv_key} = {row['kv']!r} (interval {dt!r} s, duration "
                         f"{row['duration']!r} s)")


def _check_preparation(config: dict) -> None:
    """The preparation as the workflow builds it (with the shared constants), and every
    calibration variant of it."""
    base = {**config["preparation"], **config["constants"]}
    Preparation.from_config(base)
    cal = config["calibration"]
    variants = [(f"calibration.stop_pressure[{k}]", "stop_pressure", v)
                for k, v in enumerate(cal["stop_pressure"])]
    variants += [(f"calibration.sensitivity.{key}[{k}]", key, v)
                 for key, values in cal["sensitivity"].items() for k, v in enumerate(values)]
    for path, key, value in variants:
        try:
            Preparation.from_config(variant_preparation(base, variant_name(key, value)))
        except ValueError as e:
            raise ValueError(f"{path} = {value!r}: {e}") from None
