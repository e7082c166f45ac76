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

"""The package's one progress bar (evaluate_bag's message count, the scenario's sim time)."""

import io

import pytest

from uuv_smc.progress import ProgressBar
from uuv_smc.tools.scenario import _simulated


def _lines(stream):
    return [x for x in stream.getvalue().replace('\r', '\n').split('\n') if x]


def test_messages_bar_ends_its_line_once():
    out = io.StringIO()
    bar = ProgressBar('run', stream=out)
    for done in (10, 50, 100, 100):       # read_bag calls once more when it finishes
        bar(done, 100)
    lines = _lines(out)
    assert len(lines) == 3
    assert lines[-1].startswith('run: [' + '#' * 30 + '] 100.0% 100/100 msgs ')
    assert out.getvalue().count('\n') == 1 and out.getvalue().endswith('\n')


@pytest.mark.parametrize('total, shown', [(19, False), (20, True)])
def test_small_jobs_stay_silent(total, shown):
    out = io.StringIO()
    bar = ProgressBar('b', min_total=20, stream=out)
    bar(total // 2, total)
    bar(total, total)
    assert bool(out.getvalue()) is shown


def test_disabled_bar_draws_nothing():
    out = io.StringIO()
    bar = ProgressBar('b', 10.0, enabled=False, stream=out)
    bar.update(5.0)
    bar.update(10.0, force=True)
    assert out.getvalue() == ''


def test_period_throttles_but_the_final_update_is_drawn():
    out = io.StringIO()
    bar = ProgressBar('sim', 60.0, detail=_simulated, period=1e9, stream=out)
    for t in (0.0, 1.0, 2.0, 30.0):
        bar.update(t)
    bar.update(30.5, force=True)          # an interrupted run still ends its line
    lines = _lines(out)
    assert len(lines) == 2
    assert '  0.0/60 s simulated' in lines[0]
    assert lines[1].startswith('sim: [' + '#' * 15 + '.' * 15 + ']  50.8%   30.5/60 s')
    assert out.getvalue().endswith('\n')
