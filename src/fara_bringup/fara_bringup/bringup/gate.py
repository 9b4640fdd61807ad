"""``fara run``'s half of the lockstep step-0 gate (the plant's half:
:mod:`fara_sim.lockstep`).

The lockstep plant publishes step 0 only once a node named
:data:`~fara_common.contract.GATE_NODE` subscribes /joint_states (its ``gate_node``), among
``min_subscribers`` matched readers. The run opens that subscription only once every topic it
records is connected, each link checked by node identity, never by a count that an outside
viewer could fill:

* in one process (:func:`not_connected_in_process`): the recorder's subscriptions have matched
  every publisher of this process (the recorder itself holds /joint_states back until its
  other subscriptions had their publishers for a while: ``joint_states_last``), and every
  subscription of the run's nodes has matched every publisher of its topic among them; with
  the recorder as a process of its own, the graph shows it on every topic by name and each
  publisher of this process has matched every reader the graph shows;
* as processes or launched (:func:`not_connected_in_graph`): the graph shows, for every topic,
  its publisher and every subscriber of this run by full node name in the run's namespace
  (``/fara_recorder``: a ``/mine/fara_recorder`` is not this run's, unless the run is
  launched in ``/mine``).

:func:`open_gate` makes the gate node; in one process it is dropped once the plant has stepped
(a callback per state otherwise).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable
from typing import Any

from fara_bringup.bringup.request import (
    RunRequest,
    controller_nodes,
    gate_readers,
    published_topics,
)
from fara_common import contract
from fara_common.ros.graph import endpoint_node
from fara_common.ros.qos import ready_publisher


def unmatched(nodes: Iterable[Any], topics: set[str]) -> list[str]:
    """``node: topic`` for every subscription of ``nodes`` to one of ``topics`` that has not
    yet matched every publisher of that topic among ``nodes``."""
    nodes = list(nodes)
    publishers = Counter(p.topic_name for n in nodes for p in n.publishers)
    return [f'{n.get_name()}: {s.topic_name}' for n in nodes for s in n.subscriptions
            if s.topic_name in topics and s.get_publisher_count() < publishers[s.topic_name]]


def unready(node: Any, nodes: Iterable[Any], topics: set[str]) -> list[str]:
    """``topic`` for every publisher of ``nodes`` on one of ``topics`` that has not matched
    every reader the graph of ``node`` shows there (a recorder process's, a viewer's)."""
    return [p.topic_name for n in nodes for p in n.publishers
            if p.topic_name in topics and not ready_publisher(node, p)]


def not_connected_in_process(req: RunRequest, nodes: list[Any], recorder: Any | None,
                             recorded: Iterable[str]) -> list[str]:
    """What is not connected yet in an in-process run (empty: open the gate); ``nodes[0]``
    looks at the graph."""
    expected = set(published_topics(req, recorded))
    if recorder is None:  # the recorder runs as a process of its own
        return not_connected_in_graph(nodes[0], req, expected) + unready(nodes[0], nodes,
                                                                         expected)
    held = [f'{recorder.get_name()}: {t}' for t, n in recorder.matched_publishers().items()
            if t in expected and n < 1]
    return held + unmatched(nodes, expected)


def _graph_links(req: RunRequest, recorded: Iterable[str]) -> dict[str, tuple[str, list[str]]]:
    """``{topic: (publisher node, [subscriber nodes])}`` this run needs before step 0, from
    each topic's publisher and readers in the contract (/diagnostics: the plant's is waited
    for); the run's controller node stands for its standby ones too as a reader."""
    recorder = [contract.RECORDER_NODE] if req.bag is not None else []
    loop = [t.name for t in contract.RECORDED if t.readers]
    topics = published_topics(req, recorded) if recorder else loop
    out = {}
    for name in topics:
        topic = contract.BY_NAME[name]
        pub = topic.publisher or contract.PLANT_NODE
        readers = [n for r in topic.readers
                   for n in (controller_nodes(req) if r == contract.CONTROLLER_NODE else [r])]
        # the recorder subscribes /joint_states last (joint_states_last): the gate waits for it
        out[name] = (pub, readers + recorder)
    return out


def run_topic(node: Any, topic: str) -> str:
    """The full name of the contract's ``topic`` for the run of ``node``: in its namespace
    (``/arm/joint_states``) unless the topic is global (``/diagnostics``, ``/clock``), remaps
    applied."""
    known_topic = contract.BY_NAME.get(topic)
    return node.resolve_topic_name(known_topic.node_name if known_topic else topic)


def not_connected_in_graph(node: Any, req: RunRequest, recorded: Iterable[str]) -> list[str]:
    """What the graph (as ``node`` sees it) does not show yet of this run's links, by full
    node name in ``node``'s namespace, the run's (empty: open the gate)."""
    ns = node.get_namespace().rstrip('/')
    missing = []
    for topic, (pub, subs) in _graph_links(req, recorded).items():
        name = run_topic(node, topic)
        pubs = {endpoint_node(i) for i in node.get_publishers_info_by_topic(name)}
        readers = {endpoint_node(i) for i in node.get_subscriptions_info_by_topic(name)}
        if pub and f'{ns}/{pub}' not in pubs:
            missing.append(f'{pub} publishing {name}')
        missing += [f'{s} on {name}' for s in subs if f'{ns}/{s}' not in readers]
    return missing


def open_gate(context: Any, on_state: Callable[[bytes], None] | None = None) -> tuple[Any, Any]:
    """The gate node and its /joint_states subscription (raw: nothing is deserialized;
    ``on_state`` gets the bytes, default: ignored). Returns ``(node, subscription)``."""
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from fara_common.ros.qos import GATE_QOS

    gate = Node(contract.GATE_NODE, context=context)
    sub = gate.create_subscription(JointState, contract.JOINT_STATES.node_name,
                                   on_state or (lambda _data: None), GATE_QOS,
                                   raw=True)
    return gate, sub


__all__ = ['gate_readers', 'not_connected_in_graph', 'not_connected_in_process', 'open_gate',
           'run_topic', 'unmatched', 'unready']
