"""Shared fixtures: small prepared samples, made once per test session."""

import pytest

from floedem.runs import samples


SMALL = dict(n_disks=100)


@pytest.fixture(scope="session")
def small_prep():
    return samples.Preparation(**SMALL)


@pytest.fixture(scope="session")
def small_stages(small_prep):
    """fill, compact and relax stages (floedem.data.io.Sample) of one small sample (mu = 0.5,
    seed 1)."""
    fill = samples.prepare_stage("fill", small_prep, 0.5, 1)
    compact = samples.prepare_stage("compact", small_prep, 0.5, 1, fill)
    relax = samples.prepare_stage("relax", small_prep, 0.5, 1, compact)
    return dict(fill=fill, compact=compact, relax=relax)
