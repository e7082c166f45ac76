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
The input adapter of the offline tools: a read bag converted once into the core's arrays.

:func:`recorded_run` takes the :class:`~uuv_smc.bag.reader.BagData` of
:func:`~uuv_smc.bag.reader.read_bag` (arrays and messages in the frame convention of the
recording) and the frame options (``--frame-convention``, ``--twist-frame``) and returns
a :class:`~uuv_smc.core.evaluation.recorded.RecordedRun`: world NED / body FRD arrays of
the odometry, the command and the sliding variable, and the reference messages decoded
into the trajectories the controller would have in force. Every conversion of
:mod:`uuv_smc.core.geometry.frames` on the way from a bag to the evaluation happens here; the
evaluation (:mod:`uuv_smc.core.evaluation`) only computes.

It lives with the tools, not in :mod:`uuv_smc.bag`, because the reference messages are
decoded by the nodes' own converters (:mod:`uuv_smc.nodes.conversions`, the contract's
checks included), so the evaluator reads them exactly as the controller does, and the
bag layer may not import the nodes.
"""

from dataclasses import replace

import numpy as np

from uuv_smc.bag.topics import NO_REFERENCE
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import PATH
from uuv_smc.bag.topics import POSE_COVARIANCE
from uuv_smc.bag.topics import POSE_STAMPED
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.velocity import MEASURED
from uuv_smc.core import smoothing
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.evaluation.answered import MIN_QUAT_NORM
from uuv_smc.core.evaluation.recorded import CommandSeries
from uuv_smc.core.evaluation.recorded import RecordedRun
from uuv_smc.core.evaluation.reference import points_with_derivatives
from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry.rotations_batch import quat_rotate_many
from uuv_smc.core.trajectory.polyline import PolylineReference
from uuv_smc.core.trajectory.sampled import SampledTrajectory

#: How each reference type is sampled at the odometry stamps (said in the report).
REFERENCE_SAMPLING = {
    TRAJECTORY: 'latest message in force, interpolated at the odometry stamp',
    PATH: 'latest path in force, interpolated between its pose stamps; untimed: the '
          'nearest point of the polyline (cross-track error)',
    POSE_STAMPED: 'latest setpoint held until the next',
    POSE_COVARIANCE: 'latest setpoint held until the next (covariance ignored)',
    ODOMETRY: 'reference vehicle interpolated at the odometry stamp',
    NO_REFERENCE: 'the first valid pose of the state held, zero velocity (the '
                  "controller's no-trajectory rule)",
}

#: Offset between the header stamps and the record (log) times above which the report
#: says it (s): a bag recorded on another clock, replayed, or with simulated time.
TIME_OFFSET_NOTE = 1.0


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
        :func:`uuv_smc.core.geometry.frames.world_twist_to_body`.

    Returns
    -------
    tuple
        ``(odom, note)``: the same series or a copy with the converted twist; ``note`` a
        string or None.

    Raises
    ------
    FrameError
        If ``twist_frame`` is not one of :data:`uuv_smc.core.geometry.frames.TWIST_FRAMES`.

    """
    if twist_frame not in frames.TWIST_FRAMES:
        raise frames.FrameError(f'twist frame must be one of {frames.TWIST_FRAMES}, got '
                                f'{twist_frame!r}')
    measured = odom.twist_source.startswith(MEASURED)
    if odom.twist_source != 'message' and not measured:
        note = f'velocity: {odom.twist_source}'
        if twist_frame == 'world':
            note += ' (--twist-frame world does not apply: no recorded twist)'
        return odom, note
    note = f'velocity: {odom.twist_source}' if measured else None
    if twist_frame == 'child':
        return odom, note
    qn = np.linalg.norm(odom.q, axis=1)
    usable = np.isfinite(qn) & (qn >= MIN_QUAT_NORM)
    nu = odom.nu.copy()
    nu[usable] = frames.world_twist_to_body(odom.nu[usable], odom.q[usable])
    rotated = 'twist read in the world frame (--twist-frame world) and rotated into the body'
    return replace(odom, nu=nu), f'{note}; {rotated}' if note else rotated


