"""Bag reading and ``fara analyze`` on synthetic bags whose metrics are known analytically."""

from __future__ import annotations

import json
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bag_support import Synthetic, only_topics_bag, synthetic, tamper_bag
from bag_writer import joint_state_rows
from fara_analysis import metrics
from fara_analysis.bag import read_bag
from fara_analysis.errors import BagError
from fara_analysis.report import analyze_run, table3_markdown
from fara_bringup.cli import main

ROOT = Path(__file__).resolve().parents[2]


# --- reading -------------------------------------------------------------------------------
def test_read_bag_gives_back_every_array_written(run4: Synthetic, bag4: Path) -> None:
    run = read_bag(bag4)
    k = run4.t.size
    assert run.warnings == ()
    assert run.message_counts['/joint_states'] == k
    assert run.message_counts['/diagnostics'] == k // 100
    np.testing.assert_array_equal(run.t_s, np.round(run4.t * 1e9) * 1e-9)
    np.testing.assert_array_equal(run.q, run4.q)
    np.testing.assert_array_equal(run.qd, run4.qd)
    np.testing.assert_array_equal(run.effort[1:], run4.tau[:-1])  # applied over [t_(k-1), t_k]
    np.testing.assert_array_equal(run.reference.position, run4.q_d)
    np.testing.assert_array_equal(run.reference.effort, run4.tau)
    np.testing.assert_array_equal(run.estimate.effort, run4.psi_hat)
    np.testing.assert_array_equal(run.truth.effort, run4.psi)
    np.testing.assert_array_equal(run.commands.tau_nm, run4.tau)
    assert run.clock_ns.size == k
    assert run.controller == 'proposed'
    assert run.diagnostics.guard_active_steps == (k // 4, 0, 0)
    assert run.diagnostics.steps == k
    assert run.robot_description == '<robot name="x"/>'


def test_a_bare_mcap_file_reads_like_its_bag(bag4: Path) -> None:
    whole, bare = read_bag(bag4), read_bag(next(bag4.glob('*.mcap')))
    np.testing.assert_array_equal(whole.q, bare.q)
    assert bare.warnings == ()


def test_fast_decoding_agrees_with_the_rosbags_and_mcap_deserializers(run4: Synthetic) -> None:
    """The vectorised writer produces exactly what rosbags serializes, and mcap_ros2 decodes it."""
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    stamp = np.round(run4.t[:50] * 1e9).astype(np.int64)
    rows = joint_state_rows(stamp, run4.q[:50], run4.qd[:50], run4.tau[:50])
    JointState = ts.types['sensor_msgs/msg/JointState']  # noqa: N806
    Header, Time = ts.types['std_msgs/msg/Header'], ts.types['builtin_interfaces/msg/Time']  # noqa: N806
    for i in (0, 17, 49):
        msg = JointState(header=Header(stamp=Time(sec=int(stamp[i] // 10**9),
                                                  nanosec=int(stamp[i] % 10**9)), frame_id=''),
                         name=['joint1', 'joint2', 'joint3'], position=run4.q[i],
                         velocity=run4.qd[i], effort=run4.tau[i])
        assert rows[i].tobytes() == bytes(ts.serialize_cdr(msg, 'sensor_msgs/msg/JointState'))
    from mcap.records import Schema

    msgdef = ts.generate_msgdef('sensor_msgs/msg/JointState', ros_version=2)[0]
    schema = Schema(id=1, name='sensor_msgs/msg/JointState', encoding='ros2msg',
                    data=msgdef.encode())
    decode = DecoderFactory().decoder_for('cdr', schema)
    assert list(decode(rows[17].tobytes()).position) == list(run4.q[17])


def test_trailing_bytes_and_a_damaged_message_are_reported_not_fatal(
    run4: Synthetic, tmp_path: Path
) -> None:
    """Fast DDS pads some messages (rosbags: size mismatch); one /reference message is cut."""
    path = tamper_bag(run4, tmp_path / 'tampered', pad_joint_states=4, cut_reference_at=1234)
    run = read_bag(path)
    text = '\n'.join(run.warnings)
    assert 'bytes after their last field' in text
    assert '/reference: skipped 1 of' in text and 'first at message 1234' in text
    np.testing.assert_array_equal(run.q, run4.q)
    assert len(run.reference) == run4.t.size - 1


# --- metrics -------------------------------------------------------------------------------
def test_metrics_equal_the_analytic_answers(run4: Synthetic, bag4: Path) -> None:
    s = analyze_run(read_bag(bag4))
    a, c, d, h = run4.a, run4.c, run4.d, run4.h
    np.testing.assert_allclose(s['rmse_rad'], a / np.sqrt(2), rtol=1e-9)  # eq 31, whole periods
    np.testing.assert_allclose(s['max_abs_error_rad'], a, rtol=1e-9)
    np.testing.assert_allclose(s['mean_abs_dtau_nm'], 2 * c, rtol=1e-12)
    np.testing.assert_allclose(s['max_abs_tau_nm'], np.abs(d) + c, rtol=1e-12)
    np.testing.assert_allclose(s['observer_rms_error'], h / np.sqrt(2), rtol=1e-9)
    smoothed = metrics.rms_error(run4.t, run4.psi_hat, run4.psi, 1.0, smooth_n=10)
    np.testing.assert_allclose(s['observer_rms_error_smoothed'], smoothed, rtol=1e-12)
    # settling: last sample outside 1e-3 rad, found by brute force on the known error
    e = np.abs(run4.error)
    expected = [run4.t[np.flatnonzero(e[:, j] > 1e-3)[-1] + 1] for j in range(3)]
    np.testing.assert_allclose(s['settling_time_s'], expected, rtol=1e-9)
    assert all(0.35 < v < 0.42 for v in s['settling_time_s'])  # 0.1 (1 - t/0.5)^3 = 1e-3
    assert s['guard_active_fraction'] == [0.25, 0.0, 0.0]
    assert s['saturated_fraction'] == [0.0, 0.0, 0.0]
    assert s['joint_states_rate_hz'] == pytest.approx(1000.0, rel=1e-9)
    assert s['max_gap_ms'] == pytest.approx(1.0, rel=1e-6)
    assert s['missing_joint_states'] == 0
    assert s['paper_rmse_rad'] == list(metrics.PAPER_TABLE3_RMSE_RAD['proposed'])
    np.testing.assert_allclose(s['rmse_ratio'], np.array(s['rmse_rad']) / s['paper_rmse_rad'])
    assert s['controller'] == 'proposed'
    assert s['window_s'] == [2.0, pytest.approx(3.999)]


def test_gaps_and_log_times(tmp_path: Path) -> None:
    """Five steps missing from every topic; log times on a jittery wall clock."""
    run = synthetic(3.0)
    keep = np.ones(run.t.size, dtype=bool)
    keep[2000:2005] = False
    rng = np.random.default_rng(1)
    cut = Synthetic(*(getattr(run, f)[keep] for f in
                      ('t', 'q', 'qd', 'q_d', 'qd_d', 'tau', 'psi', 'psi_hat', 'guard')),
                    run.a, run.c, run.d, run.h)
    log = 1_800_000_000 * 10**9 + np.round(cut.t * 1e9).astype(np.int64) \
        + rng.integers(0, 50_000, cut.t.size)
    s = analyze_run(read_bag(cut.write(tmp_path / 'gappy', log_time_ns=log)))
    assert s['max_gap_ms'] == pytest.approx(6.0, rel=1e-6)
    assert s['missing_joint_states'] == 5
    assert s['joint_states_rate_hz'] == pytest.approx((cut.t.size - 1) / 2.999, rel=1e-9)
    assert s['joint_states_log_rate_hz'] == pytest.approx(s['joint_states_rate_hz'], rel=1e-3)
    assert 5.9 < s['max_log_gap_ms'] < 6.1


def test_wall_clock_stamps_are_shifted_to_start_at_zero(run4: Synthetic, tmp_path: Path) -> None:
    wall = Synthetic(run4.t + 1.7e9, *(getattr(run4, f) for f in
                                       ('q', 'qd', 'q_d', 'qd_d', 'tau', 'psi', 'psi_hat', 'guard',
                                        'a', 'c', 'd', 'h')))
    run = read_bag(wall.write(tmp_path / 'wall'))
    assert run.t_s[0] == 0.0
    assert run.time_origin_ns == 1_700_000_000 * 10**9
    np.testing.assert_allclose(run.t_s, run4.t, atol=1e-6)


# --- the CLI -------------------------------------------------------------------------------
def test_cli_prints_table3_and_writes_json(bag4: Path, bag4_smc: Path, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    out_json = tmp_path / 'm.json'
    assert main(['analyze', str(bag4_smc), str(bag4), '--json', str(out_json),
                 '--window', '3,3.599', '--tolerance', '1e-4']) == 0
    out = capsys.readouterr().out
    assert '| controller | E1 (rad) | paper E1 (rad) | ours / paper | E2 (rad) |' in out
    assert '| smc | 7.071e-04 | 6.000e-04 | 1.18 |' in out  # the bag's name is the label
    assert '| proposed | 7.071e-05 | 2.740e-06 | 25.8 |' in out
    assert ('RMSE of eq 31 over [3 s, 3.599 s] (ours); Table 3 of the paper: over '
            '[2 s, 30 s].') in out
    assert 'RMSE eq 31 over [3 s, 3.599 s] (rad)' in out
    assert 'max |e| over [3 s, 3.599 s] (rad)' in out
    data = json.loads(out_json.read_text())
    assert [d['controller'] for d in data] == ['smc', 'proposed']
    for d in data:
        for key in ('bag', 'controller', 'rmse_rad', 'mean_abs_dtau_nm', 'max_abs_tau_nm',
                    'observer_rms_error', 'joint_states_rate_hz', 'max_gap_ms'):
            assert key in d
        assert len(d['rmse_rad']) == 3
        assert d['window_s'] == [3.0, 3.599]
        assert d['tolerance_rad'] == 1e-4
    np.testing.assert_allclose(data[1]['rmse_rad'], np.array([1e-4, 2e-4, 3e-4]) / np.sqrt(2),
                               rtol=1e-9)


def test_table3_markdown_handles_an_unknown_controller(run4, tmp_path: Path) -> None:
    bag = run4.write(tmp_path / 'run7', controller=None)  # no /diagnostics: the bag's name
    s = analyze_run(read_bag(bag))
    assert s['controller'] is None and s['label'] == 'run7'
    row = table3_markdown([s]).splitlines()[2]
    assert row.startswith('| run7 | 7.071e-05 | - | - |')


def test_the_window_note_says_when_it_is_the_papers(bag4: Path) -> None:
    s = analyze_run(read_bag(bag4))
    s = {**s, 'window_s': [2.0, 30.0]}
    assert table3_markdown([s]).endswith(
        'RMSE of eq 31 over [2 s, 30 s], the window of Table 3 of the paper.')


def test_two_runs_in_one_bag_are_labelled_ambiguous(run4, tmp_path: Path, capsys) -> None:
    """The MCAP files of two runs in one directory without metadata.yaml: FLAGGED, and no
    label the data does not support (it was 'smc' on the proposed law's numbers)."""
    first = run4.write(tmp_path / 'proposed', 'proposed')
    later = synthetic(4.0, scale=10.0)
    second = later.write(tmp_path / 'smc', 'smc',
                         log_time_ns=np.round(later.t * 1e9).astype(np.int64) + 3600 * 10**9)
    mixed = tmp_path / 'mixed'
    mixed.mkdir()
    for bag in (first, second):
        for f in bag.glob('*.mcap'):
            shutil.copy(f, mixed / f'{bag.name}.mcap')
    run = read_bag(mixed)
    assert run.controllers == ('proposed', 'smc') and run.controller is None
    s = analyze_run(run)
    assert s['label'] == 'ambiguous (proposed, smc)'
    assert s['paper_rmse_rad'] is None and s['rmse_ratio'] is None
    assert s['integrity_problems']
    assert main(['analyze', str(mixed)]) == 0
    out = capsys.readouterr()
    assert 'FLAGGED' in out.err
    assert '| mixed | ambiguous (proposed, smc) | 7.071e-05 | - | - |' in out.out
    assert '| smc |' not in out.out and '| mixed | smc |' not in out.out



def test_figures_are_written_and_readable(bag4: Path, bag4_smc: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    from matplotlib.image import imread

    plots = tmp_path / 'plots'
    assert main(['analyze', str(bag4_smc), str(bag4), '--plots', str(plots)]) == 0
    names = sorted(p.name for p in plots.iterdir())
    assert names == sorted([
        'fig4_observer_smc.png', 'fig4_observer_proposed.png', 'fig5_end_effector_path.png',
        'fig6_joint_positions.png', 'fig7_tracking_error_joint1.png',
        'fig8_tracking_error_joint2.png', 'fig9_tracking_error_joint3.png',
        'fig10_control_torques.png'])
    for p in plots.iterdir():
        assert p.stat().st_size > 30_000, p.name
        img = imread(p)
        assert img.shape[0] >= 600 and img.shape[1] >= 1000, (p.name, img.shape)
        assert img[..., :3].std() > 0.05, p.name  # not blank
    assert '8 figures written' in capsys.readouterr().err


# --- bad input -----------------------------------------------------------------------------
def _bad_inputs(tmp: Path, good: Path) -> dict[str, tuple[Path, str]]:
    text = tmp / 'notes.txt'
    text.write_text('not a bag\n')
    cut = tmp / 'cut'
    cut.mkdir()
    data = next(good.glob('*.mcap')).read_bytes()
    (cut / 'cut.mcap').write_bytes(data[:200])
    empty_dir = tmp / 'empty'
    empty_dir.mkdir()
    return {
        'missing': (tmp / 'nope', 'no such file or directory'),
        'text file': (text, 'not an MCAP file'),
        'truncated mcap': (cut, 'damaged MCAP: cut short at 200 bytes'),
        'not a bag directory': (empty_dir, 'without metadata.yaml or .mcap'),
        'no /joint_states': (only_topics_bag(tmp / 'refonly', ['/clock', '/reference']),
                             'no /joint_states messages'),
    }


def test_bad_inputs_exit_2_with_one_line(bag4: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    for case, (path, expected) in _bad_inputs(tmp_path, bag4).items():
        assert main(['analyze', str(path)]) == 2, case
        err = capsys.readouterr().err
        assert err.count('\n') == 1 and err.startswith('fara analyze: error: '), (case, err)
        assert expected in err and 'Traceback' not in err, (case, err)
        with pytest.raises(BagError):
            read_bag(path)


def test_a_window_without_samples_exits_2(bag4: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['analyze', str(bag4), '--window', '10,end']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'no samples in the window' in err


def test_bad_option_values_are_usage_errors(bag4: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    for opt in (['--window', '5,3'], ['--window', 'a,b'], ['--tolerance', '-1']):
        with pytest.raises(SystemExit) as exc:
            main(['analyze', str(bag4), *opt])
        assert exc.value.code == 2
        assert 'Traceback' not in capsys.readouterr().err


def test_the_installed_command_reports_a_missing_bag(tmp_path: Path) -> None:
    exe = Path(sys.executable).parent / 'fara'
    proc = subprocess.run([str(exe), 'analyze', str(tmp_path / 'missing')],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and 'no such file or directory' in proc.stderr
    assert 'Traceback' not in proc.stderr and proc.stdout == ''


def test_help_describes_the_options(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(['analyze', '--help'])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for word in ('--json', '--plots', '--window', '--tolerance', 'Table 3', 'exit status'):
        assert word in out


# --- bags cut short ------------------------------------------------------------------------
def test_a_bag_cut_short_yields_what_it_holds(run4: Synthetic, bag4: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """A killed recorder leaves no metadata.yaml and an MCAP without summary or footer."""
    src = next(bag4.glob('*.mcap'))
    data = src.read_bytes()
    assert len(data) > 3 * 2**20  # several 1 MiB chunks
    cut = tmp_path / 'killed'
    cut.mkdir()
    (cut / 'killed.mcap').write_bytes(data[:int(len(data) * 0.75)])
    run = read_bag(cut)
    text = '\n'.join(run.warnings)
    assert 'no metadata.yaml' in text and 'cut short' in text
    k = len(run.joint_states)
    assert run4.t.size * 0.4 < k < run4.t.size  # the complete chunks
    np.testing.assert_array_equal(run.q, run4.q[:k])
    np.testing.assert_array_equal(run.reference.position, run4.q_d[:len(run.reference)])
    assert main(['analyze', str(cut)]) == 0
    err = capsys.readouterr().err
    assert err.count('fara analyze: warning:') == 2 and 'Traceback' not in err


def test_a_bag_without_metadata_but_complete_mcap_reads_all(run4: Synthetic, bag4: Path,
                                                            tmp_path: Path) -> None:
    copy = tmp_path / 'nometa'
    shutil.copytree(bag4, copy)
    (copy / 'metadata.yaml').unlink()
    run = read_bag(copy)
    assert len(run.joint_states) == run4.t.size
    assert any('no metadata.yaml' in w for w in run.warnings)
    assert not any('cut short' in w for w in run.warnings)


# --- one run of one system -----------------------------------------------------------------
def test_a_clean_bag_has_no_integrity_problems(bag4: Path) -> None:
    assert analyze_run(read_bag(bag4))['integrity_problems'] == []


def test_a_second_publisher_recorded_in_the_bag_is_flagged(
    run4: Synthetic, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pubs = {'/joint_states': [{'node': '/fara_plant', 'gid': '01'},
                              {'node': '/fara_plant', 'gid': '02'}],
            '/diagnostics': [{'node': '/fara_plant', 'gid': '03'},
                             {'node': '/fara_controller', 'gid': '04'}],
            '/reference': [{'node': '/fara_controller', 'gid': '05'}]}
    bag = run4.write(tmp_path / 'two', custom_data={'fara.publishers': json.dumps(pubs)})
    s = analyze_run(read_bag(bag))
    assert s['integrity_problems'] == ['/joint_states had 2 publishers (/fara_plant, /fara_plant)']
    assert main(['analyze', str(bag)]) == 0
    captured = capsys.readouterr()
    assert 'FLAGGED' in captured.out and 'FLAGGED' in captured.err
    pubs['/diagnostics'].append({'node': '/fara_plant', 'gid': '06'})
    bag = run4.write(tmp_path / 'three', custom_data={'fara.publishers': json.dumps(pubs)})
    assert '/diagnostics had two publishers named /fara_plant' in \
        analyze_run(read_bag(bag))['integrity_problems']


def test_two_runs_mixed_in_one_bag_are_flagged_by_their_stamps(tmp_path: Path) -> None:
    """Two systems on one domain: both start at stamp 0, the recorder interleaves them."""
    a, b = synthetic(2.5), synthetic(2.5, scale=3.0)
    k = a.t.size
    both = Synthetic(*(np.concatenate([getattr(a, f), getattr(b, f)]) for f in
                       ('t', 'q', 'qd', 'q_d', 'qd_d', 'tau', 'psi', 'psi_hat', 'guard')),
                     a.a, a.c, a.d, a.h)
    # b starts 0.7 s (wall) after a: arrival order interleaves the two stamp sequences
    log = np.concatenate([np.arange(k), np.arange(k) + 700]) * 1_000_000 + 10**18
    run = read_bag(both.write(tmp_path / 'mixed', log_time_ns=log))
    found = analyze_run(run)['integrity_problems']
    assert any(p.startswith('/joint_states: ') and 'backwards' in p for p in found), found
    assert any(p.startswith('/clock: ') for p in found), found


# --- realtime loop figures -----------------------------------------------------------------
def test_loop_timing_from_stamps_log_times_and_plant_counters(tmp_path: Path) -> None:
    """2000 states, 1 in 10 without a command, command 0.3 ms after its state (2.5 ms for one
    state in 100), one 40 ms stall before state 1500; plant counters on /diagnostics."""
    from bag_support import _writer
    from bag_writer import diagnostics_message

    n, dt = 2000, 1_000_000
    stamp = 1_700_000_000 * 10**9 + np.arange(n, dtype=np.int64) * dt
    log_js = stamp + 200_000 + np.where(np.arange(n) >= 1500, 39_000_000, 0)
    acted = np.arange(n) % 10 != 3
    latency = np.where(np.arange(n) % 100 == 7, 2_500_000, 300_000)
    z = np.zeros((n, 3))
    js, ref = joint_state_rows(stamp, z, z, z), joint_state_rows(stamp, z + 1, z, z)
    w, conns = _writer(tmp_path / 'rt', ['/joint_states', '/reference', '/diagnostics'])
    for k in range(n):
        w.write(conns['/joint_states'], int(log_js[k]), js[k].tobytes())
        if acted[k]:
            w.write(conns['/reference'], int(log_js[k] + latency[k]), ref[k].tobytes())
    w.write(conns['/diagnostics'], int(log_js[-1]) + 1, diagnostics_message(int(stamp[-1]), {
        'fara_plant: loop': {'mode': 'realtime', 'steps': str(n), 'stretches': '2',
                             'stretched_s': '0.039', 'max_late_ms': '40.125'}}))
    w.close()
    s = analyze_run(read_bag(tmp_path / 'rt'), (0.0, None))['loop']
    assert s['states'] == n and s['states_acted_on'] == acted.sum() == 1800
    assert s['acted_on_fraction'] == pytest.approx(0.9)
    lat = latency[acted] * 1e-6
    assert s['latency_ms_p50'] == pytest.approx(0.3)
    assert s['latency_ms_p99'] == pytest.approx(np.percentile(lat, 99))
    assert s['latency_ms_max'] == pytest.approx(2.5)
    assert s['largest_stall_ms'] == pytest.approx(40.0)
    assert s['largest_stall_at_s'] == pytest.approx(1.5)
    assert (s['plant_stretches'], s['plant_stretched_s'], s['plant_max_late_ms']) == \
        (2, 0.039, 40.125)


def test_standby_controllers_are_not_a_second_system(run4: Synthetic, tmp_path: Path) -> None:
    """Controller nodes of other laws on standby hold publishers on the command topic and
    /reference under their own names: not flagged; two nodes of one name are."""
    pubs = {'/reference': [{'node': '/fara_proposed', 'gid': '01'},
                           {'node': '/fara_smc', 'gid': '02'}],
            '/effort_controller/commands': [{'node': '/fara_proposed', 'gid': '03'},
                                            {'node': '/fara_smc', 'gid': '04'}]}
    bag = run4.write(tmp_path / 'standby', custom_data={'fara.publishers': json.dumps(pubs)})
    assert analyze_run(read_bag(bag))['integrity_problems'] == []
    pubs['/reference'] = [{'node': '/fara_controller', 'gid': '05'},
                          {'node': '/fara_controller', 'gid': '06'}]
    bag = run4.write(tmp_path / 'two', custom_data={'fara.publishers': json.dumps(pubs)})
    assert analyze_run(read_bag(bag))['integrity_problems'] == [
        '/reference had two publishers named /fara_controller']


def test_bag_problems_reads_the_recorders_account_from_the_metadata(
    run4: Synthetic, bag4: Path, tmp_path: Path
) -> None:
    """With fara.publishers and fara.stamps_backwards (fara_recorder writes both) the check
    needs no message; without them it reads the bag."""
    from fara_analysis.integrity import bag_identity_problems as bag_problems

    pubs = {'/joint_states': [{'node': '/fara_plant', 'gid': '01'}]}
    custom = {'fara.publishers': json.dumps(pubs),
              'fara.stamps_backwards': json.dumps({'/joint_states': 0, '/clock': 0})}
    assert bag_problems(run4.write(tmp_path / 'clean', custom_data=custom)) == []
    custom['fara.stamps_backwards'] = json.dumps({'/joint_states': 0, '/clock': 7})
    # the messages are in order: the answer can only come from the metadata
    assert bag_problems(run4.write(tmp_path / 'said', custom_data=custom)) == [
        '/clock: 7 stamps go backwards in arrival order']
    assert bag_problems(bag4) == []  # no account: read from the messages


def test_a_publisher_gone_before_the_graph_named_it_and_a_foreign_commander_are_flagged(
        run4: Synthetic, tmp_path: Path) -> None:
    """The recorder's matched count above the publishers it could name (a `ros2 topic pub
    --once` that left before discovery named it), a publisher of the command topic that is not
    a fara controller, and the plant's own count of such publishers: each FLAGGED."""
    from fara_analysis.integrity import bag_identity_problems

    pubs = {'/effort_controller/commands': [{'node': '/fara_controller', 'gid': '01'}]}
    custom = {'fara.publishers': json.dumps(pubs), 'fara.stamps_backwards': '{}',
              'fara.matched_publishers': json.dumps({'/effort_controller/commands': 1})}
    assert bag_identity_problems(run4.write(tmp_path / 'clean', custom_data=custom)) == []
    custom['fara.matched_publishers'] = json.dumps({'/effort_controller/commands': 2})
    assert bag_identity_problems(run4.write(tmp_path / 'unnamed', custom_data=custom)) == [
        '/effort_controller/commands: 2 publishers matched the recorder, 1 named (one came '
        'and went before the graph could name it, or one matched it again)']
    pubs['/effort_controller/commands'].append({'node': '/_ros2cli_1234', 'gid': '02'})
    custom.update({'fara.publishers': json.dumps(pubs)})
    assert bag_identity_problems(run4.write(tmp_path / 'foreign', custom_data=custom)) == [
        '/effort_controller/commands had publishers that are not fara controllers: '
        '/_ros2cli_1234']
    custom['fara.matched_publishers'] = json.dumps({'/effort_controller/commands': 2})
    assert bag_identity_problems(run4.write(tmp_path / 'plant', custom_data={
        **custom, 'fara.publishers': json.dumps({'/effort_controller/commands': pubs[
            '/effort_controller/commands'][:1]}), 'fara.matched_publishers': '{}'}),
        {'foreign_command_publishers': '1', 'contested_commands': '3'}) == [
        'the plant saw 1 publisher(s) on /effort_controller/commands that are not fara '
        'controllers', 'the plant dropped 3 commands while such a publisher was matched']


def test_a_lockstep_plant_has_no_falling_behind_figure_and_says_so() -> None:
    from fara_analysis.loop_timing import fell_behind_text, format_loop_timing

    lockstep = {'states': 10, 'acted_on_fraction': 1.0, 'latency_ms_p50': 0.1,
                'latency_ms_p99': 0.2, 'latency_ms_max': 0.3, 'latency_source': 'log times',
                'largest_stall_ms': 1.0, 'largest_stall_at_s': 0.5, 'plant_stretches': None,
                'plant_stretched_s': None, 'plant_max_late_ms': None}
    line = format_loop_timing(lockstep, 'lockstep')
    assert line.endswith('plant fell behind: n/a (lockstep)')  # was "- times, - s given up"
    assert ' - ' not in line
    realtime = {**lockstep, 'plant_stretches': 4, 'plant_stretched_s': 0.012,
                'plant_max_late_ms': 3.14}
    assert fell_behind_text(realtime, 'realtime') == (
        '4 times, 0.012 simulated s given up, max late 3.14 ms')
