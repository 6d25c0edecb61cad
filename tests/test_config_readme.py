"""config/README.md explains every key of config/config.yaml and config/quick.yaml."""

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def key_paths(node, prefix=""):
    """Every key of a config as a dotted path; ``a[].b`` for key ``b`` of the rows of list ``a``."""
    if isinstance(node, dict):
        for key, value in node.items():
            path = f"{prefix}.{key}" if prefix else str(key)
            yield path
            yield from key_paths(value, path)
    elif isinstance(node, list):
        for item in node:
            yield from key_paths(item, f"{prefix}[]")


def test_key_paths_of_nested_rows():
    assert list(key_paths({"a": {"b": 1, "c": [{"d": 1}, {"d": 2, "e": 3}]}})) == [
        "a", "a.b", "a.c", "a.c[].d", "a.c[].d", "a.c[].e"]


def test_every_config_key_is_explained():
    readme = (ROOT / "config" / "README.md").read_text()
    paths = set()
    for name in ("config.yaml", "quick.yaml"):
        paths |= set(key_paths(yaml.safe_load((ROOT / "config" / name).read_text())))
    missing = sorted(p for p in paths if f"`{p}`" not in readme)
    assert missing == []
