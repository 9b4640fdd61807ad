"""``fara offline``: the closed loop without ROS (1 ms period, same step order as the nodes)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
from typing import Any

from fara_analysis import metrics, report
from fara_bringup.bringup import MAX_DURATION_S
from fara_bringup.commands.argtypes import duration
from fara_common.cli.argtypes import parse_triple
from fara_common.cli.files import check_output_file, write_text_atomically
from fara_common.errors import DomainError
from fara_controller.laws import LAWS
from fara_studies.closed_loop import ClosedLoop, RunRecord
from fara_studies.run_config import load_run_config

RMSE_WINDOW_START_S = metrics.TABLE3_WINDOW_S[0]
OBSERVER_WINDOW_START_S = 1.0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        'offline',
        help='run the closed loop without ROS and print Table-3 style metrics',
        description='Run plant, USOSMDO and one control law without ROS, at the 1 ms control '
        'period of config/plant.yaml, in the step order the ROS nodes use. Prints RMSE (eq 31, '
        f'over [{RMSE_WINDOW_START_S:g} s, end]) beside Table 3, chattering, saturation and '
        'observer figures.',
    )
    p.add_argument('--controller', choices=sorted(LAWS), default='proposed',
                   help='control law (default: %(default)s)')
    p.add_argument('--duration', type=duration, default=30.0, metavar='SECONDS',
                   help=f'simulated time, more than the RMSE window start '
                   f'({RMSE_WINDOW_START_S:g} s), at most {MAX_DURATION_S:g} s (default 30 s, '
                   'as in the paper)')
    p.add_argument('--q0', type=parse_triple, metavar='Q1,Q2,Q3',
                   help='initial joint positions in rad (default: q0_rad of config/plant.yaml)')
    p.add_argument('--encoder-bits', type=int, metavar='BITS',
                   help='position encoder resolution (bits/rev, velocity by difference); '
                   '0 = ideal sensing as in the paper (default: encoder_bits of plant.yaml)')
    p.add_argument('--config-dir', metavar='DIR', help='directory with plant.yaml, observer.yaml, '
                   'controller.yaml (default: the suite\'s config/)')
    p.add_argument('--json', metavar='PATH', help='also write the metrics as JSON to PATH')
    p.set_defaults(func=run)


def summarise(loop: ClosedLoop, record: RunRecord, duration_s: float) -> dict[str, Any]:
    """The metrics of one offline run (the keys of its --json output)."""
    t = record.t_s
    if t[-1] < RMSE_WINDOW_START_S:
        raise DomainError(
            f'--duration must exceed the RMSE window start ({RMSE_WINDOW_START_S:g} s)'
        )
    err = record.q_rad - record.q_ref_rad
    psi_true, psi_hat = record.psi_nm, record.psi_hat_nm
    if psi_true is None:
        raise DomainError('the offline run recorded no ground truth (run it with truth=True)')
    guard_frac = record.guard_active.mean(axis=0)
    sat_frac = record.saturated.mean(axis=0)
    return {
        'controller': record.controller,
        'duration_s': duration_s,
        'steps': int(round(duration_s / loop.plant.dt_s)),
        'samples': int(t.size),
        'dt_s': loop.plant.dt_s,
        'q0_rad': list(loop.plant_config.q0_rad),
        'encoder_bits': loop.plant_config.encoder_bits,
        'rmse_window_s': metrics.window_bounds(t, RMSE_WINDOW_START_S),
        'run_window_s': [float(t[0]), float(t[-1])],
        'observer_window_s': metrics.window_bounds(t, OBSERVER_WINDOW_START_S),
        'rmse_rad': metrics.rmse(t, err, RMSE_WINDOW_START_S).tolist(),
        'paper_rmse_rad': (list(metrics.PAPER_TABLE3_RMSE_RAD[record.controller])
                           if record.controller in metrics.PAPER_TABLE3_RMSE_RAD else None),
        'max_abs_error_rad': metrics.max_abs_after(t, err, RMSE_WINDOW_START_S).tolist(),
        'mean_abs_dtau_nm': metrics.mean_abs_dtau(record.tau_nm).tolist(),
        'max_abs_tau_nm': metrics.max_abs(record.tau_nm).tolist(),
        'observer_rms_error': metrics.rms_error(
            t, psi_hat, psi_true, OBSERVER_WINDOW_START_S).tolist(),
        'observer_rms_error_smoothed': metrics.rms_error(
            t, psi_hat, psi_true, OBSERVER_WINDOW_START_S, smooth_n=10).tolist(),
        'observer_rms_error_unit': 'N m (psi_hat - psi over [1 s, end]; smoothed: 10 ms mean of '
                                   'psi_hat)',
        'guard_active_fraction': guard_frac.tolist(),
        'saturated_fraction': sat_frac.tolist(),
        'non_finite_steps': record.non_finite_steps,
        'wall_time_s': record.wall_time_s,
        'us_per_step': record.wall_time_s / max(round(duration_s / loop.plant.dt_s), 1) * 1e6,
    }


def format_summary(s: dict[str, Any]) -> str:
    """Readable multi-line summary of :func:`summarise`'s result (the rows and labels of
    ``fara analyze``)."""
    rows = report.metric_rows(s, metrics.window_text(s['rmse_window_s']),
                              metrics.window_text(s['run_window_s']),
                              metrics.window_text(s['observer_window_s']))
    lines = [
        f"fara offline: {s['controller']}, {s['duration_s']:g} s simulated, {s['steps']} steps "
        f"of {s['dt_s'] * 1e3:g} ms, q0 = {s['q0_rad']} rad, "
        + (f"{s['encoder_bits']}-bit encoders" if s['encoder_bits'] else 'ideal sensing'),
        *report.joint_rows(rows),
        *report.note_lines(),
        f"  wall time {s['wall_time_s']:.2f} s ({s['us_per_step']:.1f} us per step)",
    ]
    return '\n'.join(lines)


def run(args: argparse.Namespace) -> int:
    cfg = load_run_config(args.controller, args.q0, args.config_dir, args.encoder_bits)
    dt = cfg.plant.dt_s
    if args.duration < dt or args.duration <= RMSE_WINDOW_START_S:
        raise DomainError(f'--duration must exceed the RMSE window start '
                          f'({RMSE_WINDOW_START_S:g} s) and one control step ({dt:g} s), got '
                          f'{args.duration:g} s')
    if args.json:
        check_output_file(args.json, '--json')  # before the simulation; nothing created
    loop = ClosedLoop(cfg.plant, cfg.observer, cfg.controller)
    record = loop.run(args.duration, final_state=True, truth=True)  # states 0..N, as a bag
    summary = summarise(loop, record, args.duration)
    print(format_summary(summary))
    if args.json:
        path = Path(args.json)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise DomainError(f'cannot write {path}: {exc.strerror}') from exc
        write_text_atomically(path, json.dumps(summary, indent=2) + '\n')  # whole or none
        print(f'  metrics written to {path}', file=sys.stderr)
    return 0
