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
Checksums of the storage files of a bag: stored by the writer, checked by the reader.

:class:`~uuv_smc.bag.writer.BagWriter` stores them, :func:`~uuv_smc.bag.reader.read_bag`
checks them.

MCAP carries three kinds of CRC-32 (``zlib.crc32``; 0 means "not computed"): each Chunk
record the CRC of its uncompressed records, the Data End record the CRC of every byte
from the start of the file to the Data End record (schemas, channels, chunks and their
message indexes), and the Footer the CRC of the summary section. The ``rosbags`` writer
leaves all three 0, so a damaged message inside a chunk decoded to a different, silent
score. :func:`seal_chunks` makes a ``rosbags`` MCAP writer store each chunk's CRC as it
closes the chunk (also at the recorder's checkpoints, so a killed recorder's chunks have
theirs), and :func:`seal_mcap` fills the two others once the file is closed.

:func:`check_storage` verifies what a file carries and returns one warning per failed
check, saying what is damaged and what is not read. A chunk whose CRC fails is refused
by the ``rosbags`` reader as well: its messages and those after it are not read (the
reader's per-topic warnings count them). A sqlite3 bag has no checksum: only damage to
the database structure (``PRAGMA quick_check``) can be detected, not changed bytes inside
a message.
"""

import mmap
from pathlib import Path
import sqlite3
import struct
import zlib

MAGIC = b'\x89MCAP0\r\n'
_OP_FOOTER, _OP_CHUNK, _OP_DATA_END = 0x02, 0x06, 0x0F
_FOOTER_SIZE = 1 + 8 + 20          # opcode, length, summary_start, offset_start, crc
_DATA_END_SIZE = 1 + 8 + 4
_CHUNK_CRC_AT = 1 + 8 + 24         # opcode, length, start/end time, uncompressed size
_BLOCK = 1 << 23                   # CRC computed over 8 MiB slices


def _crc(buf, start, end, value=0):
    for pos in range(start, end, _BLOCK):
        value = zlib.crc32(buf[pos:min(end, pos + _BLOCK)], value)
    return value


def seal_chunks(storage):
    """
    Make a ``rosbags`` MCAP storage writer store the CRC of every chunk it closes.

    Parameters
    ----------
    storage : object
        The ``storage`` of an open ``rosbags.rosbag2.Writer`` with the MCAP plugin (its
        ``close_chunk`` writes the pending chunk at the end of ``bio``).

    """
    close_chunk = storage.close_chunk

    def close_chunk_with_crc():
        crc = zlib.crc32(storage.chunk.bio.getvalue())
        start = storage.bio.tell()
        close_chunk()
        end = storage.bio.tell()
        storage.bio.seek(start + _CHUNK_CRC_AT)
        storage.bio.write(struct.pack('<I', crc))
        storage.bio.seek(end)

    storage.close_chunk = close_chunk_with_crc


def _footer(buf):
    """Return ``(position, summary_start)`` of the footer of ``buf``, or None."""
    pos = len(buf) - len(MAGIC) - _FOOTER_SIZE
    if pos < len(MAGIC) or bytes(buf[-len(MAGIC):]) != MAGIC or buf[pos] != _OP_FOOTER:
        return None
    (summary_start,) = struct.unpack_from('<Q', buf, pos + 9)
    return pos, summary_start


def _data_end(buf, footer):
    """Return the position of the Data End record before ``footer``, or None."""
    pos = (footer[1] or footer[0]) - _DATA_END_SIZE
    if pos < len(MAGIC) or buf[pos] != _OP_DATA_END:
        return None
    return pos


def seal_mcap(path):
    """
    Fill the data-section and summary CRCs of a closed MCAP file (in place).

    Parameters
    ----------
    path : str or os.PathLike
        The ``.mcap`` file; left alone if it does not end with a footer.

    """
    with open(path, 'r+b') as f, mmap.mmap(f.fileno(), 0) as buf:
        footer = _footer(buf)
        data_end = None if footer is None else _data_end(buf, footer)
        if data_end is None:
            return
        struct.pack_into('<I', buf, data_end + 9, _crc(buf, 0, data_end))
        if footer[1]:
            struct.pack_into('<I', buf, footer[0] + 25, _crc(buf, footer[1], footer[0] + 25))
        buf.flush()


def _chunks(buf, end):
    """Yield ``(position, start_ns, end_ns, stored CRC, computed CRC)`` of the chunks."""
    pos = len(MAGIC)
    while pos + 9 <= end:
        op = buf[pos]
        (length,) = struct.unpack_from('<Q', buf, pos + 1)
        if pos + 9 + length > end:
            return
        if op == _OP_CHUNK:
            t0, t1, _, stored = struct.unpack_from('<QQQI', buf, pos + 9)
            (n,) = struct.unpack_from('<I', buf, pos + _CHUNK_CRC_AT + 4)
            compression = bytes(buf[pos + _CHUNK_CRC_AT + 8:pos + _CHUNK_CRC_AT + 8 + n])
            at = pos + _CHUNK_CRC_AT + 8 + n
            (size,) = struct.unpack_from('<Q', buf, at)
            data = buf[at + 8:at + 8 + size]
            if compression == b'zstd':
                import zstandard
                data = zstandard.ZstdDecompressor().decompress(bytes(data))
            elif compression:
                data = None          # lz4 ...: left to the reader
            if stored and data is not None:
                yield pos, t0, t1, stored, zlib.crc32(data)
        pos += 9 + length


def check_mcap(path):
    """
    Verify the CRCs an MCAP file carries.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.mcap`` file.

    Returns
    -------
    list of str
        One warning per failed check (empty when every CRC present matches).

    """
    path = Path(path)
    warnings = []
    with open(path, 'rb') as f:
        if path.stat().st_size < 2 * len(MAGIC):
            return warnings            # the reader says what is wrong with it
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            footer = _footer(buf)
            data_end = None if footer is None else _data_end(buf, footer)
            bad_chunks = 0
            try:
                for pos, t0, t1, stored, crc in _chunks(buf, data_end or len(buf)):
                    if crc != stored:
                        bad_chunks += 1
                        warnings.append(
                            f'{path.name}: the chunk at byte {pos} (log time {t0 * 1e-9:.3f} '
                            f'to {t1 * 1e-9:.3f} s) fails its CRC check (damaged): its '
                            'messages and those after it are not read')
            except (struct.error, ValueError, ImportError) as exc:
                warnings.append(f'{path.name}: the record structure is damaged ({exc})')
            if data_end is not None:
                (stored,) = struct.unpack_from('<I', buf, data_end + 9)
                if stored and _crc(buf, 0, data_end) != stored and not bad_chunks:
                    warnings.append(
                        f'{path.name}: the data section fails its CRC check outside the '
                        'message chunks (schema, channel or message index records '
                        'damaged); the messages pass theirs and are read')
            if footer is not None and footer[1]:
                (stored,) = struct.unpack_from('<I', buf, footer[0] + 25)
                if stored and _crc(buf, footer[1], footer[0] + 25) != stored:
                    warnings.append(
                        f'{path.name}: the summary fails its CRC check (index and '
                        'message counts damaged); the messages are read from the chunks')
    return warnings


def check_sqlite(path):
    """
    Check the structure of a sqlite3 bag (``PRAGMA quick_check``; it has no checksums).

    Parameters
    ----------
    path : str or os.PathLike
        The ``.db3`` file.

    Returns
    -------
    list of str
        One warning when the database structure is damaged, else empty.

    """
    path = Path(path)
    try:
        conn = sqlite3.connect(f'file:{path}?mode=ro', uri=True)
        try:
            rows = [r[0] for r in conn.execute('PRAGMA quick_check(5)')]
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        return [f'{path.name}: the database is damaged ({exc})']
    if rows == ['ok']:
        return []
    return [f'{path.name}: the database structure is damaged ({"; ".join(rows)}); '
            'what it still yields is read']


def check_storage(path):
    """
    Verify every storage file of a bag directory (or a lone storage file).

    Parameters
    ----------
    path : str or os.PathLike
        The bag directory, or a lone ``.mcap`` / ``.db3`` file.

    Returns
    -------
    list of str
        The warnings of :func:`check_mcap` and :func:`check_sqlite`, file by file.

    """
    warnings = []
    path = Path(path)
    for item in [path] if path.is_file() else sorted(path.iterdir()):
        if item.suffix == '.mcap':
            warnings += check_mcap(item)
        elif item.suffix == '.db3':
            warnings += check_sqlite(item)
    return warnings
