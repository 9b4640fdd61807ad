"""A child process's output read in a thread, and the signs of a failed stop in it: shared by
the signal tests (test/bringup/test_run_signals.py and its neighbours) and
bench/sigterm_soak.py."""

from __future__ import annotations

import re
import threading
import time
from typing import IO

FAILURE_SIGNS = ('Traceback', 'RCLError', 'context is invalid', 'Unable to convert',
                 'KeyboardInterrupt')
"""Text in a stopped node's output that means it did not stop cleanly."""


class Output:
    """Collects a process's stream in a thread; ``wait_for(pattern)`` until a line matches."""

    def __init__(self, stream: IO[str]) -> None:
        self.lines: list[str] = []
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream: IO[str]) -> None:
        for line in stream:
            self.lines.append(line)

    def has(self, text: str) -> bool:
        """True once a line holds ``text``."""
        return any(text in line for line in list(self.lines))

    def wait_for(self, pattern: str, timeout_s: float) -> bool:
        """Wait at most ``timeout_s`` until a line matches the regular expression."""
        rx = re.compile(pattern)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if any(rx.search(line) for line in list(self.lines)):
                return True
            time.sleep(0.05)
        return False

    def text(self) -> str:
        """Everything read, once the stream has ended (or 10 s)."""
        self._thread.join(timeout=10)
        return ''.join(self.lines)
