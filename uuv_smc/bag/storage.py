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
Open what the command lines take as a bag: a rosbag2 directory or a lone storage file.

A bag is a rosbag2 directory (``metadata.yaml`` and its storage files) or a lone
``.mcap`` / ``.db3`` file (a storage file copied out of its directory, or written by
another tool). ``rosbags`` (0.10 and later) opens both with its unified
:class:`rosbags.rosbag2.Reader`: a directory through its ``metadata.yaml``, a lone file
through that storage's own index (the MCAP summary, or a scan of the records when the
summary is missing; the sqlite3 tables), which hold the topics, types and message
counts the metadata would. So a lone file is read in place: nothing is copied or
rewritten (a ``--reindex`` into a temporary directory would copy the whole file and
silently repair a truncated one, hiding the damage the evaluator must report).

A storage file inside a rosbag2 directory is read as that directory (all its files).
Errors about storage that cannot be opened name the fix, ``bag_recorder --reindex DIR``
(:func:`uuv_smc.bag.recover.reindex`).
"""

from pathlib import Path

from uuv_smc.core.errors import BagError

#: Suffixes of the storage files a lone-file bag may have.
STORAGE_SUFFIXES = ('.mcap', '.db3')


def bag_location(path):
    """
    Return what ``path`` names: ``(path, lone)``.

    Parameters
    ----------
    path : str or os.PathLike
        A rosbag2 directory, a storage file inside one, or a lone ``.mcap``/``.db3`` file.

    Returns
    -------
    tuple
        ``(Path, bool)``: the directory (a storage file in a rosbag2 directory names its
        directory) or the lone file, and True for a lone file.

    Raises
    ------
    BagError
        If nothing is at ``path``, or it is neither a rosbag2 directory nor a storage
        file; a directory of storage files without ``metadata.yaml`` names the fix.

    """
    path = Path(path)
    if path.is_file() and path.suffix in STORAGE_SUFFIXES:
        if (path.parent / 'metadata.yaml').is_file():
            return path.parent, False
        return path, True
    if not path.exists():
        raise BagError(f'{path}: no such bag (a rosbag2 directory or a lone .mcap / .db3 '
                       'file)')
    if path.is_file():
        raise BagError(f'{path}: not a bag: expected a rosbag2 directory or a lone .mcap / '
                       f'.db3 file, got a {path.suffix or "suffix-less"} file')
    if not (path / 'metadata.yaml').is_file():
        hint = ''
        if storage_files(path):
            hint = f'; recreate it with `bag_recorder --reindex {path}`'
        raise BagError(f'{path}: not a rosbag2 directory (no metadata.yaml){hint}')
    return path, False


def storage_files(path):
    """Return the storage files of a bag directory, or the lone file itself (sorted)."""
    path = Path(path)
    if path.is_file():
        return [path]
    return sorted(p for p in path.iterdir() if p.suffix in STORAGE_SUFFIXES)


def reindex_hint(path, lone=False):
    """
    Return the fix of storage that cannot be opened or read, for an error message.

    Parameters
    ----------
    path : pathlib.Path
        The bag directory, or the lone storage file.
    lone : bool
        True for a lone file (``--reindex`` takes a directory: move it into one first).

    Returns
    -------
    str
        ``' (... `bag_recorder --reindex DIR`)'``, or ``''`` when there is no storage file
        to recover from.

    """
    if lone:
        folder = path.with_suffix('')
        return (f' (a recorder killed before closing it? recover it in a directory of its '
                f'own: `mkdir {folder} && mv {path} {folder}/ && bag_recorder --reindex '
                f'{folder}`)')
    if not storage_files(path):
        return ' (no .mcap or .db3 storage file in it: nothing to recover)'
    return (f' (a recorder killed before closing the bag, or its storage renamed? recover it '
            f'with `bag_recorder --reindex {path}`)')


def open_reader(path, reason):
    """
    Open a bag with the unified ``rosbags`` reader.

    Parameters
    ----------
    path : str or os.PathLike
        What :func:`bag_location` takes.
    reason : callable
        ``reason(exc) -> str``: the one-line text of a ``rosbags`` exception.

    Returns
    -------
    tuple
        ``(reader, path, lone)``: the open :class:`rosbags.rosbag2.Reader`, the bag
        (directory or lone file) and whether it is a lone file.

    Raises
    ------
    BagError
        If the bag cannot be located or opened; the message names the fix.

    """
    from rosbags.rosbag2 import Reader
    path, lone = bag_location(path)
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # noqa: B902 - rosbags raises several types for damaged bags
        raise BagError(f'{path}: cannot open bag: {reason(exc)}{reindex_hint(path, lone)}') \
            from None
    return reader, path, lone
