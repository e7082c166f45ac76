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
Decoders of serialized (CDR) messages into numpy arrays, by message type.

Odometry, poses, wrench and ``Float64MultiArray`` messages are decoded straight from their
CDR bytes with numpy (the fast paths, checked against rosbags' deserializer in the tests);
big-endian data and other layouts, and every other type, with the ROS 2 Jazzy type store
(:func:`uuv_smc.bag.topics.typestore`). Each decoder takes a list of serialized messages
(one chunk of :func:`uuv_smc.bag.reader.read_bag`) and returns arrays in the frame
convention of the messages; :func:`decoders` picks them by the types of the topics.
"""

from dataclasses import dataclass
import struct

import numpy as np

from uuv_smc.bag.topics import FLOAT_ARRAY
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import PATH
from uuv_smc.bag.topics import POSE_COVARIANCE
from uuv_smc.bag.topics import POSE_STAMPED
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.topics import WRENCH
from uuv_smc.bag.topics import WRENCH_PLAIN


@dataclass
class TrajectoryMessage:
    """One trajectory message as recorded (decoded per the contract by the evaluator)."""

    log_t: float             #: receive (log) time (s)
    t0: float                #: header stamp (s)
    frame_id: str            #: header.frame_id
    points: int              #: number of points
    msg: object              #: the deserialized message (rosbags dataclass)


def _stamp(stamp):
    return stamp.sec + 1e-9 * stamp.nanosec


# Odometry fast path. CDR (little endian, 4-byte encapsulation header, alignment relative
# to the end of that header): stamp (int32 sec, uint32 nanosec), frame_id (uint32 length
# incl. NUL, chars), child_frame_id (aligned 4), then 85 float64 (aligned 8): position,
# orientation (x, y, z, w), 36 covariance, linear, angular, 36 covariance. The doubles
# end the message, so they start at ``len(raw) - 680`` whatever the frame ids are.
_ODOM_DOUBLES = 85
_ODOM_TAIL = 8 * _ODOM_DOUBLES


def _odom_frames(raw):
    """Return ``(frame_id, child_frame_id)`` of one serialized odometry message."""
    (n1,) = struct.unpack_from('<I', raw, 12)
    frame = bytes(raw[16:16 + n1 - 1]).decode()
    o = 16 + n1
    o += (-(o - 4)) % 4
    (n2,) = struct.unpack_from('<I', raw, o)
    child = bytes(raw[o + 4:o + 3 + n2]).decode()
    if o + 4 + n2 > len(raw) - _ODOM_TAIL:
        raise ValueError('malformed odometry message (frame ids overrun the pose)')
    return frame, child


def read_odometry_fast(raws):
    """
    Decode serialized odometry messages with numpy.

    Equivalent to deserializing each message with rosbags and copying the fields (checked
    in the tests), several times faster.

    Returns
    -------
    tuple
        ``(stamps (N,), p (N, 3), q (N, 4) [w, x, y, z], nu (N, 6), frames)`` with
        ``frames`` a dict whose keys are the ``(frame_id, child_frame_id)`` pairs seen,
        in order of first appearance.

    """
    buf, starts, lengths, stride = _concat(raws)
    frames = _fast_frames(raws, buf, starts, lengths, 24, _ODOM_TAIL, 'odometry',
                          lambda raw, length: _odom_frames(raw))
    first = starts + lengths - _ODOM_TAIL
    pose = _gather(buf, first, '<f8', 7, stride)            # position, orientation xyzw
    twist = _gather(buf, first + 8 * 43, '<f8', 6, stride)  # linear, angular
    return (_stamps(buf, starts, stride), pose[:, 0:3], pose[:, [6, 3, 4, 5]], twist,
            frames)


class _BigEndian(ValueError):
    """Serialized data the fast path does not handle (big-endian CDR)."""


def _fast_frames(raws, buf, starts, lengths, head, tail, what, frames_of):
    """
    Check serialized messages for the fast path and collect their frame ids.

    Every message must be at least ``head + tail`` bytes and little-endian CDR (else
    ValueError / :class:`_BigEndian`); ``frames_of(raw, length)`` reads the frame ids of
    a message whose bytes before the ``tail`` data differ from the previous one's.
    Returns a dict of the frame ids seen, in order of first appearance.
    """
    if np.any(lengths < head + tail):
        raise ValueError(f'truncated {what} message')
    if np.any(buf[starts + 1] != 1):
        raise _BigEndian(f'{what} is not little-endian CDR')
    frames = {}
    last = None
    for raw, length in zip(raws, lengths.tolist()):
        header = bytes(raw[12:length - tail])
        if header != last:
            frames.setdefault(frames_of(raw, length))
            last = header
    return frames


def read_odometry_slow(raws):
    """Decode odometry with rosbags, message by message (any CDR flavour)."""
    ts = typestore()
    n = len(raws)
    rows = np.empty((n, 14))
    frames = {}
    for i, raw in enumerate(raws):
        m = ts.deserialize_cdr(raw, ODOMETRY)
        pp, o = m.pose.pose.position, m.pose.pose.orientation
        lv, av = m.twist.twist.linear, m.twist.twist.angular
        rows[i] = (_stamp(m.header.stamp), pp.x, pp.y, pp.z, o.w, o.x, o.y, o.z,
                   lv.x, lv.y, lv.z, av.x, av.y, av.z)
        frames.setdefault((m.header.frame_id, m.child_frame_id))
    return rows[:, 0], rows[:, 1:4], rows[:, 4:8], rows[:, 8:14], frames


def _concat(raws):
    """Return ``(buffer, starts, lengths, stride)`` of messages joined in one array."""
    n = len(raws)
    lengths = np.fromiter((len(r) for r in raws), dtype=np.int64, count=n)
    starts = np.zeros(n, dtype=np.int64)
    if n > 1:
        np.cumsum(lengths[:-1], out=starts[1:])
    stride = int(lengths[0]) if n and np.all(lengths == lengths[0]) else None
    return np.frombuffer(b''.join(raws), dtype=np.uint8), starts, lengths, stride


def _gather(buf, offsets, dtype, count, stride=None):
    """
    Read ``count`` consecutive values of ``dtype`` at each byte offset, (N, count).

    With ``stride`` (all messages the same length, laid out back to back) the offsets
    form a regular grid and the values are read through a strided view; otherwise by
    fancy indexing in chunks that bound the temporary index arrays.
    """
    size = np.dtype(dtype).itemsize
    width = size * count
    n = offsets.size
    if n == 0:
        return np.zeros((0, count), dtype=dtype)
    if stride is not None and n > 1 and np.all(np.diff(offsets) == stride):
        view = np.lib.stride_tricks.as_strided(
            buf[offsets[0]:], shape=(n, width), strides=(stride, 1), writeable=False)
        return np.ascontiguousarray(view).view(dtype).reshape(n, count)
    out = np.empty((n, width), dtype=np.uint8)
    cols = np.arange(width, dtype=np.int64)[None, :]
    chunk = max(1, 2_000_000 // max(width, 1))
    for i in range(0, n, chunk):
        out[i:i + chunk] = buf[offsets[i:i + chunk, None] + cols]
    return out.view(dtype).reshape(n, count)


def _stamps(buf, starts, stride):
    sec = _gather(buf, starts + 4, '<i4', 1, stride)[:, 0]
    nsec = _gather(buf, starts + 8, '<u4', 1, stride)[:, 0]
    return sec + 1e-9 * nsec


def _read_wrench_fast(raws):
    """
    Decode ``WrenchStamped`` messages with numpy: the 6 doubles end the message.

    Layout: stamp, frame_id (uint32 length, chars), then force and torque (aligned 8).
    """
    buf, starts, lengths, stride = _concat(raws)
    frames = _fast_frames(raws, buf, starts, lengths, 16, 48, 'wrench',
                          lambda raw, length: _header_frame(raw, length, 48))
    tau = _gather(buf, starts + lengths - 48, '<f8', 6, stride)
    return _stamps(buf, starts, stride), tau, frames


def _read_wrench_slow(raws):
    ts = typestore()
    n = len(raws)
    t = np.empty(n)
    tau = np.empty((n, 6))
    frames = {}
    for i, raw in enumerate(raws):
        m = ts.deserialize_cdr(raw, WRENCH)
        t[i] = _stamp(m.header.stamp)
        f, k = m.wrench.force, m.wrench.torque
        tau[i] = (f.x, f.y, f.z, k.x, k.y, k.z)
        frames.setdefault(m.header.frame_id)
    return t, tau, frames


def read_wrench(raws):
    """Decode ``WrenchStamped`` messages: ``(stamps, tau (N, 6), frames)``."""
    try:
        return _read_wrench_fast(raws)
    except _BigEndian:
        return _read_wrench_slow(raws)


def _read_plain_wrench(raws):
    """
    Decode ``geometry_msgs/Wrench`` (no header): 6 doubles after the encapsulation.

    Returns ``(NaN stamps, tau, {'': None})`` in the shape of :func:`read_wrench`.
    """
    ts = typestore()
    tau = np.empty((len(raws), 6))
    for i, raw in enumerate(raws):
        if len(raw) == 52 and raw[1] == 1:
            tau[i] = np.frombuffer(bytes(raw[4:52]), dtype='<f8')
        else:
            m = ts.deserialize_cdr(raw, WRENCH_PLAIN)
            tau[i] = (m.force.x, m.force.y, m.force.z, m.torque.x, m.torque.y, m.torque.z)
    return np.full(len(raws), np.nan), tau, {'': None}


def _header_frame(raw, length, tail):
    """Return ``header.frame_id`` of a stamped message whose last ``tail`` bytes are data."""
    (n1,) = struct.unpack_from('<I', raw, 12)
    if n1 < 1 or 16 + n1 > length - tail:
        raise ValueError('malformed message (frame id overruns the data)')
    return bytes(raw[16:16 + n1 - 1]).decode()


#: Doubles that end a serialized pose message: the pose (position, orientation xyzw),
#: then for PoseWithCovarianceStamped its 36 covariance values.
_POSE_DOUBLES = {POSE_STAMPED: 7, POSE_COVARIANCE: 43}


def read_pose_fast(raws, msgtype):
    """
    Decode ``PoseStamped`` / ``PoseWithCovarianceStamped`` messages with numpy.

    Layout: stamp, frame_id, then the doubles of :data:`_POSE_DOUBLES` (aligned 8), which
    end the message. Returns ``(stamps, p, q [w, x, y, z], frames)``, ``frames`` a dict of
    the ``(frame_id, '')`` pairs seen.
    """
    tail = 8 * _POSE_DOUBLES[msgtype]
    buf, starts, lengths, stride = _concat(raws)
    frames = _fast_frames(raws, buf, starts, lengths, 16, tail, 'pose',
                          lambda raw, length: (_header_frame(raw, length, tail), ''))
    pose = _gather(buf, starts + lengths - tail, '<f8', 7, stride)
    return _stamps(buf, starts, stride), pose[:, 0:3], pose[:, [6, 3, 4, 5]], frames


def read_pose_slow(raws, msgtype):
    """Decode pose messages with rosbags, as :func:`read_pose_fast` (any CDR flavour)."""
    ts = typestore()
    rows = np.empty((len(raws), 8))
    frames = {}
    for i, raw in enumerate(raws):
        m = ts.deserialize_cdr(raw, msgtype)
        pose = m.pose.pose if msgtype == POSE_COVARIANCE else m.pose
        pp, o = pose.position, pose.orientation
        rows[i] = (_stamp(m.header.stamp), pp.x, pp.y, pp.z, o.w, o.x, o.y, o.z)
        frames.setdefault((m.header.frame_id, ''))
    return rows[:, 0], rows[:, 1:4], rows[:, 4:8], frames


def _pose_decoder(msgtype):
    """Return a decoder of pose messages giving the odometry decoders' tuple (nu NaN)."""
    def decode(raws):
        try:
            t, p, q, frames = read_pose_fast(raws, msgtype)
        except _BigEndian:
            t, p, q, frames = read_pose_slow(raws, msgtype)
        return t, p, q, np.full((t.size, 6), np.nan), frames
    return decode


def read_trajectory(raw, log_t, msgtype=TRAJECTORY):
    """Deserialize one reference message (trajectory, Path, PoseStamped or with covariance)."""
    m = typestore().deserialize_cdr(raw, msgtype)
    points = {TRAJECTORY: 'points', PATH: 'poses'}.get(msgtype)
    return TrajectoryMessage(log_t=log_t, t0=_stamp(m.header.stamp),
                             frame_id=m.header.frame_id,
                             points=len(getattr(m, points)) if points else 1, msg=m)


def read_arrays_fast(raws):
    """
    Decode ``Float64MultiArray`` messages with an empty layout and equal sizes (numpy).

    Layout then: dim count 0 (uint32), data_offset (uint32), data count k (uint32),
    padding to 8, k doubles: ``20 + 8 k`` bytes. Returns None when another layout is met.
    """
    buf, starts, lengths, stride = _concat(raws)
    if np.any(lengths < 20) or np.any(buf[starts + 1] != 1):
        return None
    dims = _gather(buf, starts + 4, '<u4', 1, stride)[:, 0]
    count = _gather(buf, starts + 12, '<u4', 1, stride)[:, 0].astype(np.int64)
    if np.any(dims != 0) or np.any(lengths != 20 + 8 * count) or np.any(count != count[0]):
        return None
    if count[0] == 0:
        return np.zeros((len(raws), 0))
    return _gather(buf, starts + 20, '<f8', int(count[0]), stride)


def read_arrays(raws):
    """Decode ``Float64MultiArray`` messages into rows (NaN-padded to the widest)."""
    fast = read_arrays_fast(raws)
    if fast is not None:
        return fast
    ts = typestore()
    rows = [ts.deserialize_cdr(raw, FLOAT_ARRAY).data for raw in raws]
    width = max((r.size for r in rows), default=0)
    values = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        values[i, :r.size] = r
    return values


def _odometry(raws):
    """Decode odometry messages, fast path first."""
    try:
        return read_odometry_fast(raws)
    except _BigEndian:
        return read_odometry_slow(raws)


def decoders(types):
    """Return the decoder of each stream's messages, by the type of its topic."""
    out = {'cmd_wrench': read_wrench, 'sliding_surface': read_arrays,
           'tracking_error': read_arrays, 'thruster_cmd': read_arrays}
    for role in ('odom', 'trajectory'):       # an Odometry reference is a stream too
        if types.get(role) == ODOMETRY:
            out[role] = _odometry
    if types.get('odom') in _POSE_DOUBLES:
        out['odom'] = _pose_decoder(types['odom'])
    if types.get('cmd_wrench') == WRENCH_PLAIN:
        out['cmd_wrench'] = _read_plain_wrench
    return out
