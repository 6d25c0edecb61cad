"""Config files as floedem re-reads them (floedem.workflow.config_file): a key written twice
and nested aliases are refused in one line naming the file and the line, merged keys and
plain aliases pass; the schema's verdict is one line, and a partial config (the command
line's --config) is checked in its preparation and constants sections."""

import time

import pytest
import yaml

from workflow_runs import ROOT

LAUGHS = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{c}: &{c} [{', '.join([f'*{p}'] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))


def _load(tmp_path, text):
    from floedem.workflow import config_file

    path = tmp_path / "c.yaml"
    path.write_text(text)
    return config_file.load_mapping(path)


@pytest.mark.parametrize("text, line, words", [
    ("experiments: {e_c: 0.01}\nsets: {}\nexperiments: {e_c: 0.02}\n", 3, "'experiments' is written twice"),
    ("preparation:\n  kn: 1\n  kn: 2\n", 3, "'kn' is written twice"),
    ("x: &x [1, 2]\ny: [*x, &x [3]]\n", None, "anchor"),
])
def test_a_key_written_twice_is_refused_in_one_line(tmp_path, text, line, words):
    with pytest.raises(ValueError) as e:
        _load(tmp_path, text)
    msg = str(e.value)
    assert "c.yaml" in msg and words in msg and "\n" not in msg, msg
    if line:
        assert f"line {line}" in msg


def test_merged_keys_and_plain_aliases_pass(tmp_path):
    doc = _load(tmp_path, "base: &b {kv: 100, duration: 0.1}\nrow: {<<: *b, kv: 25}\nsame: *b\n")
    assert doc["row"] == {"kv": 25, "duration": 0.1} and doc["same"] == doc["base"]


def test_nested_aliases_are_refused_at_once(tmp_path):
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="aliases expand") as e:
        _load(tmp_path, LAUGHS)
    assert time.monotonic() - t0 < 2 and "\n" not in str(e.value)


@pytest.mark.parametrize("text, words", [("", "empty"), ("- 1\n- 2\n", "a list"),
                                         ("a: [1,\n", "line 2"), ("0.5\n", "a float"),
                                         ("a: !!python/name:os.system\n", "python/name")])
def test_what_is_no_mapping_of_sections_is_one_line(tmp_path, text, words):
    with pytest.raises(ValueError) as e:
        _load(tmp_path, text)
    assert words in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("base", ["config/config.yaml", "config/quick.yaml"])
def test_the_shipped_configs_read_the_same(base):
    from floedem.workflow import config_file

    assert config_file.load(ROOT / base) == yaml.safe_load((ROOT / base).read_text())


def test_a_schema_error_is_one_short_line_naming_the_key():
    from floedem.workflow import config_file

    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    config["experiments"]["timing"][1]["kv"] = -1
    with pytest.raises(ValueError) as e:
        config_file.validate(config, ROOT / "workflow/schemas/config.schema.yaml")
    msg = str(e.value)
    assert msg.startswith("experiments.timing[1].kv: -1") and "\n" not in msg and len(msg) < 400
    del config["limit"]
    config["experiments"]["timing"][1]["kv"] = 100
    with pytest.raises(ValueError, match="'limit' is a required property"):
        config_file.validate(config, ROOT / "workflow/schemas/config.schema.yaml")


@pytest.mark.parametrize("doc, words", [
    ({"preparaton": {"n_disks": 20}}, "'preparaton' was unexpected"),
    ({"preparation": {"n_disk": 20}}, "'n_disk' was unexpected"),
    ({"preparation": {"kn": 0}}, "preparation.kn"),
    ({"constants": {"rho": "heavy"}}, "constants.rho"),
])
def test_a_partial_config_is_checked_in_its_sections(doc, words):
    from floedem.workflow import config_file

    with pytest.raises(ValueError, match=words):
        config_file.validate(doc, sections=("preparation", "constants"))


def test_a_partial_config_needs_no_key_and_a_full_one_passes():
    from floedem.workflow import config_file

    config_file.validate({"preparation": {"kn": 1e5}}, sections=("preparation", "constants"))
    config_file.validate(yaml.safe_load((ROOT / "config/config.yaml").read_text()),
                         sections=("preparation", "constants"))
