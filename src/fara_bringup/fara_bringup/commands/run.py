"""``fara run``: one run of the ROS 2 suite, recorded to a rosbag2 MCAP bag."""

from __future__ import annotations

import argparse
from dataclasses import replace
import os
from pathlib import Path
import sys

from fara_analysis.integrity import MIN_REAL_TIME_FACTOR
from fara_bringup.bringup import MAX_DURATION_S, RunError, RunRequest, check_request
from fara_bringup.bringup import run as run_suite
from fara_bringup.commands.argtypes import duration
from fara_bringup.domains import lease_domain
from fara_common.cli.argtypes import unit_interval
from fara_common.cli.progress import ProgressBar
from fara_common.contract import MODES
from fara_common.ros.signals import Interrupted
from fara_controller.laws import LAWS


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        'run',
        help='run plant, observer, controller and recorder over ROS 2 and record a bag',
        description='Start fara_plant, fara_observer, fara_controller and fara_recorder with '
        'the parameter files of config/ (as ros2 run would, with --ros-args --params-file), '
        'run for DURATION seconds (simulated in lockstep, wall clock in realtime), record '
        'every topic to a rosbag2 bag in MCAP storage and stop cleanly. Uses ROS_DOMAIN_ID '
        'from the environment (so outside tools can watch) and refuses to start if another '
        'plant, observer or controller already publishes there; --isolated takes a domain no '
        'other fara run on this host holds. SIGINT or SIGTERM stop the run in order and close '
        'the bag; the exit status is then 130 or 143.',
    )
    p.add_argument('--controller', choices=LAWS, default='proposed',
                   help='control law (default: %(default)s)')
    p.add_argument('--mode', choices=MODES, default=MODES[0],
                   help='lockstep: deterministic, /clock from the plant, as fast as possible; '
                   'realtime: 1 kHz wall clock (default: lockstep)')
    p.add_argument('--duration', type=duration, default=30.0, metavar='SECONDS',
                   help=f'length of the run, one control step to {MAX_DURATION_S:g} s '
                   '(default 30 s)')
    p.add_argument('--bag', required=True, metavar='DIR',
                   help='bag directory to create (must not exist)')
    p.add_argument('--processes', action='store_true',
                   help='start the four executables as separate OS processes instead of one '
                   'process with one executor')
    p.add_argument('--composed', action='store_true',
                   help='with --processes: the observer and the controller in one process '
                   '(fara_control, one executor, as on a robot) instead of two')
    p.add_argument('--standby', default='', metavar='LAWS',
                   help='comma-separated laws whose controller nodes (fara_<law>) run beside '
                   'the active one in standby, ready to be switched to with ros2 param set '
                   '/fara_<law> active true (e.g. smc,ctc)')
    p.add_argument('--recorder-process', action='store_true',
                   help='without --processes: run the recorder as a process of its own instead '
                   'of on the loop\'s executor (its own interpreter and GIL; measured slower on '
                   'a loaded 2-core machine)')
    p.add_argument('--isolated', action='store_true',
                   help='run in a ROS domain of its own (leased on this host), not '
                   'ROS_DOMAIN_ID')
    p.add_argument('--min-real-time-factor', type=unit_interval, metavar='RATIO',
                   default=MIN_REAL_TIME_FACTOR,
                   help='realtime: the run fails if it simulated less than this share of its '
                   'wall time (the plant gave up deadlines it could not keep); 0 accepts any '
                   '(default %(default)g)')
    p.add_argument('--config-dir', metavar='DIR',
                   help="directory with plant/observer/controller/recorder.yaml (default: the "
                   "suite's config/)")
    p.set_defaults(func=run)


MAX_DOMAIN_ID = 232
"""Largest ROS domain id Fast DDS can map to UDP ports (its default port mapping)."""


def environment_domain() -> int:
    """``ROS_DOMAIN_ID`` of the environment (0 if unset or empty); RunError unless it is an
    integer in 0..:data:`MAX_DOMAIN_ID`."""
    raw = os.environ.get('ROS_DOMAIN_ID', '').strip()
    try:
        domain = int(raw or 0)
    except ValueError:
        domain = -1
    if not 0 <= domain <= MAX_DOMAIN_ID:
        raise RunError(f'ROS_DOMAIN_ID must be an integer in 0..{MAX_DOMAIN_ID}, got {raw!r}; '
                       'set another, or use --isolated')
    return domain


def run(args: argparse.Namespace) -> int:
    env_domain = None if args.isolated else environment_domain()  # before anything starts
    req = RunRequest(args.controller, args.mode, args.duration, Path(args.bag),
                     Path(args.config_dir) if args.config_dir else None,
                     recorder_process=args.recorder_process, composed=args.composed,
                     min_real_time_factor=args.min_real_time_factor,
                     standby=tuple(x.strip() for x in args.standby.split(',') if x.strip()))
    check_request(req)  # an error is the first and only line (an existing bag, ...)
    if args.composed and not args.processes:
        raise RunError('--composed runs the observer and controller as one of the processes: '
                       'give --processes too')
    if args.recorder_process and args.processes:
        raise RunError('--recorder-process is for a run in one process: with --processes the '
                       'recorder is a process already')
    lease = lease_domain() if args.isolated else None
    try:
        domain = lease.domain_id if lease else env_domain
        how = 'a domain of its own' if lease else 'ROS_DOMAIN_ID'
        print(f'fara run: ROS domain {domain} ({how})', file=sys.stderr)
        if lease is not None:
            req = replace(req, domain_id=lease.domain_id)
        bar = ProgressBar(f'fara run {args.controller} ({args.mode})', args.duration,
                          what='simulated' if args.mode == 'lockstep' else 'wall')
        try:
            out = run_suite(req, processes=args.processes, progress=bar)
        except Interrupted as exc:
            closed = 'closed' if (req.bag / 'metadata.yaml').is_file() else 'not written'
            print(f'fara run: {exc}: stopped; bag {req.bag} {closed}', file=sys.stderr)
            return exc.exit_status
        finally:
            bar.finish()
    finally:
        if lease is not None:
            lease.release()
    how = ('as processes (observer and controller composed)' if args.composed else
           'as processes') if args.processes else 'in one process'
    least = (f', at least {req.min_real_time_factor:g} required' if args.mode == 'realtime'
             else '')
    print(f'fara run: {args.controller}, {args.mode} {how}: {out.sim_time_s:.3f} s simulated, '
          f'{out.wall_time_s:.2f} s wall (real-time factor {out.real_time_factor:.2f}{least})')
    print(f'  bag: {out.bag}')
    for topic, n in sorted(out.recorded.items()):
        print(f'  {topic:<40}{n:>8} messages')
    for stem, cpu in out.cpu_s.items():
        print(f'  CPU {stem:<36}{cpu:>8.2f} s ({100 * cpu / out.wall_time_s:.0f} % of one core)')
    return 0
