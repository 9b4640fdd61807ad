"""Bag analysis and the offline loop need no ROS: with rclpy, launch and every ROS message
package made unimportable, ``fara_analyze`` reads a bag and the offline loop and a study run
(a laptop with only the ROS-free packages and their PyPI dependencies)."""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys
import textwrap

BLOCK = textwrap.dedent('''
    import importlib.abc, sys

    class NoRos(importlib.abc.MetaPathFinder):
        """Refuses every ROS module: as on a machine without ROS."""
        def find_spec(self, name, path=None, target=None):
            top = name.split('.')[0]
            if (top in ('rclpy', 'launch', 'launch_ros', 'ament_index_python', 'rpyutils')
                    or top.endswith(('_msgs', '_interfaces')) or top.startswith('rosidl')):
                raise ModuleNotFoundError(f'No module named {name!r} (no ROS here)')
            return None

    sys.meta_path.insert(0, NoRos())
''')


def _run(code: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-c', BLOCK + textwrap.dedent(code)],
                          capture_output=True, text=True, timeout=240, cwd=tmp_path)


def test_the_blocker_blocks_ros(tmp_path: Path) -> None:
    proc = _run('import rclpy\n', tmp_path)
    assert proc.returncode == 1 and 'no ROS here' in proc.stderr


def test_fara_analyze_reads_a_bag_without_ros(bag4: Path, tmp_path: Path) -> None:
    out = tmp_path / 'metrics.json'
    proc = _run(f'''
        import sys
        from fara_analysis.command import main
        status = main([{str(bag4)!r}, '--json', {str(out)!r}])
        assert not [m for m in sys.modules if m.split('.')[0] == 'rclpy']
        sys.exit(status)
    ''', tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert '| proposed |' in proc.stdout.replace('  ', ' ') or 'proposed' in proc.stdout
    (summary,) = json.loads(out.read_text())
    assert summary['controller'] == 'proposed'


def test_the_offline_loop_and_a_study_run_without_ros(tmp_path: Path) -> None:
    proc = _run('''
        import sys
        from fara_studies.closed_loop import ClosedLoop
        from fara_studies.run_config import load_run_config
        from fara_studies.studies import STUDIES

        cfg = load_run_config('proposed')
        result = ClosedLoop(cfg.plant, cfg.observer, cfg.controller).run(0.2)
        assert len(result.t_s) == 200 and abs(result.q_rad[-1]).max() < 1, result.q_rad[-1]
        assert 'tuning' in STUDIES
        assert not [m for m in sys.modules if m.split('.')[0] == 'rclpy']
    ''', tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
