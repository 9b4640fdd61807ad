"""The machine's floor for a 1 kHz loop: bench/floor.c compiled with gcc at bench time, run
beside the suite in the same run (not a test).

:func:`build` compiles ``floor.c`` into a temporary directory (``gcc -O2``). :class:`Floor`
starts it; :meth:`Floor.stop` ends it (SIGINT) and returns every wake-up time (monotonic ns,
the clock the probe of bench/rt_probe.py uses), so that the floor and the suite are judged
over the same window with the same statistics (:func:`periods_ms`).
"""

from __future__ import annotations

from pathlib import Path
import shutil
import signal
import subprocess

import numpy as np

SOURCE = Path(__file__).with_name('floor.c')


def build(out_dir: Path) -> Path:
    """Compile floor.c into ``out_dir``; returns the executable. Needs gcc (or cc)."""
    cc = shutil.which('gcc') or shutil.which('cc')
    if cc is None:
        raise SystemExit('ros_bench: the floor needs a C compiler (gcc) on PATH')
    exe = out_dir / 'floor'
    subprocess.run([cc, '-O2', '-Wall', '-o', str(exe), str(SOURCE)], check=True)
    return exe


def periods_ms(times_ns: np.ndarray, t0_ns: int, t1_ns: int) -> np.ndarray:
    """Intervals (ms) between successive times that lie in ``[t0_ns, t1_ns]``."""
    t = np.sort(times_ns[(times_ns >= t0_ns) & (times_ns <= t1_ns)])
    return np.diff(t) / 1e6


class Floor:
    """floor.c sleeping to absolute 1 ms deadlines (started at construction); ``priority > 0``:
    in the SCHED_FIFO class at that priority."""

    def __init__(self, exe: Path, trace: Path, max_duration_s: float = 3600.0,
                 period_ns: int = 1_000_000, priority: int = 0) -> None:
        self.trace = trace
        self._proc = subprocess.Popen(
            [str(exe), repr(float(max_duration_s)), str(period_ns), str(trace), str(priority)],
            stdout=subprocess.PIPE, text=True)

    def stop(self, timeout_s: float = 30.0) -> np.ndarray:
        """End it; every wake-up time (int64 monotonic ns)."""
        if self._proc.poll() is None:
            self._proc.send_signal(signal.SIGINT)
        self._proc.communicate(timeout=timeout_s)
        if self._proc.returncode != 0:
            raise SystemExit(f'ros_bench: floor exited with status {self._proc.returncode}')
        return np.fromfile(self.trace, dtype=np.int64)

    def kill(self) -> None:
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait()
