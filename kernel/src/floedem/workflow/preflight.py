"""The config's check before the first job, as the Snakefile runs it: the files as floedem
reads them (keys written twice, nested aliases), the schema, then the values' meaning
(:func:`floedem.workflow.programme.check_programme`, with the memory the jobs are given; the
size target's and the limit study's sections, and a user's campaign). Each raises ValueError
with one line naming the key and the value."""

from __future__ import annotations

from typing import Sequence

from . import config_file, limit, memory, size
from .campaigns import check_campaign
from .programme import check_programme


def check(config: dict, configfiles: Sequence, schema=config_file.SCHEMA,
          resource_settings=None) -> None:
    """Refuse ``config`` (merged from ``configfiles``, in Snakemake's order) before the first
    job; ``resource_settings`` Snakemake's (``workflow.resource_settings``), where given."""
    config_file.check_files(configfiles)
    config_file.validate(config, schema)
    memory_mb = memory.job_memory_mb(resource_settings)
    check_programme(config, memory_mb)
    if "campaign" in config:  # a user's campaign (config/campaigns/<name>.yaml)
        check_campaign(config, memory_mb)
    size.check(config)
    try:
        limit.from_programme(config)
    except (KeyError, TypeError) as e:
        raise ValueError(str(e)) from None
