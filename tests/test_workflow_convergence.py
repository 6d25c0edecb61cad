"""The jobs of the run-time-against-error study (floedem.workflow.convergence and the scripts
of its rules): the implicit cases the config plans, and tables written whole or not at all."""

import runpy
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from floedem.data import io
from floedem.studies import convergence as cv
from floedem.studies import stability as st
from synthetic_studies import synthetic_study

SCRIPTS = Path(__file__).resolve().parents[1] / "workflow" / "scripts"


# --------------------------------------------------------------------------------------
# the study's tables: a failed write leaves the table it would have replaced
# --------------------------------------------------------------------------------------


def synthetic_stability():
    """A stability dataset with the kv of the synthetic study (stability.stability_dataset)."""
    limits = [dict(kv=kv, sf_exception=0.7, sf_exception_upper=0.8,
                   sf_exception_displacement=0.75, sf_exception_displacement_upper=0.85,
                   energy_residual_stable_max=0.01, sf_energy=0.3, sf_energy_upper=0.4,
                   dt_oscillator=1e-4, sf_two_disks=0.5, energy_reference=1.0,
                   exception_before_nonfinite=1,
                   trials=[dict(safety_factor=0.1, step=10, kinetic_energy=1.0, wall_s=0.1,
                                finite_before=1, energy_check=1, energy_residual=0.01,
                                status="completed", what="")])
              for kv in (100.0, 2000.0)]
    vp = {kv: [dict(safety_factor=2.0, status="completed", finite=1, chatter=0.1)]
          for kv in (100.0, 2000.0)}
    large = [dict(kv=100.0, N=1000, safety_factor=0.2, steps=10, wall_s=1.0,
                  particle_steps_per_s=1e7, status="completed")]
    return st.stability_dataset(limits, vp, large, {})


def failing_to_csv(monkeypatch):
    """Every DataFrame.to_csv writes a line of its table, then fails (a full disk)."""
    def to_csv(self, path, *args, **kwargs):
        Path(path).write_text("kv,ratio\n1,")
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(pd.DataFrame, "to_csv", to_csv)


class Files(list):
    """A rule's input or output as Snakemake gives it (a Namedlist): the files in order, each
    also by its name."""

    def __init__(self, **files):
        super().__init__(files.values())
        self.__dict__.update(files)


def run_script(name, **snakemake):
    runpy.run_path(str(SCRIPTS / name), init_globals={"snakemake": SimpleNamespace(**snakemake)})


@pytest.mark.parametrize("script", ["runtime_vs_error.py", "stability_table.py"])
def test_a_failed_table_write_leaves_the_old_table(tmp_path, monkeypatch, script):
    """rule runtime_vs_error and rule stability: the table is written whole or not at all (via
    a temporary file, io.write_csv_atomic): a write that fails half-way leaves the table of
    the previous run as it was, and no partial file."""
    study = synthetic_study()
    cases = []
    for k in range(study.sizes["case"]):
        run = study.isel(run=study["case_index"].values == k).drop_vars(
            [v for v in study.data_vars if v.startswith("case_")])
        run.attrs.update({name: float(study[f"case_{name}"].values[k]) for name in cv.CASE_ATTRS})
        run.attrs.update({a: study.attrs[a] for a in ("mu", "e_c", "orientation", "seed",
                                                     "neighbour_margin", "tolerance",
                                                     "perturbation_safety_factor",
                                                     "bisection_steps", "perturbations")})
        cases.append(io.write_atomic(run, tmp_path / f"case{k}.nc"))
    io.write_atomic(study, tmp_path / "study.nc")
    io.write_atomic(synthetic_stability(), tmp_path / "stability.nc")
    table = tmp_path / "tables" / "table.csv"
    table.parent.mkdir()
    jobs = {
        "runtime_vs_error.py": dict(input=cases, params=SimpleNamespace(main_n=1000),
                                    output=Files(nc=str(tmp_path / "out.nc"), table=str(table))),
        "stability_table.py": dict(input=Files(study=str(tmp_path / "study.nc"),
                                               stability=str(tmp_path / "stability.nc")),
                                   params=SimpleNamespace(defaults={100.0: 0.2, 2000.0: 0.3}),
                                   output=[str(table)]),
    }
    job = dict(jobs[script], log=[str(tmp_path / "job.log")])
    run_script(script, **job)  # the previous run's table
    old = table.read_text()
    assert len(old.splitlines()) > 2
    failing_to_csv(monkeypatch)
    with pytest.raises(OSError, match="disk full"):
        run_script(script, **job)
    assert table.read_text() == old
    # (and the previous table's digests, beside it: floedem.data.digests)
    assert sorted(p.name for p in table.parent.iterdir()) == ["table.csv", "table.digests.json"]


