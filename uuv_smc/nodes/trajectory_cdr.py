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
Serialized (CDR) ``trajectory_msgs/MultiDOFJointTrajectory`` in numpy, without per-point objects.

Building or taking apart a 20000-point trajectory as rclpy message objects costs seconds
(every point is six nested Python objects); during that time a node answers nothing.
The common layout -- every point with exactly one transform, one velocity and one
acceleration, as :func:`uuv_smc.nodes.conversions.make_trajectory_msg` writes -- has a
fixed-size record per point, so it is written and read here as strided numpy views of
the byte buffer (milliseconds). Publishers accept the bytes (``publish(bytes)``) and a
``raw=True`` subscription delivers them.

Layout (XCDR1, little endian, alignment relative to the byte after the 4-byte
encapsulation header): ``header`` (int32 sec, uint32 nanosec, string frame_id),
``joint_names`` (uint32 count, strings), ``points`` (uint32 count, then per point: uint32
count + Transform (7 doubles, 8-aligned), uint32 count + Twist (6 doubles), uint32 count +
Twist, int32 sec + uint32 nanosec of ``time_from_start``).

:func:`point_count` reads the number of points of any message (a receiver refuses a
huge one before deserializing it); :func:`parse_trajectory` returns None for a message
in another layout, which the caller then deserializes the ordinary way.
"""

import struct

import numpy as np

#: CDR little-endian encapsulation header.
_CDR_LE = b'\x00\x01\x00\x00'
_HEAD = 4


def _align(offset, n):
    return (offset + n - 1) // n * n


def _point_layout(start):
    """Return the field offsets (relative to the body) of a point beginning at ``start``."""
    off = {}
    cur = start
    for name, n_doubles in (('tf', 7), ('vel', 6), ('acc', 6)):
        off[name + '_count'] = cur
        cur = _align(cur + 4, 8)
        off[name] = cur
        cur += 8 * n_doubles
    off['dur'] = cur
    off['end'] = cur + 8
    return off


def _read_string(data, cur):
    cur = _align(cur, 4)
    (length,) = struct.unpack_from('<I', data, _HEAD + cur)
    start = _HEAD + cur + 4
    if length == 0 or start + length > len(data):
        raise ValueError('string runs past the end of the message')
    return data[start:start + length - 1].decode('utf-8', 'replace'), cur + 4 + length


def _header(data):
    """Return ``(sec, nanosec, frame_id, joint_names, n_points, body offset of points)``."""
    if len(data) < _HEAD + 12 or data[1] != 1:
        raise ValueError('not a little-endian CDR message')
    sec, nanosec = struct.unpack_from('<iI', data, _HEAD)
    frame_id, cur = _read_string(data, 8)
    cur = _align(cur, 4)
    (n_names,) = struct.unpack_from('<I', data, _HEAD + cur)
    cur += 4
    if n_names > len(data):
        raise ValueError('joint_names count exceeds the message size')
    names = []
    for _ in range(n_names):
        name, cur = _read_string(data, cur)
        names.append(name)
    cur = _align(cur, 4)
    (n_points,) = struct.unpack_from('<I', data, _HEAD + cur)
    return sec, nanosec, frame_id, names, n_points, cur + 4


def point_count(data):
    """
    Return the number of points of a serialized trajectory, without deserializing it.

    Raises
    ------
    ValueError
        If the bytes are not a readable CDR trajectory header.

    """
    try:
        return _header(bytes(data[:65536]) if len(data) > 65536 else data)[4]
    except struct.error:
        raise ValueError('message too short for a trajectory header') from None


def _views(buf, start, n, stride, layout):
    """Strided float64 / int views of ``n`` point records in ``buf`` (bytes or bytearray)."""
    def arr(key, width, dtype):
        return np.ndarray((n, width), dtype=dtype, buffer=buf,
                          offset=_HEAD + start + layout[key] - layout['base'],
                          strides=(stride, np.dtype(dtype).itemsize))
    return {
        'counts': [arr(k + '_count', 1, '<u4') for k in ('tf', 'vel', 'acc')],
        'tf': arr('tf', 7, '<f8'), 'vel': arr('vel', 6, '<f8'), 'acc': arr('acc', 6, '<f8'),
        'sec': arr('dur', 1, '<i4'), 'nanosec': np.ndarray(
            (n, 1), dtype='<u4', buffer=buf,
            offset=_HEAD + start + layout['dur'] + 4 - layout['base'],
            strides=(stride, 4)),
    }


def _records(n_points, first):
    """Return ``[(start, n, stride, layout)]`` covering ``n_points`` from body offset ``first``."""
    lay0 = dict(_point_layout(first), base=first)
    parts = [(first, 1, 0, lay0)]
    if n_points > 1:
        second = lay0['end']
        lay = dict(_point_layout(second), base=second)
        parts.append((second, n_points - 1, lay['end'] - second, lay))
    return parts, (lay0['end'] if n_points == 1 else
                   parts[1][0] + (n_points - 1) * parts[1][2])


def parse_trajectory(data):
    """
    Read a serialized trajectory in the one-transform-per-point layout.

    Parameters
    ----------
    data : bytes
        The CDR message as a ``raw=True`` subscription delivers it.

    Returns
    -------
    dict or None
        ``stamp_ns``, ``frame_id``, ``joint_names``, ``offset_ns`` (N,) int64 of
        ``time_from_start``, ``tf`` (N, 7) translation + rotation (x, y, z, w), ``vel``,
        ``acc`` (N, 6) as in the message (no frame conversion); None if some point does
        not have exactly one transform, velocity and acceleration (parse it as objects).

    Raises
    ------
    ValueError
        If the bytes are not a CDR trajectory (truncated, inconsistent counts).

    """
    try:
        sec, nanosec, frame_id, names, n, first = _header(data)
    except struct.error:
        raise ValueError('message too short for a trajectory header') from None
    out = {'stamp_ns': sec * 1_000_000_000 + nanosec, 'frame_id': frame_id,
           'joint_names': names, 'n': n}
    if n == 0:
        out.update(offset_ns=np.zeros(0, np.int64), tf=np.zeros((0, 7)),
                   vel=np.zeros((0, 6)), acc=np.zeros((0, 6)))
        return out
    parts, end = _records(n, first)
    if _HEAD + end != len(data):
        return None
    chunks = [_views(data, *part) for part in parts]
    if not all(np.all(c == 1) for v in chunks for c in v['counts']):
        return None
    out['tf'] = np.concatenate([v['tf'] for v in chunks]).astype(float)
    out['vel'] = np.concatenate([v['vel'] for v in chunks]).astype(float)
    out['acc'] = np.concatenate([v['acc'] for v in chunks]).astype(float)
    secs = np.concatenate([v['sec'] for v in chunks])[:, 0].astype(np.int64)
    nsecs = np.concatenate([v['nanosec'] for v in chunks])[:, 0].astype(np.int64)
    out['offset_ns'] = secs * 1_000_000_000 + nsecs
    return out


def _string(text):
    raw = text.encode('utf-8') + b'\x00'
    return struct.pack('<I', len(raw)) + raw


def serialize_trajectory(stamp_ns, frame_id, joint_names, offset_ns, tf, vel, acc):
    """
    Serialize a trajectory with one transform, velocity and acceleration per point.

    Parameters
    ----------
    stamp_ns : int
        ``header.stamp`` (ns, >= 0).
    frame_id : str
        ``header.frame_id``.
    joint_names : list of str
        ``joint_names``.
    offset_ns : array_like of int, shape (N,)
        ``time_from_start`` of each point (ns, within +-2**31 s: a signed 32-bit second).
    tf : ndarray, shape (N, 7)
        Translation x, y, z and rotation x, y, z, w.
    vel, acc : ndarray, shape (N, 6)
        Linear then angular velocity and acceleration.

    Returns
    -------
    bytes
        The CDR message (what ``rclpy.serialization.serialize_message`` would give).

    Raises
    ------
    ValueError
        If a stamp or offset does not fit the message's 32-bit seconds.

    """
    offset_ns = np.asarray(offset_ns, dtype=np.int64)
    n = len(offset_ns)
    limit = (2 ** 31 - 1) * 1_000_000_000
    if not 0 <= int(stamp_ns) <= limit:
        raise ValueError(f'header.stamp {stamp_ns} ns does not fit a 32-bit seconds field')
    if n and (offset_ns.min() < -limit or offset_ns.max() > limit):
        raise ValueError('time_from_start does not fit a 32-bit seconds field '
                         f'(largest {offset_ns.max() * 1e-9:.6g} s)')
    body = bytearray(struct.pack('<iI', int(stamp_ns) // 1_000_000_000,
                                 int(stamp_ns) % 1_000_000_000))
    body += _string(frame_id)
    body += b'\x00' * (_align(len(body), 4) - len(body))
    body += struct.pack('<I', len(joint_names))
    for name in joint_names:
        body += b'\x00' * (_align(len(body), 4) - len(body))
        body += _string(name)
    body += b'\x00' * (_align(len(body), 4) - len(body))
    body += struct.pack('<I', n)
    first = len(body)
    if n == 0:
        return _CDR_LE + bytes(body)
    parts, end = _records(n, first)
    buf = bytearray(_HEAD + end)
    buf[:_HEAD] = _CDR_LE
    buf[_HEAD:_HEAD + first] = body
    row = 0
    for start, count, stride, layout in parts:
        v = _views(buf, start, count, stride, layout)
        for c in v['counts']:
            c[:] = 1
        sl = slice(row, row + count)
        v['tf'][:] = tf[sl]
        v['vel'][:] = vel[sl]
        v['acc'][:] = acc[sl]
        v['sec'][:, 0] = offset_ns[sl] // 1_000_000_000
        v['nanosec'][:, 0] = offset_ns[sl] % 1_000_000_000
        row += count
    return bytes(buf)
