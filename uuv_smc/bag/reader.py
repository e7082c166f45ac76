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

:func:`read_bag` finds each stream by the topic the caller names or by the contract's
basename (:mod:`uuv_smc.bag.selection`), deserializes only those, chunk by chunk, with
the decoders of :mod:`uuv_smc.bag.cdr` (numpy fast paths for odometry, poses, wrench and
``Float64MultiArray``; the ROS 2 Jazzy type store otherwise, so bags without stored
message definitions read the same), and returns typed numpy arrays in the frame
convention of the messages: the conversion to NED/FRD is done once, afterwards, by the
evaluator's input adapter (:mod:`uuv_smc.tools.bag_input`). The measured state may be
``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped`` or ``PoseWithCovarianceStamped``
(the twist then from a smoothed derivative of the poses); the reference any type of
:data:`uuv_smc.bag.topics.STREAM_TYPES`.
"""

from dataclasses import dataclass
from dataclasses import field
from pathlib import Path
import struct

import numpy as np

from uuv_smc.bag import cdr
from uuv_smc.bag import integrity
from uuv_smc.bag import storage
from uuv_smc.bag import velocity
from uuv_smc.bag.cdr import TrajectoryMessage  # noqa: F401 - a type of BagData
from uuv_smc.bag.selection import FLAGS
from uuv_smc.bag.selection import pick_topic
from uuv_smc.bag.topics import check_not_taken
from uuv_smc.bag.topics import NO_REFERENCE
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.topics import WRENCH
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
    #: message type of the reference topic; :data:`TRAJECTORY`, ``Path``,
    #: ``PoseStamped`` and ``PoseWithCovarianceStamped`` messages are in ``trajectories``,
    #: an ``Odometry`` reference (a reference vehicle) in ``reference_odom``;
    #: :data:`~uuv_smc.bag.topics.NO_REFERENCE` for ``trajectory_topic='none'``
    reference_type: str = TRAJECTORY
    reference_odom: OdometrySeries = None
    #: what could not be read (damaged storage: fewer messages than the bag's index says)
    warnings: list = field(default_factory=list)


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


def _measured_twist(odom, chunk, topic, msgtype, path):
    """Fill ``odom.nu`` from the velocity topic (a pose-only state only)."""
    if odom.msgtype == ODOMETRY:
        raise BagError(f'{path}: --velocity-topic {topic} gives the velocity of a pose-only '
                       f'state; the state is {ODOMETRY}, which has its own twist')
    velocity.twist_at_poses(odom, np.concatenate([x[0] for x in chunk.parts]),
                            np.vstack([x[1] for x in chunk.parts]), topic, msgtype, path)


def read_bag(path, namespace='', progress=None, odom_topic=None, trajectory_topic=None,
             wrench_topic=None, thrust_topic=None, require=('odom', 'trajectory'),
             velocity_window=DEFAULT_WINDOW, velocity_topic=None):
    """
    Read the topics needed for an evaluation from a rosbag2 directory.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory (holding ``metadata.yaml``, one or several storage files), a
        ``.mcap``/``.db3`` file inside one (read as the directory), or a lone
        ``.mcap``/``.db3`` file (:mod:`uuv_smc.bag.storage`).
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
        Default: the basename ``trajectory``. ``'none'``
        (:data:`~uuv_smc.bag.topics.NO_REFERENCE`): no reference is read (nor required);
        ``reference_type`` is then ``'none'`` and the evaluator holds the first pose.
    wrench_topic : str, optional
        Commanded ``WrenchStamped``; default the basename ``cmd_wrench`` (optional).
    thrust_topic : str, optional
        ``Float64MultiArray`` thruster commands to read into ``thruster_cmd``; not read
        when None.
    require : tuple of str
        Streams that must be present and hold messages (``'odom'``, ``'trajectory'``).
    velocity_window : float
        Fit window (s) of the velocity derived from pose messages.
    velocity_topic : str, optional
        ``TwistStamped`` / ``TwistWithCovarianceStamped`` topic giving the velocity of a
        pose-only state, interpolated at the pose stamps (:mod:`uuv_smc.bag.velocity`)
        instead of the pose derivative; required when named. Not read when None.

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
    require = tuple(require)
    if velocity_topic is not None:
        streams['velocity'] = velocity_topic
        require += ('velocity',)
    no_reference = (trajectory_topic is not None
                    and str(trajectory_topic).strip().lower() == NO_REFERENCE)
    if no_reference:
        del streams['trajectory']
        require = tuple(r for r in require if r != 'trajectory')
    options = {'streams': streams, 'require': require, 'window': velocity_window,
               'no_reference': no_reference}
    reader, path, options['lone'] = storage.open_reader(path, _reason)
    try:
        return _read_open(reader, path, namespace, progress, options)
    except BagError:
        raise
    except Exception as exc:
        raise BagError(f'{path}: cannot read bag (corrupted?): {_reason(exc)}'
                       f'{storage.reindex_hint(path, options["lone"])}') from None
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
        name, conns = pick_topic(connections, role, namespace,
                                 role in options['require'], path, spec)
        if name is not None:
            check_not_taken(path, role, name, topics, FLAGS)
            topics[role] = name
            types[role] = conns[0].msgtype
            selected.update((c.id, role) for c in conns)
    conns = [c for c in connections if c.id in selected]
    total = max(int(sum(c.msgcount for c in conns)), 1)
    decoders = cdr.decoders(types)
    if 'velocity' in types:
        decoders['velocity'] = velocity.twist_decoder(types['velocity'])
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
                trajectories.append(cdr.read_trajectory(raw, t_ns * 1e-9, types[role]))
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
                           + ''.join(f' ({w})' for w in warnings[:1])
                           + (storage.reindex_hint(path, options['lone']) if warnings
                              else ''))
    for chunk in chunks.values():
        chunk.flush()

    log = {role: np.asarray(v, dtype=np.int64) * 1e-9 for role, v in logs.items()}
    odom = None
    if 'odom' in chunks and chunks['odom'].parts:
        odom = _odometry_series(chunks['odom'], log['odom'], types['odom'])
        if 'velocity' in chunks:
            _measured_twist(odom, chunks['velocity'], topics['velocity'],
                            types['velocity'], path)
        elif types['odom'] != ODOMETRY:
            _twist_from_poses(odom, options['window'], path)
    reference = NO_REFERENCE if options['no_reference'] else types.get('trajectory',
                                                                       TRAJECTORY)
    data = BagData(path=path, topics=topics, message_count=reader.message_count, odom=odom,
                   trajectories=trajectories, reference_type=reference, warnings=warnings)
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
