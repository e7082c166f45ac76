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
No import cycle between the modules of ``uuv_smc/tools`` (function-level imports included).

A cycle hidden in a function body still ties the two modules together: neither can be
read, moved or tested without the other. What two tools share lives in a module both
import (``tools/demo_common.py`` for the demo and its ``--identify`` part).
"""

import ast
from pathlib import Path

import pytest

TOOLS = Path(__file__).resolve().parent.parent / 'uuv_smc' / 'tools'
PREFIX = 'uuv_smc.tools.'


def _imported_tools(source, known):
    """Return the modules of ``known`` that ``source`` (a tools module) imports."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 1:             # from . import x / from .x import y
                base = PREFIX + node.module if node.module else PREFIX[:-1]
            elif node.level == 0 and node.module:
                base = node.module
            else:
                continue
            names = [base] + [f'{base}.{alias.name}' for alias in node.names]
        else:
            continue
        for name in names:
            if name.startswith(PREFIX):
                module = name[len(PREFIX):].split('.')[0]
                if module in known:
                    found.add(module)
    return found


def import_graph(sources):
    """Return ``{module: set of tools modules it imports}`` of ``{module: source}``."""
    return {name: _imported_tools(text, set(sources)) - {name}
            for name, text in sources.items()}


def find_cycle(graph):
    """Return one import cycle of ``graph`` as a list ``[a, b, ..., a]``, or None."""
    state = {}

    def visit(name, path):
        state[name] = 'open'
        path.append(name)
        for dep in sorted(graph[name]):
            if state.get(dep) == 'open':
                return path[path.index(dep):] + [dep]
            if dep not in state:
                cycle = visit(dep, path)
                if cycle:
                    return cycle
        path.pop()
        state[name] = 'done'
        return None

    for name in sorted(graph):
        if name not in state:
            cycle = visit(name, [])
            if cycle:
                return cycle
    return None


def test_the_tools_import_no_cycle():
    sources = {p.stem: p.read_text(encoding='utf-8') for p in sorted(TOOLS.glob('*.py'))}
    assert {'demo', 'identify_demo', 'study', 'evaluate_bag'} <= set(sources)
    graph = import_graph(sources)
    assert 'scenario' in graph['demo']      # the graph is not vacuous
    cycle = find_cycle(graph)
    assert cycle is None, 'import cycle in uuv_smc/tools: ' + ' -> '.join(cycle)


@pytest.mark.parametrize('sources, cycle', [
    # a function-level import closes the cycle
    ({'a': 'from uuv_smc.tools import b\n',
      'b': 'def f():\n    from uuv_smc.tools.a import X\n'}, ['a', 'b', 'a']),
    ({'a': 'import uuv_smc.tools.b\n', 'b': 'from . import c\n',
      'c': 'def g():\n    from .a import Y\n'}, ['a', 'b', 'c', 'a']),
    ({'a': 'from uuv_smc.tools import b, c\n', 'b': 'import numpy\n',
      'c': 'from uuv_smc.tools.b import Z\nfrom uuv_smc.core import study\n'}, None),
    ({'a': 'from uuv_smc.tools.a_helpers import H\n', 'a_helpers': ''}, None),
])
def test_cycle_finder(sources, cycle):
    assert find_cycle(import_graph(sources)) == cycle
