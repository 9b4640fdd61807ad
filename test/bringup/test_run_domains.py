"""Runs that cannot corrupt each other: ``--isolated`` runs lease a domain of their own, and a
run refuses to start where another system already publishes on its topics."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

from fara_analysis.bag import read_bag
from fara_bringup.bringup import RunError, RunRequest, run

FARA = Path(sys.executable).with_name('fara')


@pytest.mark.ros
@pytest.mark.slow
def test_two_concurrent_isolated_runs_give_identical_bags(tmp_path: Path) -> None:
    cmds = [[str(FARA), 'run', '--controller', 'smc', '--duration', '1.5', '--isolated',
             '--bag', str(tmp_path / name)] for name in ('a', 'b')]
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for c in cmds]
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err
    domains = [next(line for line in err.splitlines() if 'ROS domain' in line)
               for _, err in outs]
    assert domains[0] != domains[1] and all('a domain of its own' in d for d in domains)
    a, b = read_bag(tmp_path / 'a'), read_bag(tmp_path / 'b')
    assert len(a.joint_states) == len(b.joint_states) == 1501
    np.testing.assert_array_equal(a.q, b.q)  # bit for bit: nothing of the other run mixed in
    np.testing.assert_array_equal(a.reference.effort, b.reference.effort)


@pytest.mark.ros
def test_a_run_where_a_plant_already_publishes_is_refused(ros, tmp_path: Path) -> None:
    from fara_common.ros.ros_params import to_overrides
    from fara_sim.nodes.plant_node import PlantNode

    ros.add(PlantNode(context=ros.context, parameter_overrides=to_overrides({})))
    bag = tmp_path / 'runs' / 'proposed'
    with pytest.raises(RunError) as exc:
        run(RunRequest('proposed', 'lockstep', 0.5, bag, domain_id=ros.domain_id))
    text = str(exc.value)
    assert f'another ROS system already publishes in ROS domain {ros.domain_id}' in text
    assert '/joint_states (1 publisher)' in text and '--isolated' in text
    assert not (tmp_path / 'runs').exists()  # refused before anything was written


@pytest.mark.ros
def test_fara_run_prints_its_domain_and_refuses_in_one_line(ros, tmp_path: Path) -> None:
    import os

    from rclpy.node import Node
    from std_msgs.msg import Float64MultiArray

    other = ros.add(Node('other_controller', context=ros.context))
    other.create_publisher(Float64MultiArray, 'effort_controller/commands', 10)
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros.domain_id))
    # long enough that the check during the run sees it if discovery is slower than the probe
    proc = subprocess.run([str(FARA), 'run', '--duration', '5', '--bag', str(tmp_path / 'x')],
                          capture_output=True, text=True, timeout=180, env=env)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines[0] == f'fara run: ROS domain {ros.domain_id} (ROS_DOMAIN_ID)'
    assert lines[-1].startswith('fara run: error: another ROS system')
    # named by whichever sees it first: the graph watch (a count per topic), or, when the
    # other participant is discovered after the probe, the plant's command subscription (the
    # publisher by name); both refuse the run in one line
    assert ('/effort_controller/commands (1 publisher)' in lines[-1]
            or '/other_controller on /effort_controller/commands' in lines[-1]), lines[-1]
    assert 'Traceback' not in proc.stderr
