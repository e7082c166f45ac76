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
Write rosbag2 directories with ``rosbags`` (no ROS install needed).

:class:`BagWriter` creates an MCAP (default, as in Jazzy) or sqlite3 bag whose connections
carry the ROS 2 Jazzy message definitions and type hashes, so ``ros2 bag info`` and
``ros2 bag play`` open it.
"""

import os
from pathlib import Path

from uuv_smc.bag import integrity
from uuv_smc.bag.topics import typestore
from uuv_smc.core.errors import BagError

STORAGES = ('mcap', 'sqlite3')


def storage_plugin(storage):
    """
    Map a storage name to the rosbags storage plugin.

    Parameters
    ----------
    storage : str
        ``'mcap'`` or ``'sqlite3'``.

    Returns
    -------
    rosbags.rosbag2.StoragePlugin
        The plugin.

    Raises
    ------
    BagError
        If ``storage`` is not one of :data:`STORAGES`.

    """
    from rosbags.rosbag2 import StoragePlugin
    if storage == 'mcap':
        return StoragePlugin.MCAP
    if storage == 'sqlite3':
        return StoragePlugin.SQLITE3
    raise BagError(f'storage must be one of {STORAGES}, got {storage!r}')


def latched_qos(depth=1):
    """
    Return the rosbags QoS description of a transient-local (latched) publisher.

    Stored as the connection's offered QoS so that ``ros2 bag play`` latches it again.

    Parameters
    ----------
    depth : int
        History depth.

    Returns
    -------
    rosbags.interfaces.Qos
        The profile.

    """
    from rosbags.interfaces import Qos
    from rosbags.interfaces import QosDurability
    from rosbags.interfaces import QosHistory
    from rosbags.interfaces import QosLiveliness
    from rosbags.interfaces import QosReliability
    from rosbags.interfaces import QosTime
    zero = QosTime(sec=0, nsec=0)
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE,
               QosDurability.TRANSIENT_LOCAL, zero, zero, QosLiveliness.AUTOMATIC,
               zero, False)


class BagWriter:
    """
    Create a rosbag2 directory and write messages to it.

    Parameters
    ----------
    path : str or os.PathLike
        Bag directory to create; it must not exist.
    storage : str
        ``'mcap'`` (default) or ``'sqlite3'``.

    Raises
    ------
    BagError
        If the directory exists or cannot be created, or ``storage`` is unknown.

    Examples
    --------
    >>> with BagWriter('/tmp/run1') as bag:                       # doctest: +SKIP
    ...     bag.add_topic('/odom', ODOMETRY)
    ...     bag.write('/odom', 0, odometry_bag_msg(0.0, p, q, nu))

    """

    def __init__(self, path, storage='mcap'):
        from rosbags.rosbag2 import Writer
        from rosbags.rosbag2 import WriterError
        self.path = Path(path)
        self.storage = storage
        if self.path.exists():
            raise BagError(f'output {str(self.path)!r} exists already; choose a new '
                           'bag directory')
        try:
            self._writer = Writer(self.path, version=9, storage_plugin=storage_plugin(storage))
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagError(f'cannot create bag {str(self.path)!r}: {exc}') from None
        if storage == 'mcap':
            integrity.seal_chunks(self._writer.storage)   # each chunk with its CRC
        self._connections = {}
        self._types = {}
        self.counts = {}
        self.closed = False

    def add_topic(self, topic, msgtype, latched=False):
        """
        Register a topic; its definition comes from the Jazzy typestore.

        Parameters
        ----------
        topic : str
            Full topic name as it appears in the bag (``'/odom'``).
        msgtype : str
            ROS 2 message type (``'nav_msgs/msg/Odometry'``).
        latched : bool
            Store a transient-local offered QoS (for ``trajectory``).

        Raises
        ------
        BagError
            If the type is unknown to the typestore.

        """
        if topic in self._connections:
            return
        ts = typestore()
        if msgtype not in ts.types:
            raise BagError(f'topic {topic!r}: unknown message type {msgtype!r}')
        qos = [latched_qos()] if latched else []
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=ts, offered_qos_profiles=qos)
        self._types[topic] = msgtype
        self.counts[topic] = 0

    def write_raw(self, topic, t_ns, data):
        """Write CDR-serialized bytes ``data`` on ``topic`` with log time ``t_ns`` (ns)."""
        self._writer.write(self._connections[topic], int(t_ns), data)
        self.counts[topic] += 1

    def write(self, topic, t_ns, msg):
        """Serialize message object ``msg`` and write it on ``topic`` at ``t_ns`` (ns)."""
        data = typestore().serialize_cdr(msg, self._types[topic])
        self.write_raw(topic, t_ns, data)

    def checkpoint(self):
        """
        Make every message written so far durable, and ``metadata.yaml`` current.

        MCAP: the pending chunk is closed and the file flushed to the disk (``fsync``);
        sqlite3: the transaction is committed. A recorder killed after a checkpoint loses
        nothing written before it: ``bag_recorder --reindex DIR``
        (:func:`uuv_smc.bag.recover.reindex`) restores the summary the kill left out.
        """
        if self.closed:
            return
        storage = self._writer.storage
        if self.storage == 'mcap':
            if storage.chunk.msgs:
                storage.close_chunk()
            storage.bio.flush()
            os.fsync(storage.bio.fileno())
        else:
            storage.conn.commit()
        self.write_metadata()

    def write_metadata(self):
        """Write ``metadata.yaml`` for the messages written so far (atomic replace)."""
        from rosbags.rosbag2.metadata import dump_qos_v9
        import yaml

        w = self._writer
        start = w.min_timestamp if w.counts and any(w.counts.values()) else 0
        duration = max(0, w.max_timestamp - w.min_timestamp) if start else 0
        count = sum(w.counts.values())
        name = w.storage.path.name
        info = {
            'version': w.version, 'storage_identifier': self.storage,
            'relative_file_paths': [name], 'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start}, 'message_count': count,
            'topics_with_message_count': [{
                'topic_metadata': {
                    'name': c.topic, 'type': c.msgtype,
                    'serialization_format': c.ext.serialization_format,
                    'offered_qos_profiles': dump_qos_v9(c.ext.offered_qos_profiles),
                    'type_description_hash': c.digest},
                'message_count': w.counts[c.id]} for c in w.connections],
            'compression_format': '', 'compression_mode': '',
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': count}],
            'custom_data': None, 'ros_distro': 'rosbags',
        }
        tmp = w.metapath.with_suffix('.yaml.tmp')
        with tmp.open('w', encoding='utf-8') as out:
            yaml.safe_dump({'rosbag2_bagfile_information': info}, out,
                           default_flow_style=False)
            out.flush()
            os.fsync(out.fileno())
        tmp.replace(w.metapath)

    def close(self):
        """Write the metadata and close the storage (idempotent)."""
        if not self.closed:
            self.closed = True
            data_file = self._writer.storage.path
            self._writer.close()
            if self.storage == 'mcap':
                integrity.seal_mcap(data_file)       # data-section and summary CRCs

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()
