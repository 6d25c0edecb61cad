"""The infinite-viscosity limit study (:mod:`floedem.studies.limit`) from the workflow's config:
the study itself, its jobs' files and params, and the options of the implicit benchmark
(``limit: benchmark:``); bound to the config in workflow/rules/studies.smk and benchmarks.smk."""

from __future__ import annotations

import json
import math
from typing import Mapping

from .programme import fmt, n_disks, sample_path
from ..studies.limit import LimitStudy


def programme_section(config: Mapping) -> dict:
    """What the study reads of the programme's config: ``limit`` (less its ``benchmark``
    options), ``experiments.e_c`` and ``e_v`` (the ratios), ``constants``."""
    section = {k: v for k, v in config["limit"].items() if k != "benchmark"}
    return dict(limit=section, experiments=dict(e_c=config["experiments"]["e_c"],
                                                e_v=list(config["experiments"]["e_v"])),
                constants=dict(config["constants"]))


def from_programme(config: Mapping) -> LimitStudy:
    """The study of a programme's config (or of :func:`programme_section`)."""
    c = programme_section(config)
    e_c = float(c["experiments"]["e_c"])
    if not (math.isfinite(e_c) and e_c != 0):
        raise ValueError(f"experiments.e_c must be a finite non-zero number, got {e_c!r}")
    ratios = [float(e) / e_c for e in c["experiments"]["e_v"]]
    return LimitStudy.from_config(c["limit"], ratios, e_c, c["constants"])


def study_params(config: Mapping) -> str:
    """What the study reads of the config, in a fixed key order (a param compares by its
    text)."""
    return json.dumps(programme_section(config), sort_keys=True)


def kv_name(kv) -> str:
    """kv in file names without an exponent: 1e+05 -> '100000'."""
    return f"{float(kv):.0f}" if float(kv) == int(float(kv)) else fmt(kv)


def sample(config: Mapping, study: LimitStudy, wildcards) -> str:
    return sample_path(config, "relax", study.mu, n_disks(config), wildcards.seed)


def explicit_runs(study: LimitStudy, wildcards) -> list:
    """The (kv, ratio) runs of one explicit check job."""
    kv = next(k for k, s in study.explicit_jobs()
              if kv_name(k) == wildcards.kv and s == int(wildcards.seed))
    return [list(r) for r in study.explicit_runs(kv, int(wildcards.seed))]


def files(study: LimitStudy, kind: str) -> list:
    """The run files of one kind of job: implicit, explicit or long."""
    if kind == "explicit":
        return [f"results/limit/explicit_kv{kv_name(k)}_seed{s}.nc" for k, s in study.explicit_jobs()]
    return [f"results/limit/{kind}_seed{s}.nc" for s in study.seeds]


def implicit_benchmark_args(config: Mapping) -> list:
    """The options of ``python -m floedem.bench.implicit`` from config ``limit: benchmark:``."""
    return [a for k, v in sorted(config["limit"]["benchmark"].items())
            for a in (f"--{k.replace('_', '-')}", str(v))]
