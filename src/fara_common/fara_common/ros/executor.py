"""The executor the fara nodes spin on, and a ``spin`` that Ctrl-C can stop.

``rclpy.experimental.EventsExecutor`` (C++ event queue) handles a message in about a tenth of
the CPU time of the default ``SingleThreadedExecutor`` (measured here: ~30 us against ~300 us
per hop), which is what lets three Python nodes keep a 1 kHz loop.

With rclpy 7.1.6 ``EventsExecutor.spin()`` ran no callback at all here and ignored SIGINT, so
:func:`spin` runs the executor in slices of ``poll_s`` (:class:`SlicedSpin`): the main thread
returns to Python at least every ``poll_s``, where it looks at the stop request that
SIGINT/SIGTERM recorded (:mod:`fara_common.ros.signals`). A slice handles every event that
comes within it in one call into the executor; ``spin_once`` handles one event per call, and
the round trip through Python per event cost a lockstep step of the bare topology (ten
messages) ~20 us of its ~70 (bench/lockstep_floor.py ``--spin once`` against ``--spin for``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import gc
import sys
import time
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node

from fara_common.parameters import ParamSpec
from fara_common.ros.signals import StopRequest, die_with_parent
from fara_common.ros.usage import exit_on_help


def make_executor(context: Context | None = None) -> Executor:
    """rclpy's EventsExecutor on ``context``."""
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


def freeze_heap() -> None:
    """Move every object alive now out of the garbage collector's sight (``gc.freeze``).

    The nodes allocate a few messages per step; every so often that triggers a full
    collection, which walks every object of rclpy, NumPy and Pinocchio while holding the GIL
    (0.1 s stalls of the realtime plant were measured). Freezing the heap once the node is
    built leaves the collector only the objects made since.
    """
    gc.collect()
    gc.freeze()


