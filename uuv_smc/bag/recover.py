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
Recover a bag whose recorder was killed: ``bag_recorder --reindex DIR``.

A recorder killed by SIGKILL or a power loss leaves an MCAP file without its summary and
footer (the ``rosbags`` reader, like ``ros2 bag``, refuses it) and a ``metadata.yaml``
whose counts are those of the last checkpoint (:meth:`uuv_smc.bag.writer.BagWriter.checkpoint`,
every ``flush_period`` seconds). :func:`reindex` reads every complete record of the
storage file in order -- schemas, channels, chunks and their messages -- up to the first
incomplete one, and rewrites the bag in place: a complete MCAP (or sqlite3 database) and
a ``metadata.yaml`` with the true counts. The original file is kept next to it with the
suffix ``.orig``. A sqlite3 bag is committed at each checkpoint and is recovered from its
tables.
"""

from pathlib import Path
import shutil
import sqlite3
import struct
import tempfile

from uuv_smc.bag.topics import typestore
from uuv_smc.bag.writer import BagWriter
from uuv_smc.core.errors import BagError

_MAGIC = b'\x89MCAP0\r\n'
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x03, 0x04, 0x05, 0x06


def _string(buf, pos):
    (n,) = struct.unpack_from('<I', buf, pos)
    return bytes(buf[pos + 4:pos + 4 + n]).decode('utf-8'), pos + 4 + n


def _records(buf, pos, end):
    """Yield ``(opcode, content)`` of the complete records in ``buf[pos:end]``."""
    while pos + 9 <= end:
        op = buf[pos]
        (length,) = struct.unpack_from('<Q', buf, pos + 1)
        if pos + 9 + length > end:
            return
        yield op, buf[pos + 9:pos + 9 + length]
        pos += 9 + length


class _Scan:
    """What a scan of a (possibly truncated) MCAP file found."""

    def __init__(self):
        self.schemas = {}       # id -> message type name
        self.channels = {}      # id -> (topic, msgtype, latched)
        self.messages = []      # (channel id, log time ns, bytes)
        self.skipped = 0        # messages of unknown channels or compressed chunks

    def record(self, op, content):
        if op == _OP_SCHEMA:
            (sid,) = struct.unpack_from('<H', content, 0)
            name, _ = _string(content, 2)
            self.schemas[sid] = name
        elif op == _OP_CHANNEL:
            cid, sid = struct.unpack_from('<HH', content, 0)
            topic, pos = _string(content, 4)
            _, pos = _string(content, pos)       # message encoding (cdr)
            metadata = bytes(content[pos:])
            self.channels[cid] = (topic, self.schemas.get(sid, ''),
                                  b'transient_local' in metadata)
        elif op == _OP_MESSAGE:
            cid, _, log_time = struct.unpack_from('<HIQ', content, 0)
            if cid in self.channels:
                self.messages.append((cid, log_time, bytes(content[22:])))
            else:
                self.skipped += 1
        elif op == _OP_CHUNK:
            pos = 24                              # start, end, uncompressed size
            pos += 4                              # crc
            compression, pos = _string(content, pos)
            (size,) = struct.unpack_from('<Q', content, pos)
            data = content[pos + 8:pos + 8 + size]
            if compression == 'zstd':
                import zstandard
                data = zstandard.ZstdDecompressor().decompress(bytes(data))
            elif compression:
                self.skipped += 1
                return
            for sub_op, sub in _records(memoryview(data), 0, len(data)):
                self.record(sub_op, sub)


def scan_mcap(path):
    """
    Read every complete record of an MCAP file, ignoring a missing summary and footer.

    Returns
    -------
    _Scan
        ``channels`` (id -> topic, type, latched) and ``messages`` (id, log time, bytes)
        in file order.

    Raises
    ------
    BagError
        If the file does not start like an MCAP file.

    """
    buf = memoryview(Path(path).read_bytes())
    if bytes(buf[:8]) != _MAGIC:
        raise BagError(f'{path}: not an MCAP file (bad magic)')
    scan = _Scan()
    for op, content in _records(buf, 8, len(buf)):
        try:
            scan.record(op, content)
        except (struct.error, UnicodeDecodeError, ValueError):
            break                                 # garbage: keep what came before
    return scan


def _scan_sqlite(path):
    scan = _Scan()
    conn = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
    try:
        for cid, name, msgtype, qos in conn.execute(
                'SELECT id, name, type, offered_qos_profiles FROM topics'):
            scan.channels[cid] = (name, msgtype, 'transient_local' in (qos or ''))
        for cid, t_ns, data in conn.execute(
                'SELECT topic_id, timestamp, data FROM messages ORDER BY id'):
            scan.messages.append((cid, t_ns, bytes(data)))
    except sqlite3.DatabaseError as exc:
        raise BagError(f'{path}: cannot read the sqlite3 storage: {exc}') from None
    finally:
        conn.close()
    return scan


def reindex(path):
    """
    Rewrite a rosbag2 directory from what its storage file holds (``--reindex``).

    Parameters
    ----------
    path : str or os.PathLike
        The bag directory (one ``.mcap`` or ``.db3`` file in it).

    Returns
    -------
    dict
        ``messages`` (recovered), ``topics`` (count per topic), ``skipped`` (messages of
        unknown type or channel), ``original`` (path of the kept original file).

    Raises
    ------
    BagError
        If the directory holds no storage file, was reindexed already, or nothing in it
        can be read.

    """
    path = Path(path)
    if not path.is_dir():
        raise BagError(f'{path}: no such bag directory')
    files = sorted(path.glob('*.mcap')) + sorted(path.glob('*.db3'))
    if len(files) != 1:
        raise BagError(f'{path}: expected one .mcap or .db3 file, found {len(files)}')
    data_file = files[0]
    original = data_file.with_name(data_file.name + '.orig')
    if original.exists():
        raise BagError(f'{path}: {original.name} exists: reindexed already')
    storage = 'mcap' if data_file.suffix == '.mcap' else 'sqlite3'
    scan = scan_mcap(data_file) if storage == 'mcap' else _scan_sqlite(data_file)
    known = typestore().types
    usable = {cid: c for cid, c in scan.channels.items() if c[1] in known}
    if not usable:
        raise BagError(f'{path}: no readable topic in {data_file.name}')
    tmp_parent = Path(tempfile.mkdtemp(prefix='.reindex-', dir=path.parent))
    try:
        new = tmp_parent / path.name
        counts = {}
        skipped = scan.skipped
        with BagWriter(new, storage=storage) as out:
            for topic, msgtype, latched in usable.values():
                out.add_topic(topic, msgtype, latched=latched)
                counts.setdefault(topic, 0)
            for cid, t_ns, raw in scan.messages:
                if cid not in usable:
                    skipped += 1
                    continue
                out.write_raw(usable[cid][0], t_ns, raw)
                counts[usable[cid][0]] += 1
        data_file.replace(original)
        for suffix in ('-journal', '-wal', '-shm'):   # sqlite3 side files go with it
            side = data_file.with_name(data_file.name + suffix)
            if side.exists():
                side.replace(original.with_name(original.name + suffix))
        for item in new.iterdir():
            shutil.move(str(item), str(path / item.name))
    finally:
        shutil.rmtree(tmp_parent, ignore_errors=True)
    return {'messages': sum(counts.values()), 'topics': counts, 'skipped': skipped,
            'original': original}
