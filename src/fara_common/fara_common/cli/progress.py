"""A one-line progress bar on stderr (simulated time over duration, or runs done)."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressBar:
    """``label [#######.....] 12.3/30.0 s`` redrawn in place on a terminal; on a pipe, one
    line per 10 %, so logs stay readable. ``what`` says which seconds they are (``simulated``
    in lockstep, ``wall`` in realtime)."""

    def __init__(self, label: str, total_s: float, stream: TextIO | None = None,
                 width: int = 30, unit: str = 's', what: str = 'simulated') -> None:
        self.label, self.total, self.width, self.unit = label, total_s, width, unit
        self.what = what
        self.stream = stream if stream is not None else sys.stderr
        self.tty = self.stream.isatty()
        self._last_draw = 0.0
        self._last_decile = -1

    def __call__(self, done_s: float) -> None:
        frac = min(max(done_s / self.total, 0.0), 1.0) if self.total > 0 else 1.0
        if self.tty:
            now = time.monotonic()
            if now - self._last_draw < 0.1 and frac < 1.0:
                return
            self._last_draw = now
            filled = int(round(frac * self.width))
            bar = '#' * filled + '.' * (self.width - filled)
            done = f'{done_s:6.2f}' if self.unit == 's' else f'{done_s:g}'
            self.stream.write(f'\r{self.label} [{bar}] {done}/{self.total:g} {self.unit}')
            self.stream.flush()
        else:
            decile = int(frac * 10)
            if decile > self._last_decile:
                self._last_decile = decile
                done = f'{done_s:.1f}' if self.unit == 's' else f'{done_s:g}'
                self.stream.write(f'{self.label}: {done}/{self.total:g} {self.unit}'
                                  + (f' {self.what}\n' if self.unit == 's' else '\n'))
                self.stream.flush()

    def finish(self) -> None:
        """End the line on a terminal."""
        if self.tty:
            self.stream.write('\n')
            self.stream.flush()
