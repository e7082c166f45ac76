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

:func:`read_bag` finds the contract's topics by basename (``/bluerov2/odom`` matches
``odom``), deserializes only those, and returns typed numpy arrays in the frame convention
of the messages (conversion to NED/FRD is the evaluator's job). Odometry, wrench and
``Float64MultiArray`` messages are decoded straight from their CDR bytes with numpy (the
fast path, checked against rosbags' deserializer in the tests).
"""

from dataclasses import dataclass
from dataclasses import field
from pathlib import Path
import struct

import numpy as np

from uuv_smc.bag.topics import FLOAT_ARRAY
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import topic_basename
from uuv_smc.bag.topics import TOPIC_TYPES
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.topics import WRENCH
from uuv_smc.core.errors import BagError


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


def _pick_topic(connections, role, namespace, required, path, basename=None):
    expected = TOPIC_TYPES[role]
    prefix = '/' + namespace.strip('/') + '/' if namespace.strip('/') else ''
    basename = basename or role
    found = [c for c in connections if topic_basename(c.topic) == basename
             and c.topic.startswith(prefix)]
    names = sorted({c.topic for c in found})
    if not names:
        if required:
            have = ', '.join(sorted({c.topic for c in connections})) or 'none'
            raise BagError(f'{path}: no {basename!r} topic ({expected}) in the bag '
                           f'(topics: {have})')
        return None, []
    if len(names) > 1:
        raise BagError(f'{path}: several {basename!r} topics {names}; select one with '
                       '--namespace')
    wrong = [c.msgtype for c in found if c.msgtype != expected]
    if wrong:
        raise BagError(f'{path}: topic {names[0]!r} has type {wrong[0]}, expected {expected}')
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
    if np.any(lengths < 24 + _ODOM_TAIL):
        raise ValueError('truncated odometry message')
    if np.any(buf[starts + 1] != 1):
        raise _BigEndian('odometry is not little-endian CDR')
    frames = {}
    last = None
    for raw, length in zip(raws, lengths.tolist()):
        head = bytes(raw[12:length - _ODOM_TAIL])
        if head != last:
            frames.setdefault(_odom_frames(raw))
            last = head
    first = starts + lengths - _ODOM_TAIL
    pose = _gather(buf, first, '<f8', 7, stride)            # position, orientation xyzw
    twist = _gather(buf, first + 8 * 43, '<f8', 6, stride)  # linear, angular
    return (_stamps(buf, starts, stride), pose[:, 0:3], pose[:, [6, 3, 4, 5]], twist,
            frames)


class _BigEndian(ValueError):
    """Serialized data the fast path does not handle (big-endian CDR)."""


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
    if np.any(lengths < 16 + 48):
        raise ValueError('truncated wrench message')
    if np.any(buf[starts + 1] != 1):
        raise _BigEndian('wrench is not little-endian CDR')
    frames = {}
    last = None
    for raw, length in zip(raws, lengths.tolist()):
        head = bytes(raw[12:length - 48])
        if head != last:
            (n1,) = struct.unpack_from('<I', raw, 12)
            if 16 + n1 > length - 48:
                raise ValueError('malformed wrench message')
            frames.setdefault(bytes(raw[16:16 + n1 - 1]).decode())
            last = head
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


def _read_trajectory(raw, log_t):
    m = typestore().deserialize_cdr(raw, TRAJECTORY)
    return TrajectoryMessage(log_t=log_t, t0=_stamp(m.header.stamp),
                             frame_id=m.header.frame_id, points=len(m.points), msg=m)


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


def read_bag(path, namespace='', progress=None, odom_topic='odom'):
    """
    Read the topics needed for an evaluation from a rosbag2 directory.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory (holding ``metadata.yaml``) or a single ``.mcap``/``.db3`` file
        inside one.
    namespace : str
        Only consider topics whose full name starts with this prefix (``'/bluerov2'``);
        empty for any.
    progress : callable, optional
        ``progress(done, total)`` called about every 1 % of the selected messages.
    odom_topic : str
        Basename of the ``nav_msgs/Odometry`` topic to evaluate: ``'odom'`` (what the
        controller saw) or e.g. ``'ground_truth'`` (the simulator's noise-free state).

    Returns
    -------
    BagData
        Arrays of ``odom`` and ``cmd_wrench``, the list of ``trajectory`` messages and
        the debug topics ``sliding_surface`` and ``tracking_error`` when present.

    Raises
    ------
    BagError
        If the bag cannot be opened or decoded, or ``odom`` or ``trajectory`` is missing;
        the message says which and why.

    """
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
        raise BagError(f'{path}: cannot open bag: {_reason(exc)}') from None
    try:
        return _read_open(reader, path, namespace, progress, odom_topic)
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


def _read_open(reader, path, namespace, progress, odom_topic='odom'):
    connections = list(reader.connections)
    topics = {}
    selected = {}
    for role, required in (('odom', True), ('trajectory', True), ('cmd_wrench', False),
                           ('sliding_surface', False), ('tracking_error', False)):
        name, conns = _pick_topic(connections, role, namespace, required, path,
                                  odom_topic if role == 'odom' else None)
        if name is not None:
            topics[role] = name
            for c in conns:
                selected[c.id] = role
    conns = [c for c in connections if c.id in selected]
    total = sum(c.msgcount for c in conns)
    decoders = {'odom': _odometry, 'cmd_wrench': _read_wrench,
                'sliding_surface': _read_arrays, 'tracking_error': _read_arrays}
    chunks = {role: _Chunks(role, decoders[role], path) for role in topics
              if role in decoders}
    trajectories = []
    logs = {role: [] for role in topics}
    total = max(int(total), 1)
    step = max(total // 100, 1)       # call ``progress`` about every 1 % of the messages
    next_tick = step
    done = 0
    for conn, t_ns, raw in reader.messages(connections=conns):
        role = selected[conn.id]
        logs[role].append(t_ns)
        if role == 'trajectory':
            try:
                trajectories.append(_read_trajectory(raw, t_ns * 1e-9))
            except Exception as exc:  # noqa: B902 - rosbags raises several types
                raise BagError(f'{path}: cannot decode trajectory message '
                               f'{len(trajectories)}: {_reason(exc)}') from None
        else:
            chunks[role].add(raw)
        done += 1
        if progress is not None and done >= next_tick:
            next_tick = done + step
            progress(done, total)
    if progress is not None:
        progress(done, total)
    if not chunks['odom'].count:
        raise BagError(f'{path}: topic {topics["odom"]!r} holds no messages')
    if not trajectories:
        raise BagError(f'{path}: topic {topics["trajectory"]!r} holds no messages')
    for chunk in chunks.values():
        chunk.flush()

    log = {role: np.asarray(v, dtype=np.int64) * 1e-9 for role, v in logs.items()}
    parts = chunks['odom'].parts
    frames = _merge_frames(parts, 4)
    odom = OdometrySeries(
        t=np.concatenate([x[0] for x in parts]), log_t=log['odom'],
        p=np.vstack([x[1] for x in parts]), q=np.vstack([x[2] for x in parts]),
        nu=np.vstack([x[3] for x in parts]), frame_id=frames[0][0],
        child_frame_id=frames[0][1], frame_ids=frames)
    data = BagData(path=path, topics=topics, message_count=reader.message_count, odom=odom,
                   trajectories=trajectories)
    if 'cmd_wrench' in chunks and chunks['cmd_wrench'].parts:
        parts = chunks['cmd_wrench'].parts
        data.wrench = WrenchSeries(
            t=np.concatenate([x[0] for x in parts]), log_t=log['cmd_wrench'],
            tau=np.vstack([x[1] for x in parts]), frame_id=_merge_frames(parts, 2)[0])
    for role in ('sliding_surface', 'tracking_error'):
        if role in chunks and chunks[role].parts:
            setattr(data, role, ArraySeries(log_t=log[role],
                                            values=_merge_arrays(chunks[role].parts)))
    return data