def ned_odometry(odom, convention):
    """
    Convert recorded odometry (body twist) to NED/FRD arrays.

    Parameters
    ----------
    odom : uuv_smc.bag.reader.OdometrySeries
        The measured state, its twist in the body frame (:func:`body_twist`).
    convention : str
        Frame convention of the bag.

    Returns
    -------
    tuple
        ``(p, q, nu, q_norm)``: NED position (N, 3), NED/FRD unit attitude (N, 4; NaN
        where the recorded quaternion is unusable), FRD twist (N, 6), and the norms of
        the recorded quaternions (N,).

    """
    with np.errstate(over='ignore', invalid='ignore'):   # garbage is dropped later
        qn = np.linalg.norm(odom.q, axis=1)
    usable = np.isfinite(qn) & (qn >= MIN_QUAT_NORM)
    q = np.full(odom.q.shape, np.nan)
    q[usable] = frames.quat_to_ned_frd(odom.q[usable] / qn[usable, None], convention)
    return (frames.world_position_to_ned(odom.p, convention), q,
            frames.twist_to_frd(odom.nu, convention), qn)


def frd_commands(wrench, convention):
    """
    Convert a recorded ``cmd_wrench`` to the FRD body frame.

    Parameters
    ----------
    wrench : uuv_smc.bag.reader.WrenchSeries
        The recorded commands, body frame of the messages.
    convention : str
        Frame convention of the bag.

    Returns
    -------
    uuv_smc.core.evaluation.recorded.CommandSeries
        The same stamps, the wrench in FRD.

    """
    return CommandSeries(t=wrench.t, log_t=wrench.log_t,
                         tau=frames.wrench_to_frd(wrench.tau, convention),
                         stamped=getattr(wrench, 'stamped', True))


