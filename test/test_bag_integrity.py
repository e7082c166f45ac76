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

"""Bag checksums: written by BagWriter, checked by read_bag, named in the warnings."""

import json
from pathlib import Path
import struct

import pytest
from test_evaluate_bag import write_run
from uuv_smc.bag import integrity
from uuv_smc.tools import evaluate_bag


def _records(raw):
    """Return ``{opcode: [position, ...]}`` of the records of the data section and summary."""
    footer = integrity._footer(raw)
    out = {}
    for start, end in ((8, integrity._data_end(raw, footer)), (footer[1], footer[0])):
        pos = start
        while pos < end:
            (length,) = struct.unpack_from('<Q', raw, pos + 1)
            out.setdefault(raw[pos], []).append(pos)
            pos += 9 + length
    return out


def _evaluate(capsys, bag):
    code = evaluate_bag.main([str(bag), '--json', '-', '--no-progress'])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope='module')
def chunked(tmp_path_factory):
    """Write a 2 s run (101 odometry messages) in chunks of 40; return it with its metrics."""
    bag = write_run(tmp_path_factory.mktemp('chunked') / 'run', duration=2.0,
                    checkpoint_every=40)
    (data_file,) = Path(bag).glob('*.mcap')
    code = evaluate_bag.main([str(bag), '--json', str(bag) + '.json', '--no-progress'])
    assert code == 0
    return bag, data_file.read_bytes(), json.loads(Path(str(bag) + '.json').read_text())[0]


def test_writer_stores_every_crc_and_they_check(chunked):
    bag, raw, _ = chunked
    records = _records(raw)
    assert len(records[0x06]) == 3
    for pos in records[0x06]:
        assert struct.unpack_from('<I', raw, pos + 33)[0] != 0      # chunk CRC
    footer = integrity._footer(raw)
    assert struct.unpack_from('<I', raw, integrity._data_end(raw, footer) + 9)[0] != 0
    assert struct.unpack_from('<I', raw, footer[0] + 25)[0] != 0     # summary CRC
    assert integrity.check_storage(bag) == []


# (record opcode, index of the record, what the warning names): bytes changed outside the
# chunks leave the messages intact, so the score is the clean one, with a warning.
@pytest.mark.parametrize('opcode, index, named', [
    (0x07, 1, 'data section'),          # a message index record
    (0x0C, 0, 'data section'),          # the metadata record
    (0x0E, 0, 'summary'),               # a summary offset record
])
def test_bytes_changed_outside_the_chunks_are_named(chunked, tmp_path, capsys, opcode,
                                                    index, named):
    bag, raw, clean = chunked
    clean = dict(clean)
    pos = _records(raw)[opcode][index] + 9 + 4
    damaged = bytearray(raw)
    damaged[pos] ^= 0x5A
    target = tmp_path / 'run'
    target.mkdir()
    (target / 'run.mcap').write_bytes(damaged)
    (target / 'metadata.yaml').write_bytes((Path(bag) / 'metadata.yaml').read_bytes())
    code, out, err = _evaluate(capsys, target)
    assert code == 0, err
    lines = [x for x in err.splitlines() if 'CRC' in x]
    assert lines and all(named in x for x in lines), err
    (result,) = json.loads(out)
    for key in ('bag', 'notes'):      # the path, and the notes that carry the warning
        del result[key], clean[key]
    assert result == clean


def test_a_damaged_chunk_is_refused_with_what_follows(chunked, tmp_path, capsys):
    # 9 bytes changed in the middle of the second chunk (odometry 40 to 79): the first 40
    # messages are scored, the warnings name the chunk and count the 61 skipped.
    bag, raw, clean = chunked
    first, second, _ = _records(raw)[0x06]
    pos = (second + _records(raw)[0x06][2]) // 2
    damaged = raw[:pos] + bytes(9) + raw[pos + 9:]
    assert damaged != raw
    target = tmp_path / 'run'
    target.mkdir()
    (target / 'run.mcap').write_bytes(damaged)
    (target / 'metadata.yaml').write_bytes((Path(bag) / 'metadata.yaml').read_bytes())
    code, out, err = _evaluate(capsys, target)
    assert code == 0, err
    assert f'chunk at byte {second}' in err and 'fails its CRC check' in err
    assert '/odom: 40 of 101 messages readable' in err and '61 skipped' in err
    (result,) = json.loads(out)
    assert result['odom_messages'] == 40


def test_a_sqlite_bag_with_a_damaged_page_is_scored_with_a_warning(tmp_path, capsys):
    # sqlite3 has no checksum: only its structure can be checked (a changed byte inside a
    # message is not detectable). A damaged b-tree page the reader does not need: the
    # score comes with a warning that the database is damaged.
    bag = write_run(tmp_path / 'run', duration=2.0, storage='sqlite3')
    (data_file,) = Path(bag).glob('*.db3')
    assert integrity.check_sqlite(data_file) == []
    raw = bytearray(data_file.read_bytes())
    page = int.from_bytes(raw[16:18], 'big')
    raw[2 * page] = 0x77                   # the b-tree page type of page 3
    data_file.write_bytes(raw)
    assert 'damaged' in integrity.check_sqlite(data_file)[0]
    code, out, err = _evaluate(capsys, bag)
    assert code == 0, err
    assert 'warning: run.db3: the database is damaged' in err
