"""The executor the fara nodes spin on, and a ``spin`` that Ctrl-C can stop.

``rclpy.experimental.EventsExecutor`` (C++ event queue) handles a message in about a tenth of
the CPU time of the default ``SingleThreadedExecutor`` (measured here: ~30 us against ~300 us
per hop), which is what lets three Python nodes keep a 1 kHz loop. ``FARA_EXECUTOR=single``
selects the default executor instead (e.g. to rule the experimental one out).

With rclpy 7.1.6 ``EventsExecutor.spin()`` ran no callback at all here and ignored SIGINT, so
:func:`spin` loops over ``spin_once`` instead: the main thread returns to Python at least every
``poll_s``, where SIGINT raises ``KeyboardInterrupt`` as usual.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import gc
import os

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from fara_common.errors import DomainError
from fara_common.parameters import ParamSpec
from fara_common.ros.usage import exit_on_help


def make_executor(context: Context | None = None) -> Executor:
    """EventsExecutor unless ``FARA_EXECUTOR=single`` (then SingleThreadedExecutor)."""
    if os.environ.get('FARA_EXECUTOR', 'events') == 'single':
        return SingleThreadedExecutor(context=context)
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


def spin(node: Node, executor: Executor | None = None, poll_s: float = 0.1) -> None:
    """Like ``rclpy.spin(node)`` on :func:`make_executor`: until the context shuts down.

    Raises ``KeyboardInterrupt`` on SIGINT and ``ExternalShutdownException`` if the context is
    shut down from elsewhere, like ``rclpy.spin``.
    """
    executor = executor if executor is not None else make_executor(node.context)
    executor.add_node(node)
    freeze_heap()
    try:
        while node.context.ok():
            executor.spin_once(timeout_sec=poll_s)
    finally:
        executor.remove_node(node)
        executor.shutdown()


def run_node(make_node: Callable[[], Node], name: str, args: list[str] | None, doc: str | None,
             specs: Sequence[ParamSpec]) -> None:
    """The ``main()`` of a node executable, as in ros2/examples, written once.

    ``--help`` prints the node's docstring and parameters; otherwise ``rclpy.init``, build the
    node (invalid parameters end the process with the reason), :func:`spin` until Ctrl-C,
    SIGTERM or an external shutdown, then ``destroy_node()`` and ``try_shutdown()``.
    """
    exit_on_help(args, name, doc or '', specs)
    rclpy.init(args=args)
    try:
        node = make_node()
    except DomainError as exc:
        rclpy.try_shutdown()
        raise SystemExit(f'{name}: invalid parameters: {exc}') from None
    try:
        spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()

