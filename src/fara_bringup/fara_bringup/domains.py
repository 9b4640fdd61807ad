"""ROS domain ids that no other fara run (or test) on this host holds at the same time.

A run that must not meet another system takes a :class:`DomainLease`: an exclusive
``flock`` on ``<lock dir>/fara-domains/<id>.lock`` for one of the domain ids whose DDS ports
are valid on Linux (0-101 and 215-232, ROS 2's domain-id guidance; 0 is left to users). The
kernel drops the lock when the holder exits, however it exits, so a crashed run frees its id;
two live runs can never hold the same one. This is the idea of ros2's ``domain_coordinator``
(one host-wide token per id, released by the OS), with files instead of ports so that a test
can point it at its own directory (``FARA_DOMAIN_LOCK_DIR``).

It coordinates fara runs and fara tests with each other, not with foreign ROS systems; those
are detected at run time instead (a second publisher on a fara topic, see bringup).
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
import tempfile

from fara_bringup.errors import BringupError

USABLE_DOMAIN_IDS: tuple[int, ...] = tuple(range(1, 102)) + tuple(range(215, 233))
"""Domain ids handed out: 1-101 and 215-232 (0 is the default every ROS user shares)."""


def lock_dir() -> Path:
    """Where the lock files live: ``$FARA_DOMAIN_LOCK_DIR`` or the system temp dir."""
    base = os.environ.get('FARA_DOMAIN_LOCK_DIR') or tempfile.gettempdir()
    path = Path(base) / 'fara-domains'
    path.mkdir(parents=True, exist_ok=True)
    return path


class DomainLease:
    """An exclusively held domain id; :meth:`release` (or process exit) gives it back."""

    def __init__(self, domain_id: int, fd: int) -> None:
        self.domain_id = domain_id
        self._fd: int | None = fd

    def release(self) -> None:
        """Give the id back (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def __repr__(self) -> str:
        return f'DomainLease({self.domain_id})'


def try_lease(domain_id: int) -> DomainLease | None:
    """Take ``domain_id`` if no one holds it, else None."""
    path = lock_dir() / f'{domain_id}.lock'
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return DomainLease(domain_id, fd)


def lease_domain() -> DomainLease:
    """A free domain id, held until released; the search starts at a pid-dependent id so that
    concurrent callers rarely contend for the same lock.

    Raises:
        BringupError: if every usable id is held.
    """
    ids = USABLE_DOMAIN_IDS
    start = (os.getpid() * 7) % len(ids)
    for i in range(len(ids)):
        lease = try_lease(ids[(start + i) % len(ids)])
        if lease is not None:
            return lease
    raise BringupError(f'no free ROS domain id: all {len(ids)} are held by other fara runs')
