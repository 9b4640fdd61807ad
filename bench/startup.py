"""Start-up of each node executable, this tree beside another checkout's, alternating (not a
test).

For each node (``fara_plant``, ``fara_observer``, ``fara_controller``, ``fara_control``) and each
tree, the time from the exec of the node's process until its ``/diagnostics`` publisher shows
in the ROS graph, as a probe node sees it (best and median of ``--rounds``, each round running
every node of both trees once, in turn). The kernel cache is warm (``python -m
fara_studies.kernels`` runs first in this tree). The other tree is given by the ``.venv`` of its
checkout, e.g. a worktree of the commit before the compiled kernel.

    .venv/bin/python bench/startup.py --baseline /work/baseline [--rounds 5]

Takes a ROS domain of its own (fara_bringup.domains), localhost discovery.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import statistics
import subprocess
import sys
import time

ROOT = Path(__file__).resolve().parents[1]
NODES = {'fara_plant': 'fara_plant', 'fara_observer': 'fara_observer',
         'fara_controller': 'fara_controller', 'fara_control': 'fara_controller'}
"""Executable -> the node name whose /diagnostics publisher is awaited (``fara_control`` runs
the observer and the controller nodes in one process)."""


def time_start(exe: Path, node: str, probe, env: dict[str, str]) -> float:  # noqa: ANN001
    """Seconds from exec until ``node`` publishes /diagnostics (as the probe sees it)."""
    start = time.perf_counter()
    proc = subprocess.Popen([str(exe)], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        while time.perf_counter() - start < 60.0:
            names = [n for n, _ns in probe.get_node_names_and_namespaces()]
            if node in names and any(
                    topic == '/diagnostics' for topic, _ in
                    probe.get_publisher_names_and_types_by_node(node, '/')):
                return time.perf_counter() - start
            time.sleep(0.002)
        raise RuntimeError(f'{exe} did not start within 60 s')
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--baseline', type=Path, required=True,
                        help='checkout of the tree to compare with (its .venv is used)')
    parser.add_argument('--rounds', type=int, default=5, help='starts of each node per tree')
    args = parser.parse_args()
    import rclpy
    from rclpy.context import Context

    from fara_bringup.domains import lease_domain

    subprocess.run([sys.executable, '-m', 'fara_studies.kernels'], check=True)
    trees = {'this tree': ROOT, 'baseline': args.baseline}
    with lease_domain() as lease:
        domain = lease.domain_id
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        os.environ.update(env)
        ctx = Context()
        rclpy.init(context=ctx)
        probe = rclpy.create_node('startup_probe', context=ctx)
        try:
            seen: dict[tuple[str, str], list[float]] = {}
            for _ in range(args.rounds):
                for exe, node in NODES.items():
                    for tree, root in trees.items():
                        seconds = time_start(root / '.venv' / 'bin' / exe, node, probe, env)
                        seen.setdefault((exe, tree), []).append(seconds)
                        time.sleep(0.5)  # the node's graph entry goes before the next start
        finally:
            probe.destroy_node()
            rclpy.shutdown(context=ctx)
    print(f"{'node':<18}{'tree':<12}{'best s':>8}{'median s':>10}")
    for exe in NODES:
        for tree in trees:
            v = seen[(exe, tree)]
            print(f'{exe:<18}{tree:<12}{min(v):>8.3f}{statistics.median(v):>10.3f}')
        diff = statistics.median(seen[(exe, 'this tree')]) - statistics.median(
            seen[(exe, 'baseline')])
        print(f'{"":<18}{"difference":<12}{"":>8}{diff:>+10.3f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