def recorded_run(data, convention=None, twist_frame='child'):
    """
    Convert a read bag into the NED/FRD arrays the evaluation takes.

    Parameters
    ----------
    data : uuv_smc.bag.reader.BagData
        From :func:`uuv_smc.bag.reader.read_bag`.
    convention : str, optional
        ``'enu_flu'`` or ``'ned_frd'``; inferred from the odometry frame ids when omitted.
    twist_frame : str
        Frame of the recorded odometry twist, ``'child'`` or ``'world'``
        (:func:`body_twist`).

    Returns
    -------
    uuv_smc.core.evaluation.recorded.RecordedRun
        The run in the core's frames, with notes on the input (streams, conversions,
        damaged storage, rejected reference messages).

    Raises
    ------
    FrameError
        If ``convention`` or ``twist_frame`` is unknown.

    """
    odom, note = body_twist(data.odom, twist_frame)
    data = replace(data, odom=odom)
    convention, source = frame_convention(odom, convention)
    reference = data.topics.get('trajectory', '?')
    if data.reference_type == NO_REFERENCE:
        reference = 'none (--trajectory-topic none)'
    notes = [f'state: {data.topics.get("odom", "?")} ({odom.msgtype}); reference: '
             f'{reference} ({data.reference_type}, '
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
    p, q, nu, qn = ned_odometry(odom, convention)
    if data.reference_type == NO_REFERENCE:
        trajectories = held_first_pose(odom.t, odom.log_t, p, q, nu)
    offset, time_note = time_base(odom.t, odom.log_t)
    notes.append(time_note)
    run = RecordedRun(
        path=str(data.path), convention=convention, convention_source=source, t=odom.t,
        log_t=odom.log_t, p=p, q=q, nu=nu, q_norm=qn, trajectories=trajectories,
        rejected=rejected, trajectory_messages=len(data.trajectories), notes=notes,
        info={'state_type': odom.msgtype, 'twist_source': odom.twist_source,
              'reference_type': data.reference_type, 'twist_frame': twist_frame,
              'time_base': 'header', 'header_to_record_offset_s': offset})
    if data.wrench is not None:
        run.wrench = frd_commands(data.wrench, convention)
    if data.sliding_surface is not None:
        run.sliding_log_t = data.sliding_surface.log_t
        run.sliding = data.sliding_surface.values
    return run


def time_base(t, log_t):
    """
    Return the offset of the record (log) times from the header stamps, and the note.

    The metrics use the header stamps (the controller's time); the offset (median of
    ``log_t - t``) is named in the note when it exceeds :data:`TIME_OFFSET_NOTE`.

    Parameters
    ----------
    t, log_t : ndarray, shape (N,)
        Header stamps and record times of the state (s).

    Returns
    -------
    tuple
        ``(offset_s, note)``: the median offset (NaN without a finite pair) and the note.

    """
    diff = np.asarray(log_t, float) - np.asarray(t, float)
    diff = diff[np.isfinite(diff)]
    offset = float(np.median(diff)) if diff.size else float('nan')
    note = 'time base: header stamps (the record times only order the messages)'
    if abs(offset) > TIME_OFFSET_NOTE:
        note += (f'; the record (log) times are {offset:+.6g} s from them (median; another '
                 'clock, a replayed or simulated-time recording)')
    return offset, note


def held_first_pose(t, log_t, p, q, nu):
    """
    Return the reference of a run without one: its first valid pose held.

    The controller's no-trajectory rule: it station keeps at the first pose it receives
    (zero velocity and acceleration). That is the first sample the evaluation accepts
    (finite stamp, position and twist, usable attitude), in force from that sample on.

    Parameters
    ----------
    t, log_t : ndarray, shape (N,)
        Stamps and record times (s).
    p, q, nu : ndarray
        NED position (N, 3), NED/FRD attitude (N, 4; NaN where unusable), FRD twist (N, 6).

    Returns
    -------
    list
        ``[(log_t, SampledTrajectory)]`` of one point, or ``[]`` when no sample is valid.

    """
    ok = (np.isfinite(t) & np.all(np.isfinite(p), axis=1) & np.all(np.isfinite(q), axis=1)
          & np.all(np.isfinite(nu), axis=1))
    if not np.any(ok):
        return []
    i = int(np.flatnonzero(ok)[0])
    # in force for that sample itself: a reference counts from strictly before a sample
    since = float(np.nextafter(log_t[i], -np.inf))
    return [(since, SampledTrajectory(t=t[i:i + 1], p=p[i:i + 1], q=q[i:i + 1]))]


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
    * ``PoseStamped`` setpoints (``goal_pose``-like), or ``PoseWithCovarianceStamped``
      (an estimate as the reference; the covariance is ignored): each message a
      one-point trajectory, i.e. the pose held (zero velocity) until the next message;
    * ``nav_msgs/Path``: each message a trajectory through its poses at their
      ``header.stamp`` (velocities and accelerations from a smoothed derivative,
      :mod:`uuv_smc.core.smoothing`); a path whose pose stamps do not increase
      (untimed waypoints) is a :class:`~uuv_smc.core.trajectory.polyline.PolylineReference`:
      the nearest point of the polyline to the measured position (cross-track error);
    * ``Odometry`` (a reference vehicle): the whole stream one trajectory through its
      poses at their stamps, with its twist (rotated to the world frame per
      ``twist_frame``) and accelerations from a smoothed derivative; its
      ``header.frame_id`` must be the measured state's.

    A message the controller would reject is skipped, so the previous one stays in force.
    Each result is a :class:`~uuv_smc.core.trajectory.sampled.SampledTrajectory` (world NED).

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
    if data.reference_type == NO_REFERENCE:
        return [], []             # recorded_run holds the first pose (held_first_pose)
    if data.reference_type == ODOMETRY:
        return _odometry_reference(data.reference_odom, ids, twist_frame)
    decode = {TRAJECTORY: _trajectory_points, PATH: _path_points,
              POSE_STAMPED: _setpoint_points,
              POSE_COVARIANCE: _covariance_setpoint_points}[data.reference_type]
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


def _covariance_setpoint_points(msg, ids):
    # a PoseWithCovarianceStamped is a PoseStamped whose pose sits one level deeper
    return _setpoint_points(replace(msg, pose=msg.pose.pose), ids)


def _path_points(msg, ids):
    from uuv_smc.nodes import conversions
    p, q = conversions.path_to_poses(msg, ids)
    t = np.array([x.header.stamp.sec + 1e-9 * x.header.stamp.nanosec for x in msg.poses])
    if t.size > 1 and not np.all(np.diff(t) > 0.0):
        return None, PolylineReference(p, q)
    return points_with_derivatives(t, p, smoothing.continuous_quaternions(q)), None


def _odometry_reference(ref, ids, twist_frame):
    """Return the reference vehicle as one trajectory, logged with its first message."""
    rejected = []
    if ref.frame_id != ids.world_frame:
        return [], [f'#0: reference header.frame_id is {ref.frame_id!r}, expected '
                    f'{ids.world_frame!r} (the measured state frame)']
    qn = np.linalg.norm(ref.q, axis=1)
    ok = (np.all(np.isfinite(ref.p), axis=1) & np.all(np.isfinite(ref.nu), axis=1)
          & np.isfinite(qn) & (qn >= MIN_QUAT_NORM) & np.isfinite(ref.t))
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
    traj = SampledTrajectory(**points_with_derivatives(ref.t[ok], p, q, v, w))
    return [(float(ref.log_t[ok][0]), traj)], rejected
