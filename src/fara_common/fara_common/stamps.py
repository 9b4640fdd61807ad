"""How a node core judges the stamp of a new sample against the last one it took (no ROS).

The observer and the controller take states stamped t_k (integer ns). :class:`StampGate` is the
one classification both apply, with its two parameters declared once (:class:`StampConfig`):

* ``t_k == t_last``: :data:`DUPLICATE` (the lockstep plant re-publishing a state after a
  timeout; the caller re-sends or ignores);
* ``t_k < t_last``: within ``stamp_reset_s`` :data:`OLDER`, ignored (counted ``older``);
  farther back (a replayed bag, a restarted plant) :data:`RESTART`: the caller re-initialises
  on it (counted ``stamp_restarts``, WARN notice);
* ``t_k - t_last > max_stamp_jump_s``: :data:`DROPPED` (counted ``forward_stamps``, WARN): one
  bad stamp must not re-initialise the node; only :data:`STAMP_CONFIRM` consecutive samples on
  that new timeline, each within ``max_stamp_jump_s`` of the one before or the same again,
  confirm it, the last of them :data:`RESTART`. The same stamp again counts: a lockstep plant
  whose state was dropped re-sends that one state until it is answered (after one foreign
  state of stamp 0 the node's last stamp is 0 and the plant's next state is "ahead"), so
  different stamps would never come;
* otherwise :data:`NEW`.
"""

from __future__ import annotations

from dataclasses import dataclass

from fara_common.parameters import check_fields, param
from fara_common.units import NS_PER_S

STAMP_CONFIRM = 3
"""Consecutive samples that confirm a forward stamp jump (a new timeline)."""

NEW, DUPLICATE, OLDER, RESTART, DROPPED = 'new', 'duplicate', 'older', 'restart', 'dropped'


@dataclass(frozen=True)
class StampConfig:
    """The stamp rules of the observer and the controller (see module docstring)."""

    stamp_reset_s: float = param(
        0.1, 'a state this far behind the last one taken (replayed bag, restarted plant) '
        're-initialises the node (the observer its estimate, the controller its time origin); '
        'one less far back is ignored (counted)', unit='s', gt=0.0, high=3600.0,
    )
    max_stamp_jump_s: float = param(
        1.0, 'a state this far ahead of the last one is dropped (WARN, counted: one bad stamp '
        f'must not re-initialise the node); {STAMP_CONFIRM} consecutive states on the new '
        'timeline confirm it and re-initialise the node (>= 0.5 s: above any sample period)',
        unit='s', low=0.5, high=3600.0,
    )

    def __post_init__(self) -> None:
        check_fields(self)


class ForwardJump:
    """An unconfirmed forward jump of the timeline."""

    def __init__(self) -> None:
        self._ahead: tuple[int, int] | None = None
        """Last sample of the unconfirmed jump (stamp ns, consecutive count)."""

    def clear(self) -> None:
        """A sample on the current timeline arrived: forget any unconfirmed jump."""
        self._ahead = None

    def confirms(self, ns: int, jump_ns: int) -> bool:
        """Sample ``ns`` jumped forward: True once it is the :data:`STAMP_CONFIRM`-th in a row
        on the new timeline, a repeat of the last one included (then forgotten), False while
        unconfirmed (drop it)."""
        ahead = self._ahead
        count = ahead[1] + 1 if ahead and 0 <= ns - ahead[0] <= jump_ns else 1
        if count < STAMP_CONFIRM:
            self._ahead = (ns, count)
            return False
        self._ahead = None
        return True


class StampGate:
    """The classification of the module docstring, with its counters; ``what`` names the
    node's state in its notices (``observer``, ``controller``)."""

    def __init__(self, config: StampConfig, what: str) -> None:
        self.what = what
        self.configure(config)
        self.older = 0
        self.stamp_restarts = 0
        self.forward_stamps = 0
        self.notice: tuple[str, str] | None = None
        """``(level, text)`` of the last noteworthy classification; the caller takes it."""
        self._jump = ForwardJump()

    def configure(self, config: StampConfig) -> None:
        """Use ``config`` from the next sample on."""
        self.config = config
        self._back_ns = int(round(config.stamp_reset_s * NS_PER_S))
        self._jump_ns = int(round(config.max_stamp_jump_s * NS_PER_S))

    @property
    def jump_ns(self) -> int:
        """``max_stamp_jump_s`` in ns."""
        return self._jump_ns

    def reset(self) -> None:
        """Forget any unconfirmed jump (the caller re-initialised)."""
        self._jump = ForwardJump()

    def classify(self, ns: int, last: int | None) -> str:
        """The class of sample ``ns`` after the last one taken, ``last`` (None: the first)."""
        if last is None:
            return NEW
        if ns == last:
            return DUPLICATE
        if ns < last:
            if last - ns <= self._back_ns:
                self.older += 1
                return OLDER
            self.stamp_restarts += 1
            self.notice = ('warn', f'stamp went back {(last - ns) / 1e9:.3f} s (replayed bag '
                           f'or restarted plant?): {self.what} re-initialised')
            self._jump.clear()
            return RESTART
        if ns - last > self._jump_ns:
            if not self._jump.confirms(ns, self._jump_ns):
                self.forward_stamps += 1
                self.notice = ('warn', f'stamp {(ns - last) / 1e9:.3f} s ahead of the last one '
                               '(> max_stamp_jump_s): dropped')
                return DROPPED
            self.stamp_restarts += 1
            self.notice = ('warn', f'{STAMP_CONFIRM} samples on a timeline '
                           f'{(ns - last) / 1e9:.3f} s ahead (restarted plant?): {self.what} '
                           're-initialised')
            return RESTART
        self._jump.clear()
        return NEW