class SlicedSpin:
    """Runs ``executor`` in slices of ``slice_s`` (wall s): each :meth:`spin` handles every
    event that comes within one slice in one call into the executor.

    ``spin_until_future_complete(future, timeout_sec)`` on rclpy 7.1.6's EventsExecutor returns
    at its timeout only once no event is queued: under a steady flow of messages (a lockstep
    loop) it never returns. So a steady timer on ``node`` ends each slice by completing the
    slice's future (a timeout of two slices backs it up on an idle executor).
    """

    def __init__(self, executor: Executor, node: Node, slice_s: float) -> None:
        from rclpy.clock import Clock, ClockType
        from rclpy.task import Future

        self._executor, self._slice_s, self._future_type = executor, slice_s, Future
        self._future = Future()
        self._timer = node.create_timer(slice_s, self._end_slice,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _end_slice(self) -> None:
        if not self._future.done():
            self._future.set_result(None)

    def spin(self) -> None:
        """One slice (an exception from a callback ends it early and propagates)."""
        self._future = self._future_type()
        self._executor.spin_until_future_complete(self._future, timeout_sec=2 * self._slice_s)


def spin(nodes: Node | Sequence[Node], executor: Executor | None = None, poll_s: float = 0.1,
         stop: StopRequest | None = None) -> None:
    """Like ``rclpy.spin(node)`` on :func:`make_executor`, for one node or several on one
    executor (a composed process): until the context shuts down or ``stop`` has recorded
    SIGINT/SIGTERM (checked between two slices of :class:`SlicedSpin`, every ``poll_s``).

    An exception from a callback once the context is shut down or a stop was requested is the
    shutdown itself (a publisher of a context that is gone) and ends the spin quietly; any
    other propagates, like ``rclpy.spin``.
    """
    nodes = [nodes] if isinstance(nodes, Node) else list(nodes)
    context = nodes[0].context
    executor = executor if executor is not None else make_executor(context)
    sliced = SlicedSpin(executor, nodes[0], poll_s)
    for node in nodes:
        executor.add_node(node)
    freeze_heap()
    try:
        while context.ok() and not (stop is not None and stop.requested):
            try:
                sliced.spin()
            except ExternalShutdownException:
                break
            except Exception:
                if context.ok() and not (stop is not None and stop.requested):
                    raise
                break
    finally:
        for node in nodes:
            executor.remove_node(node)
        executor.shutdown()


ACK_TIMEOUT_S = 1.0
"""How long a stopping node waits for every reader to acknowledge what it published (s)."""
ACK_POLL_S = 0.005
"""How often :func:`flush_publishers` looks whether everything is acknowledged (s)."""


def wait_acked(pub: Any, timeout_s: float) -> bool:
    """Wait at most ``timeout_s`` until every reliable reader has acknowledged what ``pub``
    sent; True if they all did. rclpy's ``wait_for_all_acked`` holds the interpreter lock
    while it waits (measured: another thread of the process ran once in a 1 s wait), which
    froze the realtime plant's loop thread for the whole wait; so the publisher is asked
    without waiting, every :data:`ACK_POLL_S`, and the lock is free in between."""
    from rclpy.duration import Duration

    now = Duration(nanoseconds=0)
    end = time.monotonic() + timeout_s
    while not pub.wait_for_all_acked(now):
        if time.monotonic() >= end:
            return False
        time.sleep(ACK_POLL_S)
    return True


def flush_publishers(nodes: Sequence[Node], timeout_s: float = ACK_TIMEOUT_S) -> None:
    """Wait (at most ``timeout_s`` in all) until every reliable reader has acknowledged what
    the publishers of ``nodes`` sent (:func:`wait_acked`): a node stopped right after its last
    message (the last state, command or reference of a run) does not take it with it, it
    reaches the recorder's queue. Nothing to do once the context is gone."""
    end = time.monotonic() + timeout_s
    for node in nodes:
        if not node.context.ok():
            return
        for pub in node.publishers:
            try:
                if not wait_acked(pub, end - time.monotonic()):
                    return
            except Exception:  # noqa: BLE001 - a publisher of a context going down
                return


def spin_until_quiet(node: Node, progress: Callable[[], int], quiet_s: float = 1.0,
                     limit_s: float = 20.0) -> None:
    """Spin ``node`` until ``progress()`` (e.g. messages taken so far) has not changed for
    ``quiet_s``, at most ``limit_s``: what is already in its subscriptions' queues is taken
    before the node goes. (0.3 s was too short with every core busy: a starved recorder
    looked quiet with 70 states still queued.)"""
    executor = make_executor(node.context)
    executor.add_node(node)
    try:
        end = time.monotonic() + limit_s
        count, since = progress(), time.monotonic()
        while node.context.ok() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
            now, n = time.monotonic(), progress()
            if n != count:
                count, since = n, now
            elif now - since >= quiet_s:
                return
    finally:
        executor.remove_node(node)
        executor.shutdown()


def run_node(make_node: Callable[[], Node], name: str, args: list[str] | None, doc: str | None,
             specs: Sequence[ParamSpec],
             drain: Callable[[Node], int] | None = None, node_name: str | None = None,
             options: Sequence[tuple[str, str]] = ()) -> None:
    """The ``main()`` of a node executable ``name``, as in ros2/examples, written once.

    ``--help`` prints the node's docstring, its ``options`` (``(option, what it does)``
    pairs) and parameters (``node_name``: the node's name where it differs from the
    executable's). Otherwise: SIGINT and SIGTERM only
    request a stop (:class:`~fara_common.ros.signals.StopRequest`; rclpy's own handlers are not
    installed, so the context is never shut down under a running callback); a child of
    ``fara run`` also stops when its parent dies (``signals.die_with_parent``);
    ``rclpy.init``, build the node, :func:`spin` until a signal or an external shutdown, then
    ``stop_loop()`` of a node that has one (:func:`stop_loops`), what was published flushed to
    its readers (:func:`flush_publishers`), ``destroy_node()`` and ``try_shutdown()`` on this
    thread, in that order. Exit status 0 after
    a signal; a start-up error (bad parameter, parameters file) or an error while closing
    (e.g. the recorder's bag) ends the process with one line on stderr and status 2.

    ``drain(node)`` (the recorder: messages taken so far) makes the node, once asked to stop,
    first take what its subscriptions already hold (:func:`spin_until_quiet`): a recorder a
    little behind a fast lockstep loop still records its last states.
    """
    exit_on_help(args, name, doc or '', specs, node_name or name, options)
    run_nodes([make_node], name, args, drain)


def stop_loops(nodes: Sequence[Node]) -> None:
    """Stop what publishes on its own (a node's ``stop_loop()``: the realtime plant's loop),
    so that what is flushed next is the last of it."""
    for node in nodes:
        stop = getattr(node, 'stop_loop', None)
        if callable(stop):
            stop()


def run_nodes(makers: Sequence[Callable[[], Node]], name: str, args: list[str] | None,
              drain: Callable[[Node], int] | None = None) -> None:
    """:func:`run_node` after ``--help``, for one node or several (one per maker, built in
    order) in one context on one executor: a composed executable, whose nodes get the same
    command line, each taking the parameters it declares; they are destroyed in reverse
    order. ``drain`` applies to the first node. SIGUSR1 prints every thread's stack to stderr
    (``faulthandler``) and the node goes on: what a test or a user looks at when a node does
    not stop."""
    import faulthandler
    import signal

    from rclpy.signals import SignalHandlerOptions

    from fara_common.errors import FaraError
    from fara_common.ros.startup import check_ros_args, describe_startup_error

    faulthandler.register(signal.SIGUSR1, all_threads=True)
    with StopRequest() as stop:
        if not die_with_parent():
            return
        try:
            check_ros_args(sys.argv if args is None else args)
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:
            line = describe_startup_error(exc)
            if line is None:
                raise
            print(f'{name}: error: {line}', file=sys.stderr)
            raise SystemExit(2) from None
        nodes: list[Node] = []
        try:
            for make in makers:
                nodes.append(make())
        except Exception as exc:
            for node in reversed(nodes):
                node.destroy_node()
            rclpy.try_shutdown()
            line = describe_startup_error(exc)
            if line is None:
                raise
            print(f'{name}: error: {line}', file=sys.stderr)
            raise SystemExit(2) from None
        status = 0
        try:
            spin(nodes, stop=stop)
            if drain is not None and nodes[0].context.ok():
                spin_until_quiet(nodes[0], lambda: drain(nodes[0]))
        finally:
            stop_loops(nodes)
            flush_publishers(nodes)
            for node in reversed(nodes):
                try:
                    node.destroy_node()
                except FaraError as exc:
                    print(f'{name}: error: {exc}', file=sys.stderr)
                    status = 2
            rclpy.try_shutdown()
    if status:
        raise SystemExit(status)
