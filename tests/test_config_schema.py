"""The config schema (workflow/schemas/config.schema.yaml): the shipped configs are valid, a
misspelled key is an error naming it at every level, and Snakemake refuses a misspelled
section."""

import pytest
import yaml

from workflow_runs import ROOT, dry_run, merged_config

SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"


def validate(config: dict) -> None:
    from snakemake.utils import validate as snakemake_validate

    snakemake_validate(config, str(SCHEMA))


@pytest.mark.parametrize("base", ["config/config.yaml", "config/quick.yaml"])
def test_the_shipped_configs_are_valid(base):
    config = merged_config(yaml.safe_load((ROOT / base).read_text()))
    validate(config)


MISSPELLED = {
    "experiment": {"experiment": {"e_c": 0.01}},
    "sample": {"sample": {"seeds": [7]}},
    "nested": {"experiments": {"timings": []}},
    "sensitivity": {"calibration": {"sensitivity": {"kn_": [1.0]}}},
    "timing row": {"experiments": {"timing": [{"kv": 100, "duration": 0.1, "interval": 0.02,
                                               "safety_factor": 0.2, "safety": 0.1}]}},
}


@pytest.mark.parametrize("case", MISSPELLED)
def test_a_misspelled_key_fails_validation_naming_it(case):
    override = MISSPELLED[case]
    from snakemake.exceptions import WorkflowError

    key = {"experiment": "experiment", "sample": "sample", "nested": "timings",
           "sensitivity": "kn_", "timing row": "safety"}[case]
    with pytest.raises(WorkflowError, match=f"'{key}'"):
        validate(merged_config(override))


def _object_schemas(node, where="config"):
    if isinstance(node, dict):
        if node.get("type") == "object" or "properties" in node:
            yield where, node
        for k, v in node.items():
            yield from _object_schemas(v, f"{where}.{k}")
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _object_schemas(v, f"{where}[{k}]")


def test_every_object_in_the_schema_refuses_unknown_keys():
    schema = yaml.safe_load(SCHEMA.read_text())
    open_objects = [where for where, node in _object_schemas(schema)
                    if node.get("additionalProperties") is not False
                    and "propertyNames" not in node]
    assert open_objects == []


def test_the_sensitivity_keys_are_the_preparation_parameters():
    import dataclasses

    from floedem.runs.samples import Preparation

    schema = yaml.safe_load(SCHEMA.read_text())
    names = schema["properties"]["calibration"]["properties"]["sensitivity"]["propertyNames"]
    assert names["enum"] == [f.name for f in dataclasses.fields(Preparation)]


def test_a_misspelled_section_is_refused_before_the_first_job(tmp_path):
    from workflow_runs import QUICK, config_error, copy_workflow

    copy_workflow(tmp_path)
    (tmp_path / "bad.yaml").write_text("experiment:\n  e_c: 0.01\n")
    assert "'experiment'" in config_error(tmp_path, *QUICK, "bad.yaml")
