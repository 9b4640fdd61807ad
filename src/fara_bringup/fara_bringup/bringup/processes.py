"""A run of the node executables as OS processes (``fara run --processes``), watched from a
monitor node: what ``fara_run_watch`` also does for the launch file.

Each executable (``lib/<pkg>/<exe>`` of a colcon install when the ament index knows the
package, else the console script beside this Python) runs in a process group of its own (a
Ctrl-C on the terminal reaches only ``fara run``, which stops the nodes in order) and is told
to die with this process (``$FARA_PARENT_PID``: the node sets ``PR_SET_PDEATHSIG``). It starts
with SIGINT and SIGTERM blocked until its handlers are installed, so a stop sent while it is
still importing is handled. The nodes are stopped with SIGINT, plant first, recorder last.

:class:`ProcessWatch` is the monitor's view of the run: the stamps of /joint_states (through
the gate subscription), the plant's status topic (its simulated time and its count of foreign
command publishers) and the observer's and controller's input-publishers topic (their inputs
that matched more publishers than the run has, however short-lived); a foreign publisher of
either fails the run at once.
"""

from __future__ import annotations

from collections.abc import Mapping
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any

from fara_bringup.bringup.gate import not_connected_in_graph, open_gate
from fara_bringup.bringup.graph_watch import ForeignWatch, foreign_commands, foreign_inputs
from fara_bringup.bringup.request import (
    RunError,
    RunOutcome,
    composed_arguments,
    control_period_s,
    loop_publishers,
    node_arguments,
    recorded_topics,
    standby_arguments,
)
from fara_bringup.bringup.supervise import Run, Spinner, supervise, wait_until
from fara_bringup.registry import (
    BY_STEM,
    COMPOSED,
    COMPOSED_PROC,
    COMPOSED_STEMS,
    LAW_NODES,
    NODES,
    STOP_ORDER,
)
from fara_common import contract
from fara_common.ros.signals import PARENT_PID_ENV, blocked_signals
from fara_common.units import is_wall_stamp

STOP_TIMEOUT_S = 30.0
"""How long a node may take to stop on SIGINT before it is killed (a long bag's summary)."""
WATCH_SLICE_S = 0.05
"""Wall time the monitor's executor runs between two progress checks (s). The monitor takes
every /joint_states (the gate subscription) on rclpy's EventsExecutor: on the default
SingleThreadedExecutor it cost 765-783 us of CPU per lockstep step against 162-221 us, more
than any node's, on the same two cores (bench/monitor_executor.py, alternating in one run)."""


def executable(package: str, name: str) -> Path:
    """Where ``ros2 run package name`` finds the executable: ``<prefix>/lib/<package>/<name>``
    through the ament index, else the console script of this environment."""
    try:
        from ament_index_python.packages import get_package_prefix

        path = Path(get_package_prefix(package)) / 'lib' / package / name
        if path.is_file():
            return path
    except Exception:  # noqa: BLE001 - not in an ament index: use this environment's script
        pass
    path = Path(sys.executable).with_name(name)
    if not path.is_file():
        raise RunError(f'cannot find the executable {name} of {package}')
    return path


def _start(cmd: list[str], env: Mapping[str, str], **popen: Any) -> subprocess.Popen:
    env = dict(env, **{PARENT_PID_ENV: str(os.getpid())})
    with blocked_signals():  # the child unblocks them once its handlers are installed
        return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env, process_group=0,
                                **popen)


def start_node_process(req: Any, stem: str, env: Mapping[str, str],
                       **popen: Any) -> subprocess.Popen:
    """One node executable of the run (see module docstring)."""
    info = BY_STEM[stem]
    return _start([str(executable(info.package, info.executable)), *node_arguments(req, stem)],
                  env, **popen)


def start_composed_process(req: Any, env: Mapping[str, str]) -> subprocess.Popen:
    """The observer and the controller in one process (``fara_control``)."""
    package, name, _ = COMPOSED
    return _start([str(executable(package, name)), *composed_arguments(req)], env)


