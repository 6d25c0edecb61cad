"""Config files as floedem reads them, and the schema's verdict on them in one line.

Snakemake reads a config file with PyYAML, which lets two things through: a key written twice
keeps its last value and drops the first block silently, and nested aliases ("billion laughs")
load in milliseconds as a shared tree that every check walking it expands past any memory.
:func:`load` re-reads a file and refuses both, each in one line naming the file and the line.
:func:`validate` checks a config against the schema (workflow/schemas/config.schema.yaml,
installed beside this module with the kernel) and names the first error's key in one line,
where jsonschema's own message dumps the schema and the config; ``sections`` checks a partial
config (the command line's ``--config``): those sections in depth, none of them required,
every other key a section's name.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence

import yaml

SCHEMA = Path(__file__).with_name("config.schema.yaml")

# Most nodes a config may have once its aliases are expanded: config/config.yaml has about
# 700; nested aliases reach billions.
MAX_NODES = 100_000

MERGE_TAG = "tag:yaml.org,2002:merge"


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses a key written twice in one mapping (merged keys,
    ``<<: *base``, may be overridden: that is what they are for)."""

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            first = {}
            for key_node, _ in node.value:
                if key_node.tag == MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=True)
                if key in first:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"the key {key!r} is written twice (first on line "
                        f"{first[key] + 1}): YAML keeps the last and drops the first",
                        key_node.start_mark)
                first[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


def load(path) -> object:
    """The YAML document of ``path`` (None for an empty file); ``ValueError`` naming the file
    and the line where it is not valid YAML, writes a key twice, names a tag of no plain
    value (``!!python/...``) or expands past :data:`MAX_NODES` nodes."""
    text = Path(path).read_text()
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        n = _expanded_size(node, {})
        if n > MAX_NODES:
            raise ValueError(f"{path}: its aliases expand to more than {MAX_NODES} values "
                             f"(nested aliases, 'billion laughs'): write the values out")
        return loader.construct_document(node)
    except yaml.YAMLError as e:
        raise ValueError(f"{path}: {_one_line(e)}") from None
    finally:
        loader.dispose()


def load_mapping(path) -> dict:
    """:func:`load`, refusing a document that is not a mapping of sections (an empty file, a
    list, a number)."""
    doc = load(path)
    if not isinstance(doc, dict):
        found = "empty" if doc is None else f"a {type(doc).__name__}, not a mapping"
        raise ValueError(f"{path} is {found}: a config is a mapping of sections "
                         f"(preparation: ..., constants: ...)")
    return doc


def check_files(paths: Sequence) -> None:
    """Every config file Snakemake read (``workflow.configfiles``) re-read by :func:`load`."""
    for path in paths:
        load_mapping(path)


def validate(config: dict, schema=SCHEMA, sections: Optional[Sequence[str]] = None) -> None:
    """``ValueError`` naming the key of the first error of ``config`` against the schema
    (one line: the key path and jsonschema's message, shortened), or of a partial config
    (``sections``); its ``detail`` holds jsonschema's full text (the schema part and the
    value), which the command line writes to its log (floedem.cli.write_log)."""
    import jsonschema

    with open(schema) as f:
        spec = yaml.safe_load(f)
    if sections is not None:
        spec = _partial(spec, sections)
    error = jsonschema.exceptions.best_match(
        jsonschema.Draft202012Validator(spec).iter_errors(config))
    if error is None:
        return
    where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path)
    message = " ".join(error.message.split())
    if len(message) > 300:
        message = message[:300] + " ..."
    refusal = ValueError(f"{where.lstrip('.')}: {message}" if where else message)
    refusal.detail = str(error)  # jsonschema's full verdict: the schema and the value (a log's)
    raise refusal


def _partial(spec: dict, sections: Sequence[str]) -> dict:
    """The schema of a partial config: ``sections`` as the full schema has them but with no
    key required; the other sections' names allowed (a full config is a partial one), their
    contents not checked; any other key refused."""
    props = {name: ({k: v for k, v in sub.items() if k != "required"} if name in sections
                    else {})
             for name, sub in spec["properties"].items()}
    return {"$schema": spec["$schema"], "definitions": spec.get("definitions", {}),
            "type": "object", "additionalProperties": False, "properties": props}


def _expanded_size(node, sizes: dict) -> int:
    """The number of nodes under ``node`` with every alias expanded (each shared node's size
    counted once, so nested aliases cost nothing to count)."""
    key = id(node)
    if key in sizes:
        if sizes[key] is None:
            raise yaml.composer.ComposerError(None, None, "an alias refers to the node that "
                                              "contains it", node.start_mark)
        return sizes[key]
    sizes[key] = None
    if isinstance(node, yaml.SequenceNode):
        n = 1 + sum(_expanded_size(child, sizes) for child in node.value)
    elif isinstance(node, yaml.MappingNode):
        n = 1 + sum(_expanded_size(k, sizes) + _expanded_size(v, sizes) for k, v in node.value)
    else:
        n = 1
    sizes[key] = min(n, MAX_NODES + 1)
    return sizes[key]


def _one_line(e: yaml.YAMLError) -> str:
    """A YAML error as one line: line and column, what was wrong (PyYAML's own text spans
    several lines, with a snippet of the file)."""
    if not isinstance(e, yaml.MarkedYAMLError):
        return " ".join(str(e).split())
    mark = e.problem_mark or e.context_mark
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
    what = "; ".join(p for p in (e.context, e.problem) if p)
    return f"not a valid config: {where}{what}"
