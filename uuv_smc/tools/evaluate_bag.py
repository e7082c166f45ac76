# Copyright 2026 The uuv_smc Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Offline evaluation of rosbag2 recordings: metrics table, JSON, plots, controller replay.

Needs no ROS install (``rosbags``, ``numpy``, ``matplotlib``)::

    evaluate_bag BAG [BAG ...] [--json PATH|-] [--plot DIR]
                 [--frame-convention enu_flu|ned_frd] [--settle-time S]
                 [--odom-topic TOPIC] [--trajectory-topic TOPIC|none] [--wrench-topic TOPIC]
                 [--velocity-topic TOPIC]
                 [--twist-frame child|world] [--replay CONTROLLER_PARAMS.yaml]
                 [--no-progress]

Semantics (the controller's, see the contract):

* The state and the reference come from the topics named (full name, suffix) or the
  contract's basenames (:func:`uuv_smc.bag.reader.read_bag`); the state may be
  ``Odometry`` or pose messages (velocity then from a smoothed derivative), the
  reference any type of :func:`sampled_trajectories`.
* The reference at an odometry message is the latest reference message received
  (bag log time) up to that odometry message, sampled at the odometry ``header.stamp``
  with :class:`uuv_smc.core.trajectory.sampled.SampledTrajectory` (an untimed path at the measured
  position, :class:`uuv_smc.core.trajectory.polyline.PolylineReference`). Odometry before the first
  reference (the controller is station keeping then) and odometry whose stamp does not
  increase (the controller drops it) are not evaluated; both are counted.
* Everything is converted to world NED / body FRD (:mod:`uuv_smc.core.geometry.frames`); per-axis
  errors are north, east, down (``x, y, z``). The convention comes from
  ``--frame-convention`` or is inferred from the odometry frame ids (``*_ned``/``*_frd``
  -> ``ned_frd``, otherwise ``enu_flu``); the report says which and why.
* Metrics are those of :mod:`uuv_smc.core.evaluation.metrics`, computed over the tracked samples
  after the first ``--settle-time`` seconds.

Data flow: :func:`~uuv_smc.bag.reader.read_bag` reads the streams (message convention),
:func:`uuv_smc.tools.bag_input.recorded_run` converts them once to NED/FRD and decodes the
reference, :func:`uuv_smc.core.evaluation.evaluate.evaluate_run` computes; this module is
the command line, the table, the JSON and the plots.
"""

import argparse
import json
import math
import os
from pathlib import Path
import sys

from uuv_smc.bag.reader import read_bag
from uuv_smc.core import smoothing
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.evaluation.evaluate import evaluate_run
from uuv_smc.core.evaluation.recorded import BagEvaluation  # noqa: F401 - re-exported
from uuv_smc.core.evaluation.replay import load_replay
from uuv_smc.core.evaluation.replay import Replay  # noqa: F401 - re-exported
from uuv_smc.core.geometry import frames
from uuv_smc.progress import ProgressBar
from uuv_smc.tools.bag_input import infer_convention  # noqa: F401 - re-exported
from uuv_smc.tools.bag_input import recorded_run
from uuv_smc.tools.bag_input import sampled_trajectories  # noqa: F401 - re-exported

PROGRESS_MIN_MESSAGES = 20000

EPILOG = """\
A bag needs a measured state (default: the odom topic, nav_msgs/Odometry; or any topic
named with --odom-topic, also PoseStamped / PoseWithCovarianceStamped, velocity then
from a smoothed derivative) and a reference (default: the trajectory topic,
MultiDOFJointTrajectory; or --trajectory-topic: nav_msgs/Path, by its pose stamps or,
untimed, by the nearest point; PoseStamped setpoints held until the next; another
Odometry). Unnamed topics match by basename (/bluerov2/odom works); a named full
topic wins. cmd_wrench and the controller's sliding_surface are used when present.
The reference at each odometry message is the one received last, sampled at the
odometry stamp as the controller does.
A bag is a rosbag2 directory or a lone .mcap / .db3 file.
--trajectory-topic none: no reference; the state is evaluated against its first pose
held. Metrics use the header stamps (JSON time_base, header_to_record_offset_s).
MCAP and sqlite3 bags of any rosbag2 version (Foxy to Jazzy metadata, split into
several files, with or without stored message definitions) are read.
Errors are in world NED (x north, y east, z down), attitude error = rotation angle.
chattering = sum_k ||tau_k - tau_(k-1)|| over the 6-vector; IAE/ITAE integrate ||e_p||;
settling time: from the reference's last change until the error stays in a 2 % band
(at least 5 cm, 2 deg). Exit status: 0 all bags evaluated, 1 some bag failed (one
line each on stderr), 2 invalid arguments or --replay file."""


def evaluate(data, convention=None, settle_time=0.0, wrench_limits=None, replay=None,
             label=None, twist_frame='child', allocator=None):
    """
    Evaluate one bag: convert it once (:func:`~uuv_smc.tools.bag_input.recorded_run`).

    The read bag is converted to NED/FRD by the input adapter, then evaluated by the
    pure core (:func:`uuv_smc.core.evaluation.evaluate.evaluate_run`).

    Parameters
    ----------
    data : uuv_smc.bag.reader.BagData
        From :func:`uuv_smc.bag.reader.read_bag`.
    convention : str, optional
        ``'enu_flu'`` or ``'ned_frd'``; inferred from the frame ids when omitted.
    settle_time : float
        Seconds at the start of the tracked run left out of every metric (s).
    wrench_limits : array_like, shape (6,), optional
        Per-axis wrench limits for the time at saturation (detected when omitted).
    replay : callable, optional
        ``replay(t, p, q, nu, desired, index) -> tau (N, 6)``, NED/FRD, over the
        odometry the controller answered (``index``: trajectory message in force, -1
        while station keeping); see :class:`Replay`.
    label : str, optional
        Column name in the table; the bag directory name by default.
    twist_frame : str
        Frame of the recorded odometry twist, ``'child'`` or ``'world'``
        (:func:`uuv_smc.tools.bag_input.body_twist`).
    allocator : uuv_smc.core.model.thrusters.ThrusterAllocator, optional
        The thrusters behind ``wrench_limits`` (a thrust at its limit is saturation too).

    Returns
    -------
    BagEvaluation
        The metrics and series.

    Raises
    ------
    UuvSmcError
        If no odometry sample can be evaluated (all before the trajectory, or all
        inside the settle time).

    """
    run = recorded_run(data, convention, twist_frame)
    return evaluate_run(run, settle_time=settle_time, wrench_limits=wrench_limits,
                        replay=replay, label=label or Path(run.path).name,
                        allocator=allocator)


# --------------------------------------------------------------------------- output

#: (key, label, format) of the table rows.
TABLE_ROWS = (
    ('frame_convention', 'frame convention', 's'),
    ('samples', 'samples evaluated', 'd'),
    ('duration_s', 'duration [s]', 'g'),
    ('position_rmse_m', 'position RMSE [m]', 'g'),
    ('position_rmse_x_m', '  north RMSE [m]', 'g'),
    ('position_rmse_y_m', '  east RMSE [m]', 'g'),
    ('position_rmse_z_m', '  down RMSE [m]', 'g'),
    ('position_max_m', 'position max [m]', 'g'),
    ('attitude_rmse_deg', 'attitude RMS [deg]', 'g'),
    ('attitude_max_deg', 'attitude max [deg]', 'g'),
    ('iae_position_ms', 'IAE position [m s]', 'g'),
    ('itae_position_ms2', 'ITAE position [m s^2]', 'g'),
    ('settling_time_s', 'settling time [s]', 'g'),
    ('force_rms_N', 'force RMS [N]', 'g'),
    ('torque_rms_Nm', 'moment RMS [N m]', 'g'),
    ('effort_force_Ns', 'effort int|F|dt [N s]', 'g'),
    ('effort_torque_Nms', 'effort int|M|dt [N m s]', 'g'),
    ('chattering', 'chattering sum|dtau|', 'g'),
    ('chattering_mean', 'chattering per step', 'g'),
    ('saturation_time_s', 'time at saturation [s]', 'g'),
    ('sliding_rms', 'sliding variable RMS', 'g'),
    ('replay_force_rms_diff_N', 'replay: force RMS diff [N]', 'g'),
    ('replay_torque_rms_diff_Nm', 'replay: moment RMS diff [N m]', 'g'),
)


def _fmt(value, kind):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return '-'
    if kind == 'd':
        return str(int(value))
    if kind == 's':
        return str(value)
    if abs(value) < 1e-12:
        return '0'
    return f'{value:.4g}'


#: Refuse a bag when more than this fraction of its odometry is out of order: the stamps
def result_dict(ev):
    """Return the JSON object of one evaluation (SI units, NaN as ``null``)."""
    out = {'bag': ev.path, 'label': ev.label, 'frame_convention': ev.convention,
           'frame_convention_source': ev.convention_source}
    out.update(ev.metrics)
    out['notes'] = list(ev.notes)
    for k, v in out.items():
        if isinstance(v, float) and not math.isfinite(v):
            out[k] = None
    return out


def format_table(evaluations):
    """
    Format evaluations side by side, one column per bag.

    Parameters
    ----------
    evaluations : list of BagEvaluation
        The evaluated bags.

    Returns
    -------
    str
        The table (rows for which no bag has a value are left out).

    """
    dicts = [result_dict(ev) for ev in evaluations]
    labels = [ev.label for ev in evaluations]
    rows = [('metric', labels)]
    for key, name, kind in TABLE_ROWS:
        if all(d.get(key) is None for d in dicts) and key not in ('settling_time_s',):
            continue
        rows.append((name, [_fmt(d.get(key), kind) for d in dicts]))
    w0 = max(len(r[0]) for r in rows)
    widths = [max(len(r[1][i]) for r in rows) for i in range(len(labels))]
    lines = []
    for i, (name, cells) in enumerate(rows):
        lines.append('  '.join([name.ljust(w0)] + [c.rjust(w) for c, w in zip(cells, widths)]))
        if i == 0:
            lines.append('-' * len(lines[0]))
    for ev in evaluations:
        lines.append(f'{ev.label}: frame convention {ev.convention} ({ev.convention_source})')
        for note in ev.notes:
            lines.append(f'{ev.label}: note: {note}')
    return '\n'.join(lines)


# --------------------------------------------------------------------------- CLI

def _parser():
    parser = argparse.ArgumentParser(
        prog='evaluate_bag', formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Evaluate rosbag2 recordings of uuv_smc runs: tracking metrics (table '
                    'and JSON), plots, and an offline replay of a controller.',
        epilog=EPILOG)
    parser.add_argument('bags', nargs='+', metavar='BAG',
                        help='rosbag2 directories, or lone .mcap / .db3 files')
    parser.add_argument('--json', metavar='PATH',
                        help="write the metrics as a JSON list (one object per bag); '-' "
                             'for stdout (the table then goes to stderr)')
    parser.add_argument('--plot', metavar='DIR', help='write PNG plots to this folder')
    parser.add_argument('--frame-convention', choices=frames.CONVENTIONS,
                        help='frame convention of the bags (default: inferred from the '
                             'odometry frame ids)')
    parser.add_argument('--settle-time', type=float, default=0.0, metavar='S',
                        help='leave the first S seconds of tracking out of the metrics')
    parser.add_argument('--wrench-limits', type=float, nargs=6, metavar='L',
                        help='per-axis wrench limits X Y Z K M N (N, N m) for the time '
                             'at saturation (default: the thruster limits of the --replay '
                             'vehicle, else detected from plateaus)')
    parser.add_argument('--namespace', default='',
                        help="only use topics under this prefix (e.g. '/bluerov2') when "
                             'a bag holds several vehicles')
    parser.add_argument('--odom-topic', metavar='TOPIC',
                        help='measured state: nav_msgs/Odometry, geometry_msgs/PoseStamped '
                             'or PoseWithCovarianceStamped; a full name '
                             "('/odometry/filtered', wins over basename matches), a suffix "
                             "or a basename ('ground_truth'); default: basename 'odom'")
    parser.add_argument('--trajectory-topic', metavar='TOPIC',
                        help='reference: MultiDOFJointTrajectory, nav_msgs/Path, PoseStamped '
                             'or PoseWithCovarianceStamped setpoints, or another Odometry; '
                             "'none': no reference, the state is evaluated against its first "
                             "pose held (the controller's no-trajectory rule); default: "
                             "basename 'trajectory'")
    parser.add_argument('--wrench-topic', metavar='TOPIC',
                        help='commanded WrenchStamped, or Wrench (stamped with the odometry '
                             "it answers); default: basename 'cmd_wrench'")
    parser.add_argument('--velocity-topic', metavar='TOPIC',
                        help='TwistStamped or TwistWithCovarianceStamped giving the velocity '
                             'of a pose-only state (interpolated at the pose stamps, instead '
                             'of the smoothed pose derivative); body frame unless '
                             '--twist-frame world')
    parser.add_argument('--twist-frame', choices=frames.TWIST_FRAMES, default='child',
                        help='frame of the odometry twist: child (nav_msgs/Odometry as '
                             "specified, default) or world (uuv_simulator's and Plankton's "
                             'pose_gt)')
    parser.add_argument('--velocity-window', type=float, default=smoothing.DEFAULT_WINDOW,
                        metavar='S',
                        help='fit window (s) of the velocity derived from pose messages '
                             '(PoseStamped state; default %(default)s)')
    parser.add_argument('--replay', metavar='PARAMS.yaml',
                        help='replay the controller of this ROS parameters file over the '
                             'recorded odometry and compare its wrench with the recorded one')
    parser.add_argument('--replay-type', choices=('smc', 'inverse_dynamics', 'pid'),
                        help="controller type to replay instead of the file's "
                             'controller_type')
    parser.add_argument('--label', action='append',
                        help='column label of a bag (repeat once per bag, in order)')
    parser.add_argument('--no-progress', action='store_true',
                        help='no progress bar on stderr')
    return parser


def _error(msg):
    print(f'evaluate_bag: error: {msg}', file=sys.stderr)


def main(argv=None):
    """
    Run the ``evaluate_bag`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        0 if every bag was evaluated, 1 if some bag could not be (one line each on
        stderr), 2 for invalid arguments.

    """
    args = _parser().parse_args(argv)
    if args.wrench_limits is not None and not all(
            math.isfinite(x) and x >= 0.0 for x in args.wrench_limits):
        _error('--wrench-limits: 6 finite values >= 0 (0 = no limit on that axis), got '
               + ' '.join(f'{x:g}' for x in args.wrench_limits))
        return 2
    if not math.isfinite(args.settle_time) or args.settle_time < 0.0:
        _error(f'--settle-time must be a finite value >= 0, got {args.settle_time:g}')
        return 2
    if args.label and len(args.label) != len(args.bags):
        _error(f'--label given {len(args.label)} times for {len(args.bags)} bags')
        return 2
    replay = None
    if args.replay_type and not args.replay:
        _error('--replay-type needs --replay PARAMS.yaml')
        return 2
    if args.replay:
        try:
            replay = load_replay(args.replay, args.replay_type)
        except Exception as exc:  # noqa: B902 - any unreadable file: one line, exit 2
            text = str(exc).strip().splitlines()
            _error(f'--replay {args.replay}: '
                   f'{text[0] if text else type(exc).__name__}')
            return 2
    limits, allocator = args.wrench_limits, None
    if limits is None and replay is not None and replay.wrench_limits is not None:
        # the replayed vehicle's thruster limits, and its thrusters behind them
        limits, allocator = replay.wrench_limits, replay.allocator
    evaluations, failed = _evaluate_bags(args, replay, limits, allocator)
    if evaluations and _write_outputs(args, evaluations):
        return 1
    return 1 if failed else 0


def _evaluate_bags(args, replay, limits, allocator=None):
    """Read and evaluate every bag; return the evaluations and the number that failed."""
    labels = args.label or _labels(args.bags)
    evaluations = []
    failed = 0
    for bag, label in zip(args.bags, labels):
        progress = (None if args.no_progress
                    else ProgressBar(label, min_total=PROGRESS_MIN_MESSAGES))
        try:
            data = read_bag(bag, namespace=args.namespace, progress=progress,
                            odom_topic=args.odom_topic, trajectory_topic=args.trajectory_topic,
                            wrench_topic=args.wrench_topic, velocity_window=args.velocity_window,
                            velocity_topic=args.velocity_topic)
            evaluations.append(evaluate(
                data, convention=args.frame_convention, settle_time=args.settle_time,
                wrench_limits=limits, allocator=allocator, replay=replay, label=label,
                twist_frame=args.twist_frame))
            for note in evaluations[-1].notes:
                if note.startswith('warning: '):
                    print(f'evaluate_bag: {bag}: {note}', file=sys.stderr)
        except UuvSmcError as exc:
            text = str(exc)
            _error(text if text.startswith(str(bag)) else f'{bag}: {text}')
            failed += 1
        except Exception as exc:  # noqa: B902 - one line per bag, never a traceback
            _error(f'{bag}: cannot evaluate: {type(exc).__name__}: {exc}')
            failed += 1
    return evaluations, failed


def _write_outputs(args, evaluations):
    """Print the table, write the JSON and the plots; return True if a file failed."""
    table = format_table(evaluations)
    out = sys.stderr if args.json == '-' else sys.stdout
    print(table, file=out)
    if args.json:
        text = json.dumps([result_dict(ev) for ev in evaluations], indent=2)
        if args.json == '-':
            print(text)
        else:
            try:
                Path(args.json).parent.mkdir(parents=True, exist_ok=True)
                Path(args.json).write_text(text + '\n', encoding='utf-8')
            except OSError as exc:
                _error(f'cannot write {args.json}: {exc}')
                return True
    if args.plot:
        from uuv_smc.tools import plotting
        try:
            written = plotting.write_plots(evaluations, args.plot)
        except OSError as exc:
            _error(f'cannot write plots to {args.plot}: {exc}')
            return True
        print(f'plots: {", ".join(os.fspath(p) for p in written)}', file=out)
    return False


def _labels(bags):
    names = [Path(b).resolve().name if Path(b).exists() else Path(b).name for b in bags]
    if len(set(names)) == len(names):
        return names
    return [f'{i + 1}:{n}' for i, n in enumerate(names)]


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