def start_standby_process(req: Any, law: str, env: Mapping[str, str]) -> subprocess.Popen:
    """The standby controller node of ``law`` as a process."""
    info = LAW_NODES[law]
    return _start([str(executable(info.package, info.executable)), *info.arguments,
                   *standby_arguments(req, law)], env)


def stop_processes(procs: dict[str, subprocess.Popen],
                   timeout_s: float = STOP_TIMEOUT_S) -> list[str]:
    """SIGINT every process (plant first, recorder last, :data:`STOP_ORDER`; the standby
    controllers with the controller), wait, kill what hangs; returns the failures. A node asked
    to stop exits 0."""
    failures = []
    order = [s for s in STOP_ORDER if s in procs]
    others = [s for s in procs if s not in order]
    loop = [s for s in ('controller', COMPOSED_PROC) if s in order]
    at = order.index(loop[0]) + 1 if loop else len(order)
    for stem in order[:at] + others + order[at:]:
        proc = procs[stem]
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
            failures.append(f'{stem} did not stop on SIGINT within {timeout_s:g} s (killed)')
            continue
        if proc.returncode != 0:
            failures.append(f'{stem} exited with status {proc.returncode}')
    return failures


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a live process (s), from /proc (Linux); NaN elsewhere."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return float('nan')


class ProcessWatch(Spinner):
    """The monitor's view of a run of processes (see module docstring)."""

    def __init__(self, executor: Any, monitor: Any, procs: dict[str, subprocess.Popen],
                 dt_s: float, mode: str) -> None:
        from std_msgs.msg import Int64MultiArray, String

        from fara_common.ros.executor import SlicedSpin
        from fara_common.ros.qos import LATCHED_QOS, STATUS_QOS

        self.executor, self.monitor, self.procs, self.dt_ns = executor, monitor, procs, \
            round(dt_s * 1e9)
        self.mode = mode
        self.sliced = SlicedSpin(executor, monitor, WATCH_SLICE_S)
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self.count = 0
        self.plant: dict[str, int] = {}
        """The plant's last status (contract.PLANT_STATUS)."""
        monitor.create_subscription(Int64MultiArray, contract.PLANT_STATUS.node_name,
                                    self._on_plant_status, STATUS_QOS)
        self.extra: dict[str, dict[str, str]] = {}
        """``{node: {topic: who}}``: the inputs of the observer and the controller that matched
        more publishers than the run has (their contract.INPUT_PUBLISHERS messages)."""
        monitor.create_subscription(String, contract.INPUT_PUBLISHERS.node_name,
                                    self._on_input_publishers, LATCHED_QOS)

    def on_state(self, data: bytes) -> None:
        from fara_common.cdr import stamp_ns

        ns = stamp_ns(data)
        if ns is None:  # not a well-formed JointState: not the plant's
            return
        if self.first_ns is None:
            self.first_ns = ns
        self.last_ns = ns
        self.count += 1

    def _on_plant_status(self, msg: Any) -> None:
        from fara_common.ros.typed import plant_status_values

        values = plant_status_values(msg)
        if values is not None:
            self.plant = values

    def _on_input_publishers(self, msg: Any) -> None:
        from fara_common.ros.typed import input_publishers_values

        values = input_publishers_values(msg)
        if values is not None:
            node, extra = values
            if extra:
                self.extra[node] = extra
            else:
                self.extra.pop(node, None)

    def spin(self) -> None:
        self.sliced.spin()

    def sim_ns(self) -> int | None:
        """Lockstep: the latest state's stamp; realtime: the simulated time between the first
        and the latest state seen (stamps ``t_start + k dt``; the gate opens, and the realtime
        plant starts, when the watch starts seeing states)."""
        if self.mode == contract.REALTIME or (
                self.first_ns is not None and is_wall_stamp(self.first_ns)):
            if self.first_ns is None or self.last_ns is None:
                return None
            return self.last_ns - self.first_ns
        return self.last_ns

    def check(self) -> None:
        for stem, proc in self.procs.items():
            if proc.poll() is not None:
                raise RunError(f'{stem} exited early with status {proc.returncode}')
        foreign = self.plant.get('foreign_command_publishers', 0)
        if foreign > 0:
            raise foreign_commands(self._foreign_names(foreign),
                                   self.monitor.context.get_domain_id(),
                                   self.mode != contract.REALTIME)
        for node, extra in self.extra.items():
            raise foreign_inputs(extra, self.monitor.context.get_domain_id(), node.lstrip('/'))

    def _foreign_names(self, count: int) -> str:
        """The command topic's publishers the graph shows that are not fara controllers (the
        plant counted ``count``: one that already left is named by the count alone)."""
        from fara_common.ros.graph import publishers

        names = sorted({name for _, name in publishers(self.monitor, contract.COMMANDS.name)
                        if contract.known(name) and not contract.is_controller_node(name)})
        return ', '.join(names) if names else f'{count} publisher(s) that left the graph'


