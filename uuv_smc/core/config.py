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
Locate the package's ``config/`` folder and resolve configuration names to files.

On a colcon install the files are in ``share/uuv_smc/config`` (found through the ament
index); in a source checkout or an editable ``pip install -e .`` they are in the
repository's ``config/`` folder next to the ``uuv_smc`` package.
"""

import os
from pathlib import Path

from uuv_smc.core.errors import UuvSmcError
import yaml


class ConfigNotFoundError(UuvSmcError, FileNotFoundError):
    """A configuration name or path does not resolve to an existing file."""


def config_dir():
    """
    Return the folder holding the package's YAML configuration files.

    Returns
    -------
    pathlib.Path
        ``share/uuv_smc/config`` when the package is installed in an ament prefix,
        else the ``config/`` folder of the source tree.

    Raises
    ------
    ConfigNotFoundError
        If neither location exists.

    """
    source = Path(__file__).resolve().parents[2] / 'config'
    if source.is_dir():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory
        from ament_index_python.packages import PackageNotFoundError
    except ImportError:  # pragma: no cover - ament_index_python ships with rclpy
        get_package_share_directory = None
    if get_package_share_directory is not None:
        try:
            share = Path(get_package_share_directory('uuv_smc')) / 'config'
            if share.is_dir():
                return share
        except (PackageNotFoundError, ValueError):
            pass
    raise ConfigNotFoundError(
        'cannot find the uuv_smc config folder: neither the ament index entry '
        f'share/uuv_smc/config nor the source folder {source} exists')


def resolve_config(name_or_path):
    """
    Resolve a configuration file given by name or by path.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        An existing file path, or the name of a file in :func:`config_dir` with or
        without its ``.yaml`` suffix (``'bluerov2_heavy'``).

    Returns
    -------
    pathlib.Path
        The absolute path of the file.

    Raises
    ------
    ConfigNotFoundError
        If no such file exists; the message lists the available names.

    """
    text = os.fspath(name_or_path)
    if not text:
        raise ConfigNotFoundError('empty configuration name')
    path = Path(text).expanduser()
    if path.is_file():
        return path.resolve()
    folder = config_dir()
    for candidate in (folder / text, folder / (text + '.yaml')):
        if candidate.is_file():
            return candidate
    available = ', '.join(sorted(p.stem for p in folder.glob('*.yaml')))
    raise ConfigNotFoundError(
        f'configuration {text!r} is neither a file nor a name in {folder} '
        f'(available: {available})')


def _flatten(d, prefix=''):
    out = {}
    for key, value in d.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(_flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def read_ros_params(params_path, node_name='smc_controller'):
    """
    Read the parameters of one node from a ROS 2 ``--params-file``.

    Parameters
    ----------
    params_path : str or os.PathLike
        The YAML file (``<node>: {ros__parameters: {...}}``, nested or dotted names).
    node_name : str
        Node whose section to use: ``/**`` and wildcard sections apply first, then a
        section whose last name component is ``node_name``; a file with a single node
        section is used whatever its name.

    Returns
    -------
    dict
        Dotted parameter names to values (``'smc.lambda': [...]``).

    Raises
    ------
    UuvSmcError
        If the file cannot be read or holds no ``ros__parameters`` section.

    """
    try:
        doc = yaml.safe_load(Path(params_path).read_text(encoding='utf-8'))
    except (OSError, yaml.YAMLError) as exc:
        raise UuvSmcError(f'cannot read parameters file {params_path}: {exc}') from None
    if not isinstance(doc, dict):
        raise UuvSmcError(f'{params_path}: not a ROS parameters file')
    sections = {k: v['ros__parameters'] for k, v in doc.items()
                if isinstance(v, dict) and isinstance(v.get('ros__parameters'), dict)}
    if not sections:
        raise UuvSmcError(f'{params_path}: no <node>: ros__parameters: section')
    params = {}
    wild = [k for k in sections if '*' in k]
    named = [k for k in sections if '*' not in k and k.rstrip('/').split('/')[-1] == node_name]
    if not named and len(sections) - len(wild) == 1:
        named = [k for k in sections if '*' not in k]
    for key in wild + named:
        params.update(_flatten(sections[key]))
    if not wild + named:
        raise UuvSmcError(f'{params_path}: no section for node {node_name!r} '
                          f'(sections: {", ".join(sections)})')
    return params
