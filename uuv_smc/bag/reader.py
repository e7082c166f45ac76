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
Read rosbag2 directories with ``rosbags`` (no ROS install needed).

:func:`read_bag` finds each stream by the topic the caller names (exact full name
first, then as a suffix: ``odometry/filtered`` matches ``/bluerov2/odometry/filtered``)
or, unnamed, by the contract's basename (``/bluerov2/odom`` matches ``odom``),
deserializes only those, and returns typed numpy arrays in the frame convention of the
messages (conversion to NED/FRD is the evaluator's job). The measured state may be
``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped`` or ``PoseWithCovarianceStamped``
(the twist then from a smoothed derivative of the poses); the reference any type of
:data:`uuv_smc.bag.topics.STREAM_TYPES`. Odometry, poses, wrench and
``Float64MultiArray`` messages are decoded straight from their CDR bytes with numpy (the
fast path, checked against rosbags' deserializer in the tests); everything else with the
ROS 2 Jazzy type store, so bags without stored message definitions (sqlite3 bags of
Humble, any distribution's standard types) read the same.
"""

from dataclasses import dataclass
from dataclasses import field
from pathlib import Path
import struct

import numpy as np

from uuv_smc.bag import integrity
from uuv_smc.bag.topics import check_not_taken
from uuv_smc.bag.topics import FLOAT_ARRAY
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import PATH
from uuv_smc.bag.topics import POSE_COVARIANCE
from uuv_smc.bag.topics import POSE_STAMPED
from uuv_smc.bag.topics import STREAM_TYPES
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.topics import WRENCH
from uuv_smc.bag.topics import WRENCH_PLAIN
from uuv_smc.core.errors import BagError
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.smoothing import DEFAULT_WINDOW
from uuv_smc.core.smoothing import pose_velocities


@dataclass
class OdometrySeries:
    """Odometry arrays in the convention of the messages (one row per message)."""

    t: np.ndarray            #: (N,) header stamps (s)
    log_t: np.ndarray        #: (N,) receive (log) times (s)
    p: np.ndarray            #: (N, 3) position (m)
    q: np.ndarray            #: (N, 4) attitude [w, x, y, z]
    nu: np.ndarray           #: (N, 6) body twist [v; omega]
    frame_id: str = ''
    child_frame_id: str = ''
    frame_ids: list = field(default_factory=list)  #: (frame_id, child) pairs, first first
    msgtype: str = ODOMETRY  #: message type of the topic
    #: where ``nu`` comes from: ``'message'`` (the odometry twist, as recorded) or a
    #: description of the smoothed pose derivative (pose messages)
    twist_source: str = 'message'


@dataclass
class TrajectoryMessage:
    """One trajectory message as recorded (decoded per the contract by the evaluator)."""

    log_t: float             #: receive (log) time (s)
    t0: float                #: header stamp (s)
    frame_id: str            #: header.frame_id
    points: int              #: number of points
    msg: object              #: the deserialized message (rosbags dataclass)


@dataclass
class WrenchSeries:
    """Commanded wrench arrays in the body frame of the messages."""

    t: np.ndarray            #: (N,) header stamps (s)
    log_t: np.ndarray        #: (N,) log times (s)
    tau: np.ndarray          #: (N, 6) [force; torque] (N, N m)
    frame_id: str = ''
    #: False for ``geometry_msgs/Wrench`` (no header): ``t`` is then the log time, and
    #: the evaluator stamps each command with the odometry it answers
    stamped: bool = True


@dataclass
class ArraySeries:
    """A ``Float64MultiArray`` debug topic: log times and rows of values."""

    log_t: np.ndarray        #: (N,) log times (s)
    values: np.ndarray       #: (N, k)


@dataclass
class BagData:
    """What :func:`read_bag` extracted from one bag."""

    path: Path
    topics: dict                                  #: role -> full topic name used
    message_count: int                            #: messages in the bag (all topics)
    odom: OdometrySeries
    trajectories: list                            #: of TrajectoryMessage, log-time order
    wrench: WrenchSeries = None
    sliding_surface: ArraySeries = None
    tracking_error: ArraySeries = None
    thruster_cmd: ArraySeries = None              #: ``thrust_topic`` (when asked for)
    #: message type of the reference topic; :data:`TRAJECTORY`, ``Path`` and
    #: ``PoseStamped`` messages are in ``trajectories``, an ``Odometry`` reference (a
    #: reference vehicle) in ``reference_odom``
    reference_type: str = TRAJECTORY
    reference_odom: OdometrySeries = None
    #: what could not be read (damaged storage: fewer messages than the bag's index says)
    warnings: list = field(default_factory=list)


#: Command-line flag naming each stream (for the messages of :func:`_pick_topic`).
FLAGS = {'odom': '--odom-topic', 'trajectory': '--trajectory-topic',
         'cmd_wrench': '--wrench-topic', 'thruster_cmd': '--thrust-topic'}


def _absolute(name):
    return '/' + str(name).strip().strip('/')


def _matches(connections, spec, namespace):
    """
    Return the topic names ``spec`` selects: ``(exact, by_suffix)``.

    ``exact``: the topic whose full name is ``spec`` (a relative ``spec`` also under
    ``namespace``); ``by_suffix``: topics under ``namespace`` whose name ends with the
    components of ``spec`` (a basename for a one-component ``spec``).
    """
    names = sorted({c.topic for c in connections})
    ns = _absolute(namespace) if namespace.strip('/') else ''
    wanted = {_absolute(spec)}
    if ns and not str(spec).startswith('/'):
        wanted.add(ns + _absolute(spec))
    exact = [n for n in names if _absolute(n) in wanted]
    tail = _absolute(spec)
    suffix = [n for n in names if (_absolute(n) == tail or _absolute(n).endswith(tail))
              and (not ns or _absolute(n).startswith(ns + '/'))]
    return exact, suffix


def _pick_topic(connections, role, namespace, required, path, spec=None):
    """
    Select the topic of one stream; return ``(name, connections)`` or ``(None, [])``.

    A named topic (``spec``) is matched exactly first, then as a suffix; an unnamed one
    by the contract's basename ``role``. Several candidates of an accepted type are an
    error naming them and the flag that selects one.
    """
    accepted = STREAM_TYPES[role]
    what = ' or '.join(accepted)
    flag = FLAGS.get(role, '--namespace')
    named = spec is not None and str(spec).strip('/ ') != ''
    key = str(spec).strip() if named else role
    exact, suffix = _matches(connections, key, namespace)
    names = exact if named and len(exact) == 1 else suffix
    if not names:
        if required:
            have = ', '.join(sorted({c.topic for c in connections})) or 'none'
            raise BagError(f'{path}: no {key!r} topic ({what}) in the bag (topics: {have}); '
                           f'name one with {flag}')
        return None, []
    if len(names) > 1:
        typed = [n for n in names
                 if all(c.msgtype in accepted for c in connections if c.topic == n)]
        if len(typed) > 1:
            raise BagError(f'{path}: several topics match {key!r}: {", ".join(typed)}; name '
                           f'one with {flag} (e.g. {flag} {typed[0]})'
                           + (' or select a vehicle with --namespace'
                              if flag != '--namespace' else ''))
        names = typed or names[:1]
    found = [c for c in connections if c.topic == names[0]]
    types = sorted({c.msgtype for c in found})
    wrong = [t for t in types if t not in accepted]
    if wrong or len(types) > 1:
        raise BagError(f'{path}: topic {names[0]!r} has type {", ".join(types)}, expected '
                       f'{what}')
    return names[0], found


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


def _read_odometry_fast(raws):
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


def _read_odometry_slow(raws):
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


def _read_wrench(raws):
    try:
        return _read_wrench_fast(raws)
    except _BigEndian:
        return _read_wrench_slow(raws)


def _read_plain_wrench(raws):
    """
    Decode ``geometry_msgs/Wrench`` (no header): 6 doubles after the encapsulation.

    Returns ``(NaN stamps, tau, {'': None})`` in the shape of :func:`_read_wrench`.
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


def _read_pose_fast(raws, msgtype):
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


def _read_pose_slow(raws, msgtype):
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
            t, p, q, frames = _read_pose_fast(raws, msgtype)
        except _BigEndian:
            t, p, q, frames = _read_pose_slow(raws, msgtype)
        return t, p, q, np.full((t.size, 6), np.nan), frames
    return decode


def _twist_from_poses(odom, window, path):
    """Fill ``odom.nu`` with the smoothed derivative of the poses (see core.smoothing)."""
    good = (np.isfinite(odom.t) & np.all(np.isfinite(odom.p), axis=1)
            & np.all(np.isfinite(odom.q), axis=1) & (np.linalg.norm(odom.q, axis=1) > 1e-6))
    idx = np.flatnonzero(good)
    # the derivative uses the valid poses in stamp order, each stamp once (the first
    # received); a repeated stamp gets the velocity of its first pose
    stamps, first, inverse = np.unique(odom.t[idx], return_index=True, return_inverse=True)
    if stamps.size < 2:
        raise BagError(f'{path}: {odom.msgtype} state needs at least 2 valid poses with '
                       f'distinct stamps for a velocity, got {stamps.size}')
    once = idx[first]
    try:
        nu = pose_velocities(stamps, odom.p[once], odom.q[once], window)
    except UuvSmcError as exc:
        raise BagError(f'{path}: velocity from the poses: {exc}') from None
    odom.nu[idx] = nu[inverse.reshape(-1)]
    odom.twist_source = (f'smoothed derivative of the {odom.msgtype.rsplit("/", 1)[-1]} '
                         f'poses (local quadratic fit over {window:g} s)')


def _read_trajectory(raw, log_t, msgtype=TRAJECTORY):
    """Deserialize one reference message (MultiDOFJointTrajectory, Path or PoseStamped)."""
    m = typestore().deserialize_cdr(raw, msgtype)
    points = {TRAJECTORY: 'points', PATH: 'poses'}.get(msgtype)
    return TrajectoryMessage(log_t=log_t, t0=_stamp(m.header.stamp),
                             frame_id=m.header.frame_id,
                             points=len(getattr(m, points)) if points else 1, msg=m)


def _read_arrays_fast(raws):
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


def _read_arrays(raws):
    fast = _read_arrays_fast(raws)
    if fast is not None:
        return fast
    ts = typestore()
    rows = [ts.deserialize_cdr(raw, FLOAT_ARRAY).data for raw in raws]
    width = max((r.size for r in rows), default=0)
    values = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        values[i, :r.size] = r
    return values


def read_bag(path, namespace='', progress=None, odom_topic=None, trajectory_topic=None,
             wrench_topic=None, thrust_topic=None, require=('odom', 'trajectory'),
             velocity_window=DEFAULT_WINDOW):
    """
    Read the topics needed for an evaluation from a rosbag2 directory.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory (holding ``metadata.yaml``, one or several storage files) or a
        single ``.mcap``/``.db3`` file inside one.
    namespace : str
        Only consider topics whose full name starts with this prefix (``'/bluerov2'``);
        empty for any. A topic named with a leading ``/`` is absolute.
    progress : callable, optional
        ``progress(done, total)`` called about every 1 % of the selected messages.
    odom_topic : str, optional
        Topic of the measured state (``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped``
        or ``PoseWithCovarianceStamped``): a full name (``'/odometry/filtered'``), a
        suffix of one or a basename (``'ground_truth'``). An exact full name wins over
        suffix matches. Default: the basename ``odom``.
    trajectory_topic : str, optional
        Topic of the reference (``MultiDOFJointTrajectory``, ``nav_msgs/Path``,
        ``PoseStamped`` setpoints or another ``Odometry``), matched as ``odom_topic``.
        Default: the basename ``trajectory``.
    wrench_topic : str, optional
        Commanded ``WrenchStamped``; default the basename ``cmd_wrench`` (optional).
    thrust_topic : str, optional
        ``Float64MultiArray`` thruster commands to read into ``thruster_cmd``; not read
        when None.
    require : tuple of str
        Streams that must be present and hold messages (``'odom'``, ``'trajectory'``).
    velocity_window : float
        Fit window (s) of the velocity derived from pose messages.

    Returns
    -------
    BagData
        Arrays of the state and ``cmd_wrench``, the reference messages and the debug
        topics ``sliding_surface`` and ``tracking_error`` when present.

    Raises
    ------
    BagError
        If the bag cannot be opened or decoded, a required stream is missing or empty,
        or a name matches several topics; the message says which and why.

    """
    streams = {'odom': odom_topic, 'trajectory': trajectory_topic,
               'cmd_wrench': wrench_topic, 'sliding_surface': None, 'tracking_error': None}
    if thrust_topic is not None:
        streams['thruster_cmd'] = thrust_topic
    options = {'streams': streams, 'require': tuple(require), 'window': velocity_window}
    from rosbags.rosbag2 import Reader
    path = Path(path)
    if path.is_file() and path.suffix in ('.mcap', '.db3'):
        path = path.parent
    if not path.exists():
        raise BagError(f'{path}: no such bag directory')
    if not (path / 'metadata.yaml').is_file():
        raise BagError(f'{path}: not a rosbag2 directory (no metadata.yaml)')
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises several types for damaged bags
        hint = ''
        if any(path.glob('*.mcap')):
            hint = (f' (a recorder killed before closing the bag? recover it with '
                    f'`bag_recorder --reindex {path}`)')
        raise BagError(f'{path}: cannot open bag: {_reason(exc)}{hint}') from None
    try:
        return _read_open(reader, path, namespace, progress, options)
    except BagError:
        raise
    except Exception as exc:
        raise BagError(f'{path}: cannot read bag (corrupted?): {_reason(exc)}') from None
    finally:
        try:
            reader.close()
        except Exception:  # noqa: B902 - closing a damaged bag must not mask the reason
            pass


def _reason(exc):
    text = str(exc).strip().splitlines()
    return f'{type(exc).__name__}: {text[0]}' if text else type(exc).__name__


#: Messages decoded at once: bounds the memory of long bags (the serialized messages of
#: one chunk and their joined copy) without costing throughput.
CHUNK = 50000


def _odometry(raws):
    try:
        return _read_odometry_fast(raws)
    except _BigEndian:
        return _read_odometry_slow(raws)


class _Chunks:
    """Collect serialized messages of one role and decode them ``CHUNK`` at a time."""

    def __init__(self, role, decode, path):
        self.role = role
        self.decode = decode
        self.path = path
        self.raws = []
        self.parts = []
        self.count = 0

    def add(self, raw):
        self.raws.append(raw)
        self.count += 1
        if len(self.raws) >= CHUNK:
            self.flush()

    def flush(self):
        if not self.raws:
            return
        try:
            self.parts.append(self.decode(self.raws))
        except (ValueError, IndexError, KeyError, struct.error, UnicodeDecodeError,
                AssertionError) as exc:
            raise BagError(f'{self.path}: cannot decode {self.role} messages: '
                           f'{_reason(exc)}') from None
        self.raws = []


def _merge_frames(parts, index):
    merged = {}
    for part in parts:
        for key in part[index]:
            merged.setdefault(key)
    return list(merged)


def _merge_arrays(parts):
    width = max(p.shape[1] for p in parts)
    return np.vstack([np.pad(p, ((0, 0), (0, width - p.shape[1])), constant_values=np.nan)
                      for p in parts])


def _decoders(types):
    """Return the decoder of each stream's messages, by the type of its topic."""
    out = {'cmd_wrench': _read_wrench, 'sliding_surface': _read_arrays,
           'tracking_error': _read_arrays, 'thruster_cmd': _read_arrays}
    for role in ('odom', 'trajectory'):       # an Odometry reference is a stream too
        if types.get(role) == ODOMETRY:
            out[role] = _odometry
    if types.get('odom') in _POSE_DOUBLES:
        out['odom'] = _pose_decoder(types['odom'])
    if types.get('cmd_wrench') == WRENCH_PLAIN:
        out['cmd_wrench'] = _read_plain_wrench
    return out


def _odometry_series(chunk, log_t, msgtype):
    parts = chunk.parts
    frames = _merge_frames(parts, 4)
    return OdometrySeries(
        t=np.concatenate([x[0] for x in parts]), log_t=log_t,
        p=np.vstack([x[1] for x in parts]), q=np.vstack([x[2] for x in parts]),
        nu=np.vstack([x[3] for x in parts]), frame_id=frames[0][0],
        child_frame_id=frames[0][1], frame_ids=frames, msgtype=msgtype)


def _read_open(reader, path, namespace, progress, options):
    connections = list(reader.connections)
    topics = {}
    types = {}
    selected = {}
    for role, spec in options['streams'].items():
        name, conns = _pick_topic(connections, role, namespace,
                                  role in options['require'], path, spec)
        if name is not None:
            check_not_taken(path, role, name, topics, FLAGS)
            topics[role] = name
            types[role] = conns[0].msgtype
            selected.update((c.id, role) for c in conns)
    conns = [c for c in connections if c.id in selected]
    total = max(int(sum(c.msgcount for c in conns)), 1)
    decoders = _decoders(types)
    chunks = {role: _Chunks(role, decoders[role], path) for role in topics
              if role in decoders}
    trajectories = []
    logs = {role: [] for role in topics}
    step = max(total // 100, 1)       # call ``progress`` about every 1 % of the messages
    next_tick = step
    done = 0
    read = dict.fromkeys(selected, 0)
    messages = reader.messages(connections=conns)
    warnings = integrity.check_storage(path)      # CRCs (MCAP), structure (sqlite3)
    while True:
        try:
            conn, t_ns, raw = next(messages)
        except StopIteration:
            break
        except Exception as exc:  # noqa: B902 - rosbags raises several types
            # A damaged chunk after readable ones: keep what was read, say what was not.
            warnings.append(f'reading stopped early: {_reason(exc)}')
            break
        role = selected[conn.id]
        read[conn.id] += 1
        logs[role].append(t_ns)
        if role in chunks:
            chunks[role].add(raw)
        else:
            try:
                trajectories.append(_read_trajectory(raw, t_ns * 1e-9, types[role]))
            except Exception as exc:  # noqa: B902 - rosbags raises several types
                raise BagError(f'{path}: cannot decode trajectory message '
                               f'{len(trajectories)}: {_reason(exc)}') from None
        done += 1
        if progress is not None and done >= next_tick:
            next_tick = done + step
            progress(done, total)
    if progress is not None:
        progress(done, total)
    for c in conns:
        expected = int(c.msgcount or 0)
        if read[c.id] < expected:
            warnings.append(
                f'{c.topic}: {read[c.id]} of {expected} messages readable (damaged '
                f'storage?); {expected - read[c.id]} skipped')
    for role in options['require']:
        if role in topics and not logs[role]:
            raise BagError(f'{path}: topic {topics[role]!r} holds no messages'
                           + ''.join(f' ({w})' for w in warnings[:1]))
    for chunk in chunks.values():
        chunk.flush()

    log = {role: np.asarray(v, dtype=np.int64) * 1e-9 for role, v in logs.items()}
    odom = None
    if 'odom' in chunks and chunks['odom'].parts:
        odom = _odometry_series(chunks['odom'], log['odom'], types['odom'])
        if types['odom'] != ODOMETRY:
            _twist_from_poses(odom, options['window'], path)
    data = BagData(path=path, topics=topics, message_count=reader.message_count, odom=odom,
                   trajectories=trajectories,
                   reference_type=types.get('trajectory', TRAJECTORY), warnings=warnings)
    if 'trajectory' in chunks and chunks['trajectory'].parts:
        data.reference_odom = _odometry_series(chunks['trajectory'], log['trajectory'],
                                               ODOMETRY)
    if 'cmd_wrench' in chunks and chunks['cmd_wrench'].parts:
        parts = chunks['cmd_wrench'].parts
        stamped = types['cmd_wrench'] == WRENCH
        data.wrench = WrenchSeries(
            t=np.concatenate([x[0] for x in parts]) if stamped else log['cmd_wrench'],
            log_t=log['cmd_wrench'], tau=np.vstack([x[1] for x in parts]),
            frame_id=_merge_frames(parts, 2)[0], stamped=stamped)
    for role in ('sliding_surface', 'tracking_error', 'thruster_cmd'):
        if role in chunks and chunks[role].parts:
            setattr(data, role, ArraySeries(log_t=log[role],
                                            values=_merge_arrays(chunks[role].parts)))
    return data
