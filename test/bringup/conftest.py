"""Fixtures of the bag, analysis and recorder tests (helpers in bag_support.py)."""

from __future__ import annotations

from collections.abc import Iterator
import os
from pathlib import Path
import tempfile
import threading
import time

# Before rclpy creates any participant: discovery stays on this host, logs out of $HOME.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='fara-bringup-test-log-'))

from bag_support import Ros, Synthetic, synthetic  # noqa: E402
import pytest  # noqa: E402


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


@pytest.fixture
def ros() -> Iterator[Ros]:
    """A fresh context and executor; torn down and checked for leaked threads."""
    baseline = {t.ident for t in threading.enumerate()}
    harness = Ros()
    try:
        yield harness
    finally:
        harness.close()
    deadline = time.monotonic() + 3.0
    extra: list[threading.Thread] = []
    while time.monotonic() < deadline:
        extra = [t for t in threading.enumerate() if t.ident not in baseline and t.is_alive()]
        if not extra:
            break
        time.sleep(0.02)
    assert not extra, [t.name for t in extra]
