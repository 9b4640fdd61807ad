"""Fixtures of every test: the ROS environment of this host, the one ``ros`` harness, and the
synthetic runs and bags of the analysis tests (helpers in bag_support.py)."""

from __future__ import annotations

from collections.abc import Iterator
import os
from pathlib import Path
import tempfile
import threading
import time
from typing import TYPE_CHECKING

# Before rclpy creates any participant: discovery stays on this host, logs out of $HOME.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='fara-test-log-'))

import pytest  # noqa: E402

if TYPE_CHECKING:
    from bag_support import Synthetic

_native_threads_after_first_test: list[int] = []


def _native_threads() -> int:
    """Threads of this process, Python and native (DDS) alike."""
    return len(os.listdir('/proc/self/task'))


@pytest.fixture
def ros() -> Iterator:
    """A fresh context (own domain id) and executor (:class:`ros_harness.RosHarness`); torn
    down and checked for leaks: no Python thread started by the test outlives it, and the
    native threads do not grow from one test to the next (the first test may start a few
    process-wide DDS and log threads)."""
    from ros_harness import RosHarness

    baseline = {t.ident for t in threading.enumerate()}
    harness = RosHarness()
    try:
        yield harness
    finally:
        harness.close()
    first = _native_threads_after_first_test
    deadline = time.monotonic() + 3.0
    extra: list[threading.Thread] = []
    while time.monotonic() < deadline:
        extra = [t for t in threading.enumerate() if t.ident not in baseline and t.is_alive()]
        if not extra and not (first and _native_threads() > first[0]):
            break
        time.sleep(0.01)
    assert not extra, [t.name for t in extra]
    if not first:
        first.append(_native_threads())
    assert _native_threads() <= first[0]


# --- synthetic runs and bags (analysis, CLI and recorder tests) ------------------------------
@pytest.fixture(scope='session')
def run4() -> Synthetic:
    from bag_support import synthetic

    return synthetic(4.0)


@pytest.fixture(scope='session')
def bag4(run4: Synthetic, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The 4 s synthetic run as a bag (proposed law)."""
    return run4.write(tmp_path_factory.mktemp('bags') / 'proposed')


@pytest.fixture(scope='session')
def bag4_smc(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A second controller: ten times the error (labelled smc)."""
    from bag_support import synthetic

    return synthetic(4.0, scale=10.0).write(tmp_path_factory.mktemp('bags') / 'smc', 'smc')
