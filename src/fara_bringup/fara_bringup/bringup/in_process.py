"""A run of the whole suite in this process: every node on one executor (rclpy's
EventsExecutor, :mod:`fara_common.ros.executor`) in one Context, or with
``RunRequest.recorder_process`` the recorder as a process of its own.

The nodes are built as ``ros2 run`` would start them (``Node(cli_args=node_arguments(...))``),
the run's domain is probed for another system first, step 0 is gated (:mod:`.gate`), and at the
end, in order on this thread: the bag is closed, the nodes destroyed (the plant's realtime loop
stops first), then the executor and the context.
"""

from __future__ import annotations

from collections.abc import Sequence
import os
import subprocess
import time
from typing import Any

from fara_bringup.bringup.gate import not_connected_in_process, open_gate
from fara_bringup.bringup.graph_watch import ForeignWatch, foreign_commands, foreign_inputs
from fara_bringup.bringup.processes import start_node_process, stop_processes
from fara_bringup.bringup.request import (
    RunError,
    RunOutcome,
    node_arguments,
    recorded_topics,
    standby_arguments,
)
from fara_bringup.bringup.supervise import Run, Spinner, supervise, wait_until
from fara_bringup.registry import LAW_NODES, NODES
from fara_common import contract
from fara_common.ros.executor import SlicedSpin

SPIN_SLICE_S = 0.01
"""Wall time the executor runs between two progress checks of an in-process run (s), in one
call (:class:`fara_common.ros.executor.SlicedSpin`)."""


class InProcess(Spinner):
    """The executor's slices, the plant and the processes (``--recorder-process``) of an
    in-process run."""

    def __init__(self, sliced: SlicedSpin, plant: Any,
                 procs: dict[str, subprocess.Popen], watchers: Sequence[Any] = ()) -> None:
        self.sliced, self.plant, self.procs = sliced, plant, procs
        self.watchers = list(watchers)
        """Nodes whose inputs' matched publishers are checked (the observer, the controller:
        :meth:`fara_common.ros.node_diagnostics.NodeDiagnostics.extra_publishers`)."""
        self.gate: tuple[Any, Any] | None = None
        """(node, subscription) that holds the lockstep plant's step 0; dropped once the loop
        has stepped, since it would only cost a callback per state from then on."""

    def check(self) -> None:
        for stem, proc in self.procs.items():
            if proc.poll() is not None:
                raise RunError(f'{stem} exited early with status {proc.returncode}')
        sources = self.plant.core.sources
        if sources.foreign:
            raise foreign_commands(sources.describe(), self.plant.context.get_domain_id(),
                                   self.plant.core.is_lockstep)
        for node in self.watchers:
            extra = node.diagnostics.extra_publishers()
            if extra:
                raise foreign_inputs(extra, node.context.get_domain_id(), node.get_name())

    def spin(self) -> None:
        self.sliced.spin()
        if self.gate is not None and self.plant.core.plant.time_ns > 0:
            node, sub = self.gate
            node.destroy_subscription(sub)
            self.gate = None

    def sim_ns(self) -> int | None:
        plant = self.plant
        if not plant.core.is_lockstep and not plant.loop_started:
            return None  # realtime: the loop has not started (its gate is not open yet)
        return plant.core.plant.time_ns

    def waiting(self) -> str | None:
        return self.plant.core.lockstep.waiting


def _drain(executor: Any, recorder: Any, quiet_s: float = 0.3, limit_s: float = 5.0) -> None:
    """Spin until the recorder has received nothing new for ``quiet_s`` (messages in flight at
    the end of the run reach the bag), at most ``limit_s``. /diagnostics, which keeps coming at
    10 Hz, does not count."""
    end = time.monotonic() + limit_s
    count, since = -1, time.monotonic()
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
        counts = recorder.received_counts()
        now = time.monotonic()
        total = sum(counts.values()) - counts.get(contract.DIAGNOSTICS.name, 0)
        if total != count:
            count, since = total, now
        elif now - since >= quiet_s:
            return


def _make_node(info: Any, context: Any, args: list[str]) -> Any:
    from fara_common.ros.startup import describe_startup_error

    try:
        return info.load_node()(context=context, cli_args=args)
    except Exception as exc:
        line = describe_startup_error(exc)
        if line is None:
            raise
        raise RunError(f'{info.node_name}: {line}') from None


