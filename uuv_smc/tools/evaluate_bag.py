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
                 [--odom-topic TOPIC] [--trajectory-topic TOPIC] [--wrench-topic TOPIC]
                 [--twist-frame child|world] [--replay CONTROLLER_PARAMS.yaml]
                 [--no-progress]

Semantics (the controller's, see the contract):

* The state and the reference come from the topics named (full name, suffix) or the
  contract's basenames (:func:`uuv_smc.bag.reader.read_bag`); the state may be
  ``Odometry`` or pose messages (velocity then from a smoothed derivative), the
  reference any type of :func:`sampled_trajectories`.
* The reference at an odometry message is the latest reference message received
  (bag log time) up to that odometry message, sampled at the odometry ``header.stamp``
  with :class:`uuv_smc.core.sampled.SampledTrajectory` (an untimed path at the measured
  position, :class:`uuv_smc.core.polyline.PolylineReference`). Odometry before the first
  reference (the controller is station keeping then) and odometry whose stamp does not
  increase (the controller drops it) are not evaluated; both are counted.
* Everything is converted to world NED / body FRD (:mod:`uuv_smc.core.frames`); per-axis
  errors are north, east, down (``x, y, z``). The convention comes from
  ``--frame-convention`` or is inferred from the odometry frame ids (``*_ned``/``*_frd``
  -> ``ned_frd``, otherwise ``enu_flu``); the report says which and why.
* Metrics are those of :mod:`uuv_smc.core.metrics`, computed over the tracked samples
  after the first ``--settle-time`` seconds.
"""

import argparse
from dataclasses import dataclass
from dataclasses import field
from dataclasses import replace
import json
import math
import os
from pathlib import Path
import sys

import numpy as np

from uuv_smc.bag.reader import read_bag
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import PATH
from uuv_smc.bag.topics import POSE_STAMPED
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.core import smoothing
from uuv_smc.core.config import read_ros_params
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.evaluation import metrics
from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry.rotations_batch import quat_rotate_many
from uuv_smc.core.trajectory.polyline import PolylineReference
from uuv_smc.core.trajectory.sampled import SampledTrajectory
from uuv_smc.progress import ProgressBar
from uuv_smc.tools.replay_checks import replay_saturation_warnings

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
MCAP and sqlite3 bags of any rosbag2 version (Foxy to Jazzy metadata, split into
several files, with or without stored message definitions) are read.
Errors are in world NED (x north, y east, z down), attitude error = rotation angle.
chattering = sum_k ||tau_k - tau_(k-1)|| over the 6-vector; IAE/ITAE integrate ||e_p||;
settling time: from the reference's last change until the error stays in a 2 % band
(at least 5 cm, 2 deg). Exit status: 0 all bags evaluated, 1 some bag failed (one
line each on stderr), 2 invalid arguments or --replay file."""


@dataclass
class BagEvaluation:
    """Metrics and the NED/FRD time series of one evaluated bag (used by the plots)."""

    label: str
    path: str
    convention: str
    convention_source: str
    metrics: dict
    t: np.ndarray                  #: (N,) time since the first evaluated sample (s)
    p: np.ndarray                  #: (N, 3) NED position (m)
    q: np.ndarray                  #: (N, 4) attitude (NED/FRD)
    p_d: np.ndarray                #: (N, 3) reference position
    q_d: np.ndarray                #: (N, 4) reference attitude
    e_p: np.ndarray                #: (N, 3) position error (m)
    e_att: np.ndarray              #: (N,) attitude error (rad)
    tau_t: np.ndarray = None       #: (K,) command times, same origin as ``t``
    tau: np.ndarray = None         #: (K, 6) recorded wrench, FRD
    tau_replay: np.ndarray = None  #: (N, 6) replayed wrench, FRD (``--replay``)
    s_t: np.ndarray = None         #: (L,) sliding variable times (log time, same origin)
    s: np.ndarray = None           #: (L, 6) sliding variable
    notes: list = field(default_factory=list)


def infer_convention(frame_id, child_frame_id):
    """
    Infer the frame convention of a bag from its odometry frame ids.

    Parameters
    ----------
    frame_id, child_frame_id : str
        World and body frame ids (a namespace prefix ``robot/`` is ignored).

    Returns
    -------
    tuple of str
        ``(convention, reason)``: ``'ned_frd'`` if a frame id ends in ``_ned`` or
        ``_frd`` (REP-105 marine suffixes), else ``'enu_flu'``.

    """
    world = frame_id.rsplit('/', 1)[-1].lower()
    body = child_frame_id.rsplit('/', 1)[-1].lower()
    ids = f'{frame_id!r}/{child_frame_id!r}'
    if world.endswith('_ned') or body.endswith('_frd') or body.endswith('_ned'):
        return 'ned_frd', f'inferred from frame ids {ids}'
    if world in ('odom', 'map', 'world', 'earth') or body == 'base_link':
        return 'enu_flu', f'inferred from frame ids {ids} (REP-103)'
    return 'enu_flu', f'default: frame ids {ids} not recognised, assuming REP-103'


#: How each reference type is sampled at the odometry stamps (said in the report).
REFERENCE_SAMPLING = {
    TRAJECTORY: 'latest message in force, interpolated at the odometry stamp',
    PATH: 'latest path in force, interpolated between its pose stamps; untimed: the '
          'nearest point of the polyline (cross-track error)',
    POSE_STAMPED: 'latest setpoint held until the next',
    ODOMETRY: 'reference vehicle interpolated at the odometry stamp',
}


class _FrameIds:
    """The frame parameters a controller on this bag's vehicle would have."""

    def __init__(self, convention, world_frame, body_frame):
        self.convention = convention
        self.world_frame = world_frame
        self.body_frame = body_frame


def sampled_trajectories(data, convention, twist_frame='child'):
    """
    Decode the reference messages into the trajectories in force, as the controller would.

    By the type of the reference topic (``data.reference_type``):

    * ``MultiDOFJointTrajectory`` (the contract's): each message through
      :func:`uuv_smc.nodes.conversions.trajectory_to_arrays` (frame ids checked against
      the odometry's, as the controller checks them against its ``world_frame``/
      ``body_frame``);
    * ``PoseStamped`` setpoints (``goal_pose``-like): each message a one-point
      trajectory, i.e. the pose held (zero velocity) until the next message;
    * ``nav_msgs/Path``: each message a trajectory through its poses at their
      ``header.stamp`` (velocities and accelerations from a smoothed derivative,
      :mod:`uuv_smc.core.smoothing`); a path whose pose stamps do not increase
      (untimed waypoints) is a :class:`~uuv_smc.core.polyline.PolylineReference`:
      the nearest point of the polyline to the measured position (cross-track error);
    * ``Odometry`` (a reference vehicle): the whole stream one trajectory through its
      poses at their stamps, with its twist (rotated to the world frame per
      ``twist_frame``) and accelerations from a smoothed derivative; its
      ``header.frame_id`` must be the measured state's.

    A message the controller would reject is skipped, so the previous one stays in force.
    Each result is a :class:`~uuv_smc.core.sampled.SampledTrajectory` (world NED).

    Parameters
    ----------
    data : uuv_smc.bag.reader.BagData
        The bag content.
    convention : str
        Frame convention of the bag.
    twist_frame : str
        Frame of an ``Odometry`` reference's twist: ``'child'`` or ``'world'``.

    Returns
    -------
    tuple
        ``(valid, rejected)``: list of ``(log_t, SampledTrajectory)`` in log-time order,
        and a list of ``'#i: reason'`` strings.

    """
    ids = _FrameIds(convention, data.odom.frame_id, data.odom.child_frame_id)
    if data.reference_type == ODOMETRY:
        return _odometry_reference(data.reference_odom, ids, twist_frame)
    decode = {TRAJECTORY: _trajectory_points, PATH: _path_points,
              POSE_STAMPED: _setpoint_points}[data.reference_type]
    valid, rejected = [], []
    for i, m in enumerate(data.trajectories):
        try:
            points, geometric = decode(m.msg, ids)
            valid.append((m.log_t, geometric or SampledTrajectory(**points)))
        except UuvSmcError as exc:
            rejected.append(f'#{i}: {exc}')
    return valid, rejected


def _trajectory_points(msg, ids):
    from uuv_smc.nodes import conversions
    arr = conversions.trajectory_to_arrays(msg, ids)
    return {k: arr[k] for k in ('t', 'p', 'q', 'v', 'w', 'a', 'alpha')}, None


def _setpoint_points(msg, ids):
    from uuv_smc.nodes import conversions
    p, q = conversions.pose_stamped_to_pose(msg, ids)
    t = [msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec]
    return {'t': t, 'p': p, 'q': q}, None


def _with_derivatives(t, p, q, v=None, w=None):
    """Trajectory points with world velocities (given or derived) and accelerations."""
    if t.size < 2:
        return {'t': t, 'p': p, 'q': q}
    if v is None:
        vel = smoothing.pose_velocities(t, p, q, window=0.0, body=False)
        v, w = vel[:, :3], vel[:, 3:]
    _, a = smoothing.smoothed_derivative(t, v, window=0.0)
    _, alpha = smoothing.smoothed_derivative(t, w, window=0.0)
    return {'t': t, 'p': p, 'q': q, 'v': v, 'w': w, 'a': a, 'alpha': alpha}


def _path_points(msg, ids):
    from uuv_smc.nodes import conversions
    p, q = conversions.path_to_poses(msg, ids)
    t = np.array([x.header.stamp.sec + 1e-9 * x.header.stamp.nanosec for x in msg.poses])
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        return None, PolylineReference(p, q)
    return _with_derivatives(t, p, smoothing.continuous_quaternions(q)), None


def _odometry_reference(ref, ids, twist_frame):
    """Return the reference vehicle as one trajectory, logged with its first message."""
    rejected = []
    if ref.frame_id != ids.world_frame:
        return [], [f'#0: reference header.frame_id is {ref.frame_id!r}, expected '
                    f'{ids.world_frame!r} (the measured state frame)']
    qn = np.linalg.norm(ref.q, axis=1)
    ok = (np.all(np.isfinite(ref.p), axis=1) & np.all(np.isfinite(ref.nu), axis=1)
          & np.isfinite(qn) & (qn >= 1e-6) & np.isfinite(ref.t))
    newest = np.maximum.accumulate(np.where(ok, ref.t, -np.inf))
    ok[1:] &= ref.t[1:] > newest[:-1]
    if np.count_nonzero(~ok):
        rejected.append(f'{int(np.count_nonzero(~ok))} reference odometry message(s) '
                        'invalid or out of order')
    if not np.any(ok):
        return [], rejected or ['#0: no valid reference odometry']
    c = ids.convention
    q_msg = ref.q[ok] / qn[ok, None]
    nu = ref.nu[ok]
    if twist_frame == 'world':
        nu = frames.world_twist_to_body(nu, q_msg)
    p = frames.world_position_to_ned(ref.p[ok], c)
    q = smoothing.continuous_quaternions(frames.quat_to_ned_frd(q_msg, c))
    nu = frames.twist_to_frd(nu, c)
    v = quat_rotate_many(q, nu[:, :3])
    w = quat_rotate_many(q, nu[:, 3:])
    traj = SampledTrajectory(**_with_derivatives(ref.t[ok], p, q, v, w))
    return [(float(ref.log_t[ok][0]), traj)], rejected


def reference_at(trajectories, t, log_t, p=None):
    """
    Sample the trajectory in force at each odometry message, as the controller does.

    Parameters
    ----------
    trajectories : list
        ``(log_t, SampledTrajectory)`` in log-time order (:func:`sampled_trajectories`);
        an untimed path (:class:`uuv_smc.core.polyline.PolylineReference`) is sampled
        at the measured positions ``p`` instead of the stamps.
    t, log_t : ndarray, shape (N,)
        Odometry stamps and log times (s).
    p : ndarray, shape (N, 3), optional
        Measured NED positions (needed by untimed paths only).

    Returns
    -------
    tuple
        ``(index, desired)``: ``index`` (N,) of the trajectory in force (the latest
        received up to the odometry message; ``-1`` before the first one) and
        ``desired``, a dict of NED arrays ``p``, ``q``, ``v``, ``w``, ``a``, ``alpha``
        of shape (N, 3)/(N, 4), sampled at the stamps, NaN where ``index < 0``.

    Notes
    -----
    A trajectory logged at the same time as an odometry message counts as received
    after it: in lockstep simulation both carry the same simulated time, and the
    odometry of a step is published (and answered) before the generator's timer for
    that time fires. Replaying recorded closed loops confirms this order.

    """
    traj_log = np.array([lt for lt, _ in trajectories])
    index = np.searchsorted(traj_log, log_t, side='left') - 1
    n = t.size
    desired = {k: np.full((n, 4 if k == 'q' else 3), np.nan)
               for k in ('p', 'q', 'v', 'w', 'a', 'alpha')}
    for k in np.unique(index[index >= 0]):
        sel = index == k
        traj = trajectories[k][1]
        if getattr(traj, 'geometric', False):
            sampled = traj.sample_many(t[sel], None if p is None else p[sel])
        else:
            sampled = traj.sample_many(t[sel])
        for key in desired:
            desired[key][sel] = np.asarray(sampled[key], dtype=float)
    return index, desired


@dataclass
class AnsweredOdometry:
    """The odometry as the controller answered it, and the reference in force (masks (N,))."""

    qn: np.ndarray        #: attitude quaternion norms
    valid: np.ndarray     #: finite values and a usable quaternion
    answered: np.ndarray  #: valid and newer than the last accepted stamp
    index: np.ndarray     #: trajectory message in force (-1 before the first)
    desired: dict         #: NED reference arrays sampled at the stamps (:func:`reference_at`)
    window: np.ndarray    #: answered, tracked and past the settle time: what is evaluated


def frame_convention(odom, convention=None):
    """
    Return the frame convention of a bag and where it comes from.

    Parameters
    ----------
    odom : uuv_smc.bag.reader.OdometrySeries
        The bag's odometry (its frame ids).
    convention : str, optional
        Given convention (``--frame-convention``); inferred from the frame ids when None.

    Returns
    -------
    tuple of str
        ``(convention, source)``.

    Raises
    ------
    FrameError
        If ``convention`` is not a known convention.

    """
    if convention is None:
        convention, source = infer_convention(odom.frame_id, odom.child_frame_id)
    else:
        source = 'given (--frame-convention)'
    return frames.check_convention(convention), source


def answered_odometry(path, odom, trajectories, settle_time, convention=None):
    """
    Select the odometry the controller answered and the samples to evaluate.

    The controller drops odometry with non-finite values or a (near) zero quaternion, and
    odometry whose stamp is not newer than the last accepted one; it station keeps until
    the first trajectory message. The evaluation window starts ``settle_time`` after the
    first tracked sample.

    Parameters
    ----------
    path : str
        The bag (for messages).
    odom : uuv_smc.bag.reader.OdometrySeries
        The recorded odometry.
    trajectories : list
        ``(log_t, SampledTrajectory)`` in log-time order (:func:`sampled_trajectories`).
    settle_time : float
        Seconds left out at the start of tracking (s).
    convention : str, optional
        Frame convention of the bag; needed when a reference is an untimed path
        (sampled at the measured positions).

    Returns
    -------
    AnsweredOdometry
        The masks, the trajectory index and the reference of every message.

    Raises
    ------
    UuvSmcError
        If no message follows the first trajectory, the settle time is invalid, or no
        tracked sample remains after it.

    """
    t = odom.t
    with np.errstate(over='ignore', invalid='ignore'):   # garbage is dropped just below
        qn = np.linalg.norm(odom.q, axis=1)
    valid = (np.all(np.isfinite(odom.p), axis=1) & np.all(np.isfinite(odom.nu), axis=1)
             & np.isfinite(qn) & (qn >= 1e-6))
    newest = np.maximum.accumulate(np.where(valid, t, -np.inf))
    answered = valid.copy()
    answered[1:] &= t[1:] > newest[:-1]
    p_ned = None
    if any(getattr(traj, 'geometric', False) for _, traj in trajectories):
        p_ned = frames.world_position_to_ned(odom.p, convention or 'enu_flu')
    index, desired = reference_at(trajectories, t, odom.log_t, p_ned)
    tracked = answered & (index >= 0)
    if not np.any(tracked):
        raise UuvSmcError(f'{path}: no odometry message after the first trajectory '
                          'message; nothing to evaluate')
    t_first = float(t[tracked][0])
    if settle_time < 0.0 or not math.isfinite(settle_time):
        raise UuvSmcError(f'settle time must be a finite value >= 0, got {settle_time}')
    window = tracked & (t >= t_first + settle_time)
    if not np.any(window):
        tracked_s = float(t[tracked][-1]) - t_first
        raise UuvSmcError(f'{path}: no tracked sample after the settle time of '
                          f'{settle_time:g} s (tracked for {tracked_s:.3g} s)')
    return AnsweredOdometry(qn=qn, valid=valid, answered=answered, index=index,
                            desired=desired, window=window)


def _ned_pose(odom, qn, sel, convention):
    """Return the NED position and NED/FRD unit attitude of the selected odometry."""
    p = frames.world_position_to_ned(odom.p[sel], convention)
    q = frames.quat_to_ned_frd(odom.q[sel] / qn[sel, None], convention)
    return p, q


def tracking_evaluation(data, run, convention, source, settle_time, rejected, label, notes):
    """
    Compute the tracking metrics over the evaluation window.

    Parameters
    ----------
    data : uuv_smc.bag.reader.BagData
        The bag content.
    run : AnsweredOdometry
        From :func:`answered_odometry`.
    convention, source : str
        Frame convention of the bag and where it comes from.
    settle_time : float
        The settle time (s), reported.
    rejected : list of str
        Trajectory messages the controller would reject (counted).
    label : str
        Column name in the table.
    notes : list of str
        Notes of the evaluation (kept by reference, later helpers append to it).

    Returns
    -------
    BagEvaluation
        Message counts and tracking metrics, the NED/FRD series of the window.

    """
    odom, window = data.odom, run.window
    t = odom.t
    p, q = _ned_pose(odom, run.qn, window, convention)
    des = {k: v[window] for k, v in run.desired.items()}
    tw = t[window]
    res = {
        'odom_messages': int(t.size),
        'trajectory_messages': len(data.trajectories),
        'trajectories_rejected': len(rejected),
        'dropped_invalid': int(np.count_nonzero(~run.valid)),
        'dropped_out_of_order': int(np.count_nonzero(run.valid & ~run.answered)),
        'before_trajectory': int(np.count_nonzero(run.answered & (run.index < 0))),
        'transient_skipped_s': float(settle_time),
        'start_time_s': float(tw[0]),
    }
    res.update(metrics.tracking_metrics(tw, p, q, des['p'], des['q']))
    return BagEvaluation(label=label, path=str(data.path), convention=convention,
                         convention_source=source, metrics=res, t=tw - tw[0], p=p, q=q,
                         p_d=des['p'], q_d=des['q'], e_p=p - des['p'],
                         e_att=metrics.attitude_errors(q, des['q']), notes=notes)


def add_wrench(ev, wrench, convention, t_window, wrench_limits=None):
    """
    Add the recorded wrench and its metrics (effort, chattering, saturation) to ``ev``.

    Parameters
    ----------
    ev : BagEvaluation
        Updated in place (``tau_t``, ``tau``, metrics, notes).
    wrench : uuv_smc.bag.reader.WrenchSeries or None
        The recorded ``cmd_wrench``.
    convention : str
        Frame convention of the bag.
    t_window : ndarray
        Stamps of the evaluated odometry (s); commands stamped inside count.
    wrench_limits : array_like, shape (6,), optional
        Per-axis limits for the time at saturation (detected when omitted).

    """
    if wrench is None:
        ev.notes.append('no cmd_wrench topic: effort, chattering and saturation not computed')
        return
    finite = np.all(np.isfinite(wrench.tau), axis=1)
    if not np.all(finite):
        ev.notes.append(f'{int(np.count_nonzero(~finite))} non-finite cmd_wrench '
                        'message(s) ignored')
    order = np.argsort(wrench.t[finite], kind='stable')
    wt = wrench.t[finite][order]
    tau = frames.wrench_to_frd(wrench.tau[finite][order], convention)
    sel = (wt >= t_window[0]) & (wt <= t_window[-1])
    if not np.any(sel):
        ev.notes.append('no cmd_wrench inside the evaluated time window')
        return
    ev.metrics.update(metrics.wrench_metrics(wt[sel], tau[sel], wrench_limits))
    ev.tau_t = wt[sel] - t_window[0]
    ev.tau = tau[sel]


def answered_wrench(wrench, odom, notes):
    """
    Stamp unstamped commands (``geometry_msgs/Wrench``) with the odometry they answer.

    Each command gets the stamp of the last odometry message received (log time) up to
    it; commands before the first odometry are dropped. Stamped commands are returned
    as they are.

    Parameters
    ----------
    wrench : uuv_smc.bag.reader.WrenchSeries or None
        The recorded commands.
    odom : uuv_smc.bag.reader.OdometrySeries
        The measured state (stamps and log times).
    notes : list of str
        Gets a note when commands were stamped.

    Returns
    -------
    uuv_smc.bag.reader.WrenchSeries or None
        Commands with ``t`` the stamp of the odometry they answer.

    """
    if wrench is None or getattr(wrench, 'stamped', True):
        return wrench
    idx = np.searchsorted(odom.log_t, wrench.log_t, side='right') - 1
    keep = idx >= 0
    notes.append(f'unstamped wrench (geometry_msgs/Wrench): each of {int(keep.sum())} '
                 'commands stamped with the last odometry received before it')
    return replace(wrench, t=odom.t[idx[keep]], log_t=wrench.log_t[keep],
                   tau=wrench.tau[keep], stamped=True)


def add_sliding(ev, surface, log_window):
    """
    Add the recorded sliding variable and its RMS to ``ev``.

    Parameters
    ----------
    ev : BagEvaluation
        Updated in place (``s_t``, ``s``, ``sliding_rms``).
    surface : uuv_smc.bag.reader.ArraySeries or None
        The controller's ``sliding_surface`` topic.
    log_window : ndarray
        Log times of the evaluated odometry (s); values logged inside count.

    """
    if surface is None:
        return
    log0, log1 = float(log_window[0]), float(log_window[-1])
    sel = (surface.log_t >= log0) & (surface.log_t <= log1)
    if np.any(sel):
        ev.s_t = surface.log_t[sel] - log0
        ev.s = surface.values[sel]
        sn = np.linalg.norm(np.nan_to_num(ev.s), axis=1)
        ev.metrics['sliding_rms'] = float(np.sqrt(np.mean(sn * sn)))


def add_replay(ev, replay, odom, run, convention, trajectories):
    """
    Replay a controller over the answered odometry and compare it with the recording.

    The replay runs over every odometry message the controller answered (the settle time
    only trims the comparison), station keeping at the first pose until the first
    trajectory as the controller does, so its states evolve as they did live.

    Parameters
    ----------
    ev : BagEvaluation
        Updated in place (``tau_replay``, ``replay_*`` metrics, a note).
    replay : callable
        ``replay(t, p, q, nu, desired, index, trajectories) -> tau (N, 6)``, NED/FRD.
    odom : uuv_smc.bag.reader.OdometrySeries
        The recorded odometry.
    run : AnsweredOdometry
        From :func:`answered_odometry`.
    convention : str
        Frame convention of the bag.
    trajectories : list
        ``(log_t, SampledTrajectory)`` the index of ``run`` refers to.

    """
    sel = run.answered
    p_run, q_run = _ned_pose(odom, run.qn, sel, convention)
    nu_run = frames.twist_to_frd(odom.nu[sel], convention)
    des_run = {k: v[sel].copy() for k, v in run.desired.items()}
    hold = run.index[sel] < 0
    if np.any(hold):
        for key in ('v', 'w', 'a', 'alpha'):
            des_run[key][hold] = 0.0
        des_run['p'][hold] = p_run[0]
        des_run['q'][hold] = q_run[0]
    tau_r = np.asarray(replay(odom.t[sel], p_run, q_run, nu_run, des_run, run.index[sel],
                              [traj for _, traj in trajectories]),
                       dtype=float)[run.window[sel]]
    ev.tau_replay = tau_r
    ev.notes.append(f'replay: {getattr(replay, "controller_type", "?")} controller from '
                    f'{getattr(replay, "source", "?")}')
    ev.metrics.update(_replay_metrics(ev, tau_r))
    ev.notes += replay_saturation_warnings(ev, replay)


def body_twist(odom, twist_frame='child'):
    """
    Return the odometry with its twist in the body (child) frame, and a note.

    Parameters
    ----------
    odom : uuv_smc.bag.reader.OdometrySeries
        The measured state.
    twist_frame : str
        ``'child'`` (nav_msgs/Odometry as specified) or ``'world'`` (uuv_simulator's and
        Plankton's ``pose_gt``: the twist in ``header.frame_id`` axes), converted by
        :func:`uuv_smc.core.frames.world_twist_to_body`.

    Returns
    -------
    tuple
        ``(odom, note)``: the same series or a copy with the converted twist; ``note`` a
        string or None.

    Raises
    ------
    FrameError
        If ``twist_frame`` is not one of :data:`uuv_smc.core.frames.TWIST_FRAMES`.

    """
    if twist_frame not in frames.TWIST_FRAMES:
        raise frames.FrameError(f'twist frame must be one of {frames.TWIST_FRAMES}, got '
                                f'{twist_frame!r}')
    if odom.twist_source != 'message':
        note = f'velocity: {odom.twist_source}'
        if twist_frame == 'world':
            note += ' (--twist-frame world does not apply: no recorded twist)'
        return odom, note
    if twist_frame == 'child':
        return odom, None
    qn = np.linalg.norm(odom.q, axis=1)
    usable = np.isfinite(qn) & (qn >= 1e-6)
    nu = odom.nu.copy()
    nu[usable] = frames.world_twist_to_body(odom.nu[usable], odom.q[usable])
    return (replace(odom, nu=nu),
            'twist read in the world frame (--twist-frame world) and rotated into the body')


def evaluate(data, convention=None, settle_time=0.0, wrench_limits=None, replay=None,
             label=None, twist_frame='child'):
    """
    Evaluate one bag.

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
        (:func:`body_twist`).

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
    path = str(data.path)
    odom, note = body_twist(data.odom, twist_frame)
    data = replace(data, odom=odom)
    convention, source = frame_convention(odom, convention)
    notes = [f'state: {data.topics.get("odom", "?")} ({odom.msgtype}); reference: '
             f'{data.topics.get("trajectory", "?")} ({data.reference_type}, '
             f'{REFERENCE_SAMPLING.get(data.reference_type, "?")})']
    if note:
        notes.append(note)
    notes += [f'warning: {w}' for w in getattr(data, 'warnings', [])]
    if len(odom.frame_ids) > 1:
        notes.append(f'odometry uses several frame id pairs: {sorted(odom.frame_ids)}')
    trajectories, rejected = sampled_trajectories(data, convention, twist_frame)
    if rejected:
        notes.append(f'{len(rejected)} trajectory message(s) rejected as the controller '
                     f'would: {"; ".join(rejected[:3])}')
    if not trajectories:
        raise UuvSmcError(f'{path}: no valid trajectory message ({rejected[0]})')
    run = answered_odometry(path, odom, trajectories, settle_time, convention)
    _check_dropped(path, run, notes)
    ev = tracking_evaluation(data, run, convention, source, settle_time, rejected,
                             label or Path(path).name, notes)
    ev.metrics.update({'state_type': odom.msgtype, 'twist_source': odom.twist_source,
                       'reference_type': data.reference_type, 'twist_frame': twist_frame})
    add_wrench(ev, answered_wrench(data.wrench, odom, ev.notes), convention,
               odom.t[run.window], wrench_limits)
    add_sliding(ev, data.sliding_surface, odom.log_t[run.window])
    if replay is not None:
        add_replay(ev, replay, odom, run, convention, trajectories)
    return ev


def _replay_metrics(ev, tau_r):
    out = {'replay_force_rms_N': float(np.sqrt(np.mean(np.sum(tau_r[:, :3] ** 2, axis=1)))),
           'replay_torque_rms_Nm': float(np.sqrt(np.mean(np.sum(tau_r[:, 3:] ** 2, axis=1))))}
    out.update({f'replay_{k}': v for k, v in metrics.chattering_index(tau_r).items()
                if k == 'chattering'})
    if ev.tau is not None and ev.tau.shape[0] > 0:
        # Align the recorded wrench with the odometry samples by stamp (they carry the
        # stamp of the odometry they answer); unmatched samples are ignored.
        idx = np.searchsorted(ev.tau_t, ev.t)
        idx = np.clip(idx, 0, ev.tau_t.size - 1)
        match = np.abs(ev.tau_t[idx] - ev.t) < 1e-6
        if np.any(match):
            d = tau_r[match] - ev.tau[idx[match]]
            out['replay_force_rms_diff_N'] = float(
                np.sqrt(np.mean(np.sum(d[:, :3] ** 2, axis=1))))
            out['replay_torque_rms_diff_Nm'] = float(
                np.sqrt(np.mean(np.sum(d[:, 3:] ** 2, axis=1))))
            out['replay_matched'] = int(np.count_nonzero(match))
    return out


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
#: are shuffled or merged, and a score on the rest would describe another run.
MAX_OUT_OF_ORDER = 0.1
#: ... and more than this many (a few late messages in a short bag are only warned about).
MIN_OUT_OF_ORDER = 10


def _check_dropped(path, run, notes):
    """Warn about dropped odometry; refuse a bag whose stamps are mostly out of order."""
    n = run.valid.size
    invalid = int(np.count_nonzero(~run.valid))
    late = int(np.count_nonzero(run.valid & ~run.answered))
    if late > max(MAX_OUT_OF_ORDER * n, MIN_OUT_OF_ORDER):
        raise UuvSmcError(
            f'{path}: {late} of {n} odometry messages have a stamp not newer than an '
            f'earlier one (shuffled or merged recording?); not evaluated')
    if invalid or late:
        notes.append(f'warning: {invalid} invalid and {late} out-of-order odometry '
                     f'message(s) of {n} dropped as the controller would')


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


# --------------------------------------------------------------------------- replay


class Replay:
    """
    The controller core run offline over recorded odometry (shadow mode).

    Built from a ``smc_controller`` parameters file by the node's builder
    (:func:`uuv_smc.core.builder.build_controller`: ``controller_type``, the gains
    ``smc.*`` or ``pid.*``, the nominal model of ``vehicle_config`` with the
    ``vehicle.*`` overrides, and the wrench limits of that vehicle's thrusters). Call it
    with NED/FRD arrays; the integral states are reset when a new trajectory message
    jumps away from the reference in force, by the node's rule
    (:func:`uuv_smc.core.state.reference_continues`).

    Parameters
    ----------
    params_path : str or os.PathLike
        The parameters file.
    controller_type : str, optional
        Overrides the file's ``controller_type`` (``-p controller_type:=pid``).

    """

    def __init__(self, params_path, controller_type=None):
        from uuv_smc.core.control.builder import build_controller
        built = build_controller(read_ros_params(params_path), controller_type)
        self.controller_type = built.controller_type
        self.vehicle = built.vehicle
        self.wrench_limits = built.wrench_limits
        self.controller = built.controller
        self.source = str(params_path)

    def __call__(self, t, p, q, nu, desired, index, trajectories=()):
        """
        Return the wrench the controller commands at each sample, (N, 6) FRD.

        Parameters
        ----------
        t : ndarray, shape (N,)
            Odometry stamps (s), increasing.
        p, q, nu : ndarray
            NED position, NED/FRD attitude and FRD twist, (N, 3), (N, 4), (N, 6).
        desired : dict
            NED arrays ``p``, ``q``, ``v``, ``w``, ``a``, ``alpha`` at the samples.
        index : ndarray, shape (N,)
            Trajectory message in force (``-1``: station keeping).
        trajectories : sequence of SampledTrajectory
            The messages ``index`` refers to; at a change, the new one is compared with
            the reference in force at the previous stamp (without them every change
            resets the integral states).

        """
        from uuv_smc.core.geometry.state import DesiredState
        from uuv_smc.core.geometry.state import reference_continues
        ctrl = self.controller
        ctrl.reset()
        n = t.size
        tau = np.empty((n, 6))
        last_t = None
        last_index = None
        last_des = None
        keys = ('p', 'q', 'v', 'w', 'a', 'alpha')
        for k in range(n):
            des = DesiredState(*(desired[key][k] for key in keys))
            if last_index is not None and index[k] != last_index:
                new = trajectories[index[k]] if index[k] < len(trajectories) else None
                # an untimed path cannot be sampled in time: a new one resets
                if new is None or getattr(new, 'geometric', False) or not \
                        reference_continues(last_des, new, last_t):
                    ctrl.reset_integral()
            last_index = index[k]
            last_des = des
            dt = 0.0 if last_t is None else t[k] - last_t
            last_t = t[k]
            tau[k] = ctrl.update(t[k], p[k], q[k], nu[k], des, dt).tau
        return tau


def load_replay(params_path, controller_type=None):
    """
    Build the offline replay of a controller from a ROS parameters file.

    Parameters
    ----------
    params_path : str or os.PathLike
        A ``--params-file`` of ``smc_controller`` (``<node>: ros__parameters: ...``)
        naming ``controller_type``, the gains and ``vehicle_config`` (nominal model).
    controller_type : str, optional
        Replay this controller type instead of the file's.

    Returns
    -------
    Replay
        ``replay(t, p, q, nu, desired, index) -> tau (N, 6)``, NED/FRD arrays.

    Raises
    ------
    UuvSmcError
        If the file, the vehicle or a gain is invalid (the message names it).

    """
    return Replay(params_path, controller_type)


# --------------------------------------------------------------------------- CLI

def _parser():
    parser = argparse.ArgumentParser(
        prog='evaluate_bag', formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Evaluate rosbag2 recordings of uuv_smc runs: tracking metrics (table '
                    'and JSON), plots, and an offline replay of a controller.',
        epilog=EPILOG)
    parser.add_argument('bags', nargs='+', metavar='BAG', help='rosbag2 directories')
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
                             "setpoints or another Odometry; default: basename 'trajectory'")
    parser.add_argument('--wrench-topic', metavar='TOPIC',
                        help='commanded WrenchStamped, or Wrench (stamped with the odometry '
                             "it answers); default: basename 'cmd_wrench'")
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
    limits = args.wrench_limits
    if limits is None and replay is not None and replay.wrench_limits is not None:
        limits = replay.wrench_limits     # the replayed vehicle's thruster limits
    evaluations, failed = _evaluate_bags(args, replay, limits)
    if evaluations and _write_outputs(args, evaluations):
        return 1
    return 1 if failed else 0


def _evaluate_bags(args, replay, limits):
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
                            wrench_topic=args.wrench_topic, velocity_window=args.velocity_window)
            evaluations.append(evaluate(
                data, convention=args.frame_convention, settle_time=args.settle_time,
                wrench_limits=limits, replay=replay, label=label, twist_frame=args.twist_frame))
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