def watch_graph(run: Run, monitor: Any, watch: ProcessWatch, foreign: ForeignWatch
                ) -> tuple[float, float]:
    """Wait until the run's nodes (other processes) are connected, by name, open the gate on
    the monitor's context and supervise the run. Shared by ``fara run --processes`` and
    ``fara_run_watch`` (the launch file's supervisor); returns (simulated s, wall s)."""
    req = run.req
    recorded = recorded_topics(req) if req.bag is not None else []

    def ready() -> bool:
        watch.check()
        return not not_connected_in_graph(monitor, req, recorded)

    wait_until(watch.spin, ready,
               lambda: 'not on the graph yet: ' + ', '.join(
                   not_connected_in_graph(monitor, req, recorded)), run.stop, foreign)
    gate, _ = open_gate(monitor.context, watch.on_state)
    watch.executor.add_node(gate)
    try:
        return supervise(run, watch, foreign)
    finally:
        watch.executor.remove_node(gate)
        gate.destroy_node()


def run_processes(run: Run) -> RunOutcome:
    """The node executables as separate processes, watched by a monitor node here."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    from fara_common.ros.executor import make_executor

    req = run.req
    procs: dict[str, subprocess.Popen] = {}
    context = Context()
    rclpy.init(context=context, args=[], domain_id=req.domain_id)
    env = dict(os.environ)
    if req.domain_id is not None:
        env['ROS_DOMAIN_ID'] = str(req.domain_id)
    monitor = Node(contract.MONITOR_NODE, context=context)
    executor = make_executor(context)
    executor.add_node(monitor)
    watch = ProcessWatch(executor, monitor, procs, control_period_s(req), req.mode)
    try:
        own = loop_publishers(req)
        foreign = ForeignWatch(monitor, lambda: own if procs else {})
        foreign.probe(watch.spin, run.stop)
        for info in NODES:
            if req.composed and info.stem in COMPOSED_STEMS:
                if COMPOSED_PROC not in procs:
                    procs[COMPOSED_PROC] = start_composed_process(req, env)
                continue
            procs[info.stem] = start_node_process(req, info.stem, env)
        for law in req.standby:
            procs[f'standby {law}'] = start_standby_process(req, law, env)
        sim_s, wall = watch_graph(run, monitor, watch, foreign)
        time.sleep(0.5)  # let the recorder take what is in flight
        cpu = {stem: cpu_seconds(proc.pid) for stem, proc in procs.items()}
    finally:
        failures = stop_processes(procs)
        executor.remove_node(monitor)
        executor.shutdown()
        monitor.destroy_node()
        rclpy.try_shutdown(context=context)
    if failures:
        raise RunError('; '.join(failures))
    seen = {f'{contract.JOINT_STATES.name} (seen by the monitor)': watch.count}
    return RunOutcome(req.bag, req.mode, sim_s, wall, seen, cpu, watch.plant)
