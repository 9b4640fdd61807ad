"""``fara run``: start the suite for one run, in one process or as OS processes, supervise it,
stop it in order and check its bag before it reports success.

* :mod:`.request` -- what a run is (:class:`RunRequest`), its checks before anything starts,
  each node's command line;
* :mod:`.graph_watch` -- another ROS system on the run's domain;
* :mod:`.gate` -- the run's half of the lockstep step-0 gate;
* :mod:`.supervise` -- the one supervision loop;
* :mod:`.in_process`, :mod:`.processes` -- the two ways to run the nodes;
* :mod:`.verify` -- the bag checks after the run.

SIGINT, SIGTERM and SIGHUP only record a stop request
(:class:`fara_common.ros.signals.StopRequest`) that the supervision loop turns into
:class:`~fara_common.ros.signals.Interrupted` between two spins; the nodes are then stopped in
order and the bag closed with its ``metadata.yaml``. A signal that comes once the loop has
stopped looking (while the nodes stop) raises Interrupted as soon as they are down, and one
during the bag check after the run ends that check (:func:`fara_common.cli.interrupts
.raise_on_signals`): a run cut short never reports success.
A run that fails or is stopped before its first step leaves nothing it created behind (the
bag directory and the parents it made, if they are still empty), and never removes anything
else.
"""

from __future__ import annotations

from collections.abc import Callable
import os
from pathlib import Path

from fara_bringup.bringup.request import (
    MAX_DURATION_S,
    RunError,
    RunOutcome,
    RunRequest,
    check_launch_request,
    check_request,
    composed_arguments,
    control_period_s,
    node_arguments,
    run_parameters,
)
from fara_bringup.bringup.supervise import Run
from fara_common.cli.interrupts import raise_on_signals
from fara_common.ros.signals import StopRequest

__all__ = ['MAX_DURATION_S', 'Run', 'RunError', 'RunOutcome', 'RunRequest',
           'check_launch_request', 'check_request', 'composed_arguments', 'control_period_s',
           'node_arguments', 'run', 'run_parameters']


def _make_parents(bag: Path) -> list[Path]:
    """Create the missing parents of ``bag``; returns those created, topmost first."""
    missing = [p for p in reversed(bag.parents) if not p.exists()]
    try:
        bag.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunError(f'cannot create the parent of {bag}: {exc.strerror}') from None
    return missing


def _remove_created(bag: Path, parents: list[Path]) -> None:
    """Undo a run that did not start: its bag directory (only the recorder's files), then each
    parent this run created if it is still empty; nothing else is touched."""
    import shutil

    if bag.is_dir() and not bag.is_symlink():
        names = {p.name for p in bag.iterdir()}
        if all(n == 'metadata.yaml' or n.endswith('.mcap') for n in names):
            shutil.rmtree(bag, ignore_errors=True)
    for parent in reversed(parents):
        try:
            parent.rmdir()  # only if empty
        except OSError:
            break


def run(req: RunRequest, processes: bool = False,
        progress: Callable[[float], None] | None = None) -> RunOutcome:
    """Carry out one run (see module docstring). SIGINT or SIGTERM during the run stop it in
    order and raise :class:`~fara_common.ros.signals.Interrupted` (the bag is closed). Raises
    RunError (one line) if the run cannot start or fails, or its bag is not one complete run of
    one system."""
    from fara_bringup.bringup.in_process import run_in_process
    from fara_bringup.bringup.processes import run_processes
    from fara_bringup.bringup.verify import verify

    os.environ.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    check_request(req)
    if req.composed and not processes:
        raise RunError('composed (the observer and controller in one process, fara_control) '
                       'is a way to run the nodes as processes: give processes too')
    if req.recorder_process and processes:
        raise RunError('recorder_process is for a run in one process: with processes the '
                       'recorder is a process already')
    assert req.bag is not None
    created = _make_parents(Path(os.path.normpath(req.bag)))  # nonexist/../a creates no nonexist
    with StopRequest() as stop:
        state = Run(req, stop, progress)
        try:
            out = (run_processes if processes else run_in_process)(state)
        except BaseException:
            if not state.started:  # failed or stopped before the first step
                _remove_created(req.bag, created)
            raise
        stop.check()  # a signal after the loop's last look at it is not lost
    with raise_on_signals():  # the bag check: a signal ends it (fara's own handler, if set)
        verify(req, out.plant, (out.sim_time_s, out.wall_time_s))
    return out
