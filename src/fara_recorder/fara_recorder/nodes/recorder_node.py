"""``fara_recorder``: records the suite's topics into a rosbag2 bag (MCAP storage).

    ros2 run fara_recorder fara_recorder --ros-args --params-file config/recorder.yaml \\
        -p bag_path:=runs/proposed

Every topic of docs/interfaces.md is recorded as it arrives, byte for byte (nothing is decoded),
over reliable subscriptions with a deep history, into a bag that ``ros2 bag`` and Foxglove open:
rosbag2 version 9, storage ``mcap``, with what rosbag2's own recorder writes (the ROS
distribution, each topic's type hash, the header stamp as each message's publish time).

Log time: ``log_time: receive`` (default) is the system clock when the recorder takes the
message; ``log_time: clock`` the node's clock (``/clock`` time with ``use_sim_time``); the
choice is written into ``metadata.yaml``.

Every publisher of every recorded topic is written into ``metadata.yaml`` (its node and gid,
how many publishers each topic had in all, and the messages the middleware reported lost), so
``fara analyze`` flags, and ``fara run`` fails on, a bag that holds more than one system.

For viewers it adds ``/tf``, ``/tf_static`` (the arm's links) and ``/tracking_error``, computed
from what was recorded.

Ctrl-C, SIGTERM or SIGHUP: the recorder takes what its subscriptions still hold, writes it and
closes the bag (the MCAP summary and ``metadata.yaml``). The open part of the file is written
out every ``flush_period_s``, so a recorder killed with SIGKILL loses at most that much;
``fara analyze`` reads such a bag with a warning.
"""

from __future__ import annotations

import json
import sys
import threading
from typing import Any

from rclpy.node import Node

from fara_common.contract import (
    DIAGNOSTICS,
    LOST_KEY,
    MATCHED_KEY,
    PUBLISHERS_KEY,
    RECORDER_NODE,
)
from fara_common.ros.executor import run_node
from fara_common.ros.ros_params import ParameterBinding
from fara_recorder.config import RecorderConfig, recorder_config, recorder_specs
from fara_recorder.sink import BagSink
from fara_recorder.subscriptions import Subscriptions

__all__ = ['RecorderConfig', 'RecorderNode', 'main', 'recorder_config', 'recorder_specs']


class RecorderNode(Node):
    """The recorder; ``**kwargs`` go to :class:`rclpy.node.Node` (``context=``,
    ``parameter_overrides=``, ...). Raises DomainError if the parameters are invalid or the
    bag cannot be created."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(RECORDER_NODE, **kwargs)
        self._lock = threading.Lock()
        self._closed = False
        try:
            self.config: RecorderConfig = ParameterBinding(
                self, recorder_specs(), recorder_config).config
            types = self.config.topic_types()
            self.sink = BagSink(self.config, types, RECORDER_NODE, self._log)
            try:
                self.subs = Subscriptions(self, self.config, types, self.sink.conns,
                                                   self.sink.put)
            except BaseException:
                self.sink.abort()
                raise
        except BaseException:
            Node.destroy_node(self)
            raise
        self.bag_path = self.sink.path
        self.get_logger().info(
            f'recording {len(types)} topics to {self.bag_path} (MCAP, log time: '
            f'{self.config.log_time}, history depth {self.config.queue_depth or "all"})')

    def _log(self, text: str, level: str = 'info') -> None:
        if self.context.ok():
            getattr(self.get_logger(), level)(text)
        else:  # after SIGINT/SIGTERM: /rosout is gone, the console is not
            print(f'[{level.upper()}] [{RECORDER_NODE}]: {text}', file=sys.stderr)

    def received_counts(self) -> dict[str, int]:
        """Messages received so far per topic (queued or written)."""
        return self.subs.received_counts()

    def matched_publishers(self) -> dict[str, int]:
        """Publishers each subscription has matched now (see :class:`Subscriptions`)."""
        return self.subs.matched_publishers()

    def close(self) -> None:
        """Stop recording and finish the bag: every queued message, the MCAP summary and
        ``metadata.yaml``. Idempotent; safe after the context was shut down.

        Raises:
            DomainError: if writing the bag failed (the bag holds what was written before).
        """
        with self._lock:
            if self._closed:
                return
            self._closed = True
        subs = self.subs
        subs.closed = True
        for topic in subs.ledger.topics:
            subs.see(topic)  # the last names
        counts = self.sink.close({
            PUBLISHERS_KEY: json.dumps(subs.ledger.listing(), sort_keys=True),
            MATCHED_KEY: json.dumps(subs.ledger.totals(), sort_keys=True),
            LOST_KEY: json.dumps(subs.lost, sort_keys=True),
        })
        listing = ', '.join(f'{t} {n}' for t, n in counts.items())
        self._log(f'closed {self.bag_path}: {sum(counts.values())} messages ({listing})')

    def destroy_node(self) -> None:
        """Finish the bag (if :meth:`close` was not called) and destroy the node."""
        try:
            self.close()
        finally:
            super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point (``ros2 run fara_recorder fara_recorder``): exit status 0 (also after SIGINT
    or SIGTERM, with the bag closed), or 2 with one line on bad parameters or a failed bag."""
    run_node(RecorderNode, RECORDER_NODE, args, __doc__, recorder_specs(), drain=_taken)


def _taken(node: RecorderNode) -> int:
    """Messages taken so far, /diagnostics aside (it keeps coming while its publishers live):
    on a stop the recorder first takes what its subscriptions hold."""
    return sum(n for t, n in node.received_counts().items() if t != DIAGNOSTICS.name)


if __name__ == '__main__':
    sys.exit(main())
