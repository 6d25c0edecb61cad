"""The number of samples as a setting: config/ten_samples.yaml runs the programme at ten
samples (valid, and every set's runs at ten seeds), and the strong target's config, curves and
claims inputs (floedem.workflow.products): its seeds, its own yield curves, the programme's
runs; the claims settings' keys (confidence, stress floor) in the schema."""

import pytest
import yaml

from floedem.workflow import products, programme
from workflow_runs import ROOT, merged_config

SCHEMA = ROOT / "workflow/schemas/config.schema.yaml"


def validate(config: dict) -> None:
    from snakemake.utils import validate as snakemake_validate

    snakemake_validate(config, str(SCHEMA))


def test_ten_samples_overlay_is_the_programme_at_ten_seeds():
    config = merged_config(yaml.safe_load((ROOT / "config/ten_samples.yaml").read_text()))
    validate(config)
    programme.check_programme(config)
    seeds = {int(f.split("_seed")[1].split("/")[0])
             for f in programme.set_experiments(config, "friction")}
    assert seeds == set(range(1, 11))


def test_strong_target_inputs():
    config = merged_config({})
    strong = products.strong_config(config)
    assert strong["samples"]["seeds"] == list(range(1, 11))
    assert config["samples"]["seeds"] == [1, 2, 3]          # the programme's own is untouched
    assert products.strong_products(config) == ["results/tables/claims_10_samples.csv"]
    inputs = products.strong_claims_inputs(config, None)
    assert {k: v for k, v in inputs.items() if k in products.SETS} == {
        s: f"results/samples_10/yield_curves/{s}.nc" for s in ("friction", "damping", "divergence")}
    # the runs are the programme's paths, seeds 1-10
    assert set(products.claims_inputs(config, None)["sweeps"]) < set(inputs["sweeps"])
    assert len(inputs["divergence_runs"]) == 10 * len(config["sets"]["divergence"]["e_v"]) * 2


@pytest.mark.parametrize("edit, word", [
    ({"claims": {"confidence": 1.0}}, "confidence"),
    ({"claims": {"stress_floor": 0}}, "stress_floor"),
    ({"strong": {"sets": ["frictoin"]}}, "frictoin"),
    ({"strong": {"seeds": [1]}}, "seeds"),
])
def test_the_schema_checks_the_new_keys(edit, word):
    from snakemake.exceptions import WorkflowError

    with pytest.raises(WorkflowError, match=word):
        validate(merged_config(edit))