# --------------------------------------------------------------------------------------
# the config of the implicit cases (convergence.implicit)
# --------------------------------------------------------------------------------------


def _programme():
    import yaml

    root = Path(__file__).resolve().parents[1]
    config = yaml.safe_load((root / "config" / "config.yaml").read_text())
    schema = yaml.safe_load((root / "workflow" / "schemas" / "config.schema.yaml").read_text())
    return config, schema


def test_the_implicit_cases_of_the_config():
    import jsonschema

    from floedem.workflow import convergence as wc
    from floedem.workflow.programme import check_programme

    config, schema = _programme()
    jsonschema.validate(config, schema)
    check_programme(config)
    imp = config["convergence"]["implicit"]
    files = wc.implicit_case_files(config)
    assert len(files) == len(imp["kv"]) * len(config["convergence"]["ratios"]) * len(imp["solvers"])
    assert "results/benchmarks/convergence/implicit_kv2000_ratio-2.5_N1000_solver0.nc" in files
    w = SimpleNamespace(kv="2000", ratio="-2.5", n="1000", solver="1")
    assert wc.implicit_reference(config, w) == "results/benchmarks/convergence/kv2000_ratio-2.5_N1000.nc"
    s = wc.implicit_settings(config, w)
    assert (s["solver"]["max_sweeps"], s["solver"]["relaxation"]) == (5, 1.0)
    cv.ImplicitSettings(**s).validate()
    assert wc.case_base(config, w)["scheme"] == "explicit"  # the reference stays explicit
    # an entry {solver, safety_factors}: the tangentially implicit variant on its own grid
    k = next(k for k, e in enumerate(imp["solvers"]) if "safety_factors" in e)
    s = wc.implicit_settings(config, SimpleNamespace(kv="100", ratio="-1", n="1000", solver=str(k)))
    assert s["solver"]["tangential"] == "implicit"
    assert s["safety_factors"] == tuple(float(x) for x in imp["solvers"][k]["safety_factors"])
    assert "tangential implicit" in cv.ImplicitSettings(**s).label
    both = {**imp, "solvers": [*imp["solvers"], {"solver": imp["solvers"][k]["solver"],
                                                  "safety_factors": [1.0]}]}
    with pytest.raises(ValueError, match=r"convergence\.implicit\.solvers\[\d+\] .* repeats"):
        check_programme({**config, "convergence": {**config["convergence"], "implicit": both}})
    # an implicit kv without an explicit case to measure it against
    bad = {**config, "convergence": {**config["convergence"], "implicit": {**imp, "kv": [25, 500]}}}
    with pytest.raises(ValueError, match=r"convergence\.implicit\.kv\[1\]"):
        check_programme(bad)
    twice = {**imp, "solvers": [imp["solvers"][0], dict(imp["solvers"][0])]}
    with pytest.raises(ValueError, match=r"convergence\.implicit\.solvers\[1\]"):
        check_programme({**config, "convergence": {**config["convergence"], "implicit": twice}})
    # a misspelled key is refused by the schema
    typo = {**imp, "solver": imp["solvers"]}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({**config, "convergence": {**config["convergence"], "implicit": typo}},
                            schema)
    without = {k: v for k, v in config["convergence"].items() if k != "implicit"}
    assert wc.implicit_case_files({**config, "convergence": without}) == []