def run_in_process(run: Run) -> RunOutcome:
    """All the nodes on one executor in this process."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    from fara_common.errors import DomainError
    from fara_common.ros.executor import flush_publishers, freeze_heap, make_executor

    req = run.req
    context = Context()
    rclpy.init(context=context, args=[], domain_id=req.domain_id)
    executor = make_executor(context)
    nodes: list[Any] = []
    recorder = plant = None
    procs: dict[str, subprocess.Popen] = {}
    sim_s = wall = 0.0
    try:
        probe = Node('fara_run_probe', context=context)
        nodes.append(probe)
        executor.add_node(probe)

        def own() -> dict[str, list[str]]:
            names: dict[str, list[str]] = {}
            for n in nodes:
                for p in n.publishers:
                    names.setdefault(p.topic_name, []).append(n.get_name())
            return names

        foreign = ForeignWatch(probe, own)
        foreign.probe(lambda: executor.spin_once(timeout_sec=0.05), run.stop)
        if req.recorder_process:
            env = dict(os.environ)
            if req.domain_id is not None:
                env['ROS_DOMAIN_ID'] = str(req.domain_id)
            procs['recorder'] = start_node_process(req, 'recorder', env)
        for info in NODES:
            if info.stem not in procs:
                nodes.append(_make_node(info, context, node_arguments(req, info.stem,
                                                                       one_process=True)))
        for law in req.standby:
            nodes.append(_make_node(LAW_NODES[law], context, standby_arguments(req, law)))
        for node in nodes[1:]:
            executor.add_node(node)
        by_name = {n.get_name(): n for n in nodes}
        recorder = by_name.get(contract.RECORDER_NODE)
        plant = by_name[contract.PLANT_NODE]
        if req.lockstep:  # a realtime plant froze it before its loop started: no full
            freeze_heap()  # collection beside the loop (a stall the controller cannot answer)
        watchers = [by_name[n] for n in (contract.OBSERVER_NODE, contract.CONTROLLER_NODE)
                    if n in by_name]
        loop = InProcess(SlicedSpin(executor, probe, SPIN_SLICE_S), plant, procs, watchers)
        recorded = recorded_topics(req)

        def not_ready() -> list[str]:
            loop.check()
            return not_connected_in_process(req, nodes, recorder, recorded)

        wait_until(lambda: executor.spin_once(timeout_sec=0.02), lambda: not not_ready(),
                   lambda: 'not connected: ' + ', '.join(not_ready()), run.stop, foreign)
        loop.gate = open_gate(context)
        nodes.insert(0, loop.gate[0])
        executor.add_node(loop.gate[0])
        sim_s, wall = supervise(run, loop, foreign)
        if req.lockstep and recorder is not None:
            _drain(executor, recorder)
        elif req.lockstep:  # the last command and reference, then the recorder's share
            end = time.monotonic() + 0.5
            while time.monotonic() < end:
                executor.spin_once(timeout_sec=0.02)
    finally:
        closing_error = None
        if plant is not None:  # plant first: no state after this (realtime), none unanswered
            plant.stop_loop()
        if procs:  # a recorder process: what this process sent is in its queue before it stops
            flush_publishers(nodes)
        if recorder is not None:
            try:
                recorder.close()
            except DomainError as exc:
                closing_error = exc
        failures = stop_processes(procs)  # a recorder process drains until its topics go quiet
        for node in reversed(nodes):
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=context)
        if closing_error is not None:
            raise RunError(str(closing_error))
        if failures:
            raise RunError('; '.join(failures))
    from fara_bringup.bringup.verify import bag_message_counts

    counts = recorder.received_counts() if recorder is not None else bag_message_counts(req.bag)
    return RunOutcome(req.bag, req.mode, sim_s, wall, counts, plant=plant_counters(plant))


def plant_counters(plant: Any) -> dict[str, str]:
    """The counters the run checks, as the plant's /diagnostics names them."""
    core = plant.core
    return {'foreign_command_publishers': str(core.sources.foreign),
            'contested_commands': str(core.lockstep.contested_commands),
            'timeouts': str(core.realtime_timeouts if not core.is_lockstep
                            else core.lockstep.timeouts),
            'steps': str(core.plant.step_count), 'mode': core.node_config.mode,
            'stretched_s': f'{plant.stretched_s:.3f}'}
