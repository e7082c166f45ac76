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
The package is layered core <- bag <- nodes <- tools: no module imports a layer above its own.

``core`` is pure numpy (checked in ``test_core_purity.py``), ``bag`` (rosbag2 I/O with
``rosbags``) needs no ROS install, ``nodes`` are the rclpy nodes, ``tools`` the command
lines and the scenario runner. ``progress`` is a leaf helper any layer may use.
"""

import ast
from pathlib import Path
import subprocess
import sys

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / 'uuv_smc'

#: Which parts of uuv_smc each part may import (function-level imports included).
ALLOWED = {
    'core': {'core'},
    'progress': set(),
    'bag': {'core', 'progress', 'bag'},
    'nodes': {'core', 'progress', 'bag', 'nodes'},
}


def _part(path):
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imported_parts(path):
    """Return ``(line, part)`` for every ``uuv_smc.<part>`` import in the file."""
    tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
            if node.module == 'uuv_smc':
                names = [f'uuv_smc.{alias.name}' for alias in node.names]
        else:
            continue
        found += [(node.lineno, name.split('.')[1]) for name in names
                  if name.startswith('uuv_smc.')]
    return found


@pytest.mark.parametrize('part', sorted(ALLOWED))
def test_no_import_points_up(part):
    files = [p for p in sorted(PACKAGE.rglob('*.py')) if _part(p) == part]
    assert files, f'no module of uuv_smc.{part} found: the check would pass vacuously'
    bad = [f'{p.relative_to(PACKAGE.parent)}:{line} imports uuv_smc.{other}'
           for p in files for line, other in _imported_parts(p)
           if other not in ALLOWED[part]]
    assert not bad, 'layering violated:\n' + '\n'.join(bad)


def test_checker_sees_function_level_imports(tmp_path):
    probe = tmp_path / 'probe.py'
    probe.write_text('def f():\n    from uuv_smc.tools import demo\n'
                     'import uuv_smc.nodes.common\nfrom uuv_smc import bag\n')
    assert sorted(_imported_parts(probe)) == [(2, 'tools'), (3, 'nodes'), (4, 'bag')]


def test_bag_io_loads_no_ros():
    modules = sorted('uuv_smc.bag.' + p.stem for p in (PACKAGE / 'bag').glob('*.py'))
    assert len(modules) >= 4
    code = (
        'import importlib, sys\n'
        f'for name in {modules!r}:\n'
        '    importlib.import_module(name)\n'
        'import uuv_smc.bag.topics as t\n'
        't.typestore()\n'
        'bad = sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "rcl_interfaces")\n'
        '             or m.startswith(("uuv_smc.nodes", "uuv_smc.tools")))\n'
        'print(",".join(bad))\n'
    )
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, cwd=PACKAGE.parent)
    assert out.stdout.strip() == '', f'bag I/O imported ROS or upper layers: {out.stdout}'
