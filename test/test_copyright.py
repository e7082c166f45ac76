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
Copyright and license check, as ament_copyright runs it in ros2/demos.

``ament_copyright`` is not published on PyPI; where it is installed (a ROS 2 machine) the
test runs it, elsewhere it runs the same check of the project's own rule: every Python
file starts with a copyright line and the Apache-2.0 license notice.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTICE = [
    '# Licensed under the Apache License, Version 2.0 (the "License");',
    '# you may not use this file except in compliance with the License.',
]


def _python_files():
    skip = {'.venv', 'build', 'install', 'log', '.git', 'output'}
    for path in sorted(ROOT.rglob('*.py')):
        if not skip.intersection(path.relative_to(ROOT).parts):
            yield path


def _missing_notice():
    bad = []
    for path in _python_files():
        head = path.read_text(encoding='utf-8').splitlines()[:9]
        if head and head[0].startswith('#!'):
            head = head[1:]  # a shebang may precede the notice, as for ament_copyright
        if not head or not head[0].startswith('# Copyright ') or \
                not all(line in head for line in NOTICE):
            bad.append(str(path.relative_to(ROOT)))
    return bad


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    try:
        from ament_copyright.main import main
    except ImportError:
        main = None
    if main is not None:
        rc = main(argv=['.', 'test'])
        assert rc == 0, 'Found errors'
    files = list(_python_files())
    assert files, 'no Python files found: the check would pass vacuously'
    bad = _missing_notice()
    assert not bad, 'files without copyright and Apache-2.0 notice:\n' + '\n'.join(bad)
