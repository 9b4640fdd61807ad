"""Fixtures of the bag, analysis and recorder tests (helpers in bag_support.py)."""

from __future__ import annotations

from pathlib import Path

from bag_support import Synthetic, synthetic
import pytest


@pytest.fixture(scope='session')
def run4() -> Synthetic:
    return synthetic(4.0)


@pytest.fixture(scope='session')
def bag4(run4: Synthetic, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 4 s synthetic run as a bag (proposed law)."""
    return run4.write(tmp_path_factory.mktemp('bags') / 'proposed')


@pytest.fixture(scope='session')
def bag4_smc(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A second controller: ten times the error (labelled smc)."""
    return synthetic(4.0, scale=10.0).write(tmp_path_factory.mktemp('bags') / 'smc', 'smc')
