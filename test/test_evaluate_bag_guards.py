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
Issue 16 section 5: ``evaluate_bag`` says when its inputs do not fit the bag.

* ``--replay`` with another vehicle's params file: the recorded command's time at
  saturation was counted against that vehicle's thruster limits (0 s -> the whole run)
  without a word, and a replayed controller saturating where the recorded one did not
  went unmentioned.
* ``--trajectory-topic /odom`` (the state topic) said the topic held no messages.
"""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from test_evaluate_bag import _params_file
from test_evaluate_bag import _write_controlled_run
from test_evaluate_bag import write_run

from uuv_smc.bag.reader import read_bag
from uuv_smc.core.errors import BagError
from uuv_smc.tools import evaluate_bag


def _run(capsys, argv):
    code = evaluate_bag.main(argv + ['--no-progress'])
    out, err = capsys.readouterr()
    return code, out, err


def _warnings(ev):
    return [n for n in ev.notes if n.startswith('warning: replay')]


def _big_command(k):
    """Return a RexROV-sized command (hundreds of N), far beyond a BlueROV2's thrusters."""
    phase = 0.05 * k
    return np.array([400.0 + 200.0 * np.sin(phase), 300.0 * np.cos(phase), 150.0,
                     50.0, 80.0 * np.sin(phase), 60.0])


@pytest.mark.parametrize('spec', ['/odom', 'odom'])
def test_the_state_topic_is_refused_as_the_reference_with_the_reason(tmp_path, capsys, spec):
    bag = write_run(tmp_path / 'bag', duration=2.0)
    with pytest.raises(BagError, match=r"topic '/odom' is the state \(--odom-topic\); it "
                                       r'cannot also be the reference'):
        read_bag(bag, trajectory_topic=spec)
    code, out, err = _run(capsys, [str(bag), '--trajectory-topic', spec])
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and 'holds no messages' not in lines[0]
    for accepted in ('trajectory_msgs/msg/MultiDOFJointTrajectory', 'nav_msgs/msg/Path',
                     'geometry_msgs/msg/PoseStamped', 'nav_msgs/msg/Odometry'):
        assert accepted in lines[0]


def test_a_reference_of_the_wrong_type_names_the_accepted_types(tmp_path, capsys):
    bag = write_run(tmp_path / 'bag', duration=2.0)
    code, _, err = _run(capsys, [str(bag), '--trajectory-topic', '/cmd_wrench'])
    assert code == 1
    assert "'/cmd_wrench' has type geometry_msgs/msg/WrenchStamped, expected " \
        'trajectory_msgs/msg/MultiDOFJointTrajectory or nav_msgs/msg/Path' in err


def test_replay_of_another_vehicle_warns_about_the_saturation_time(tmp_path, capsys):
    bag = write_run(tmp_path / 'bag', duration=4.0, wrench=_big_command)
    params = _params_file(tmp_path / 'bluerov2.yaml')
    replay = evaluate_bag.load_replay(params)
    alone = evaluate_bag.evaluate(read_bag(bag))
    assert alone.metrics['saturation_time_s'] == 0.0
    ev = evaluate_bag.evaluate(read_bag(bag), replay=replay,
                               wrench_limits=replay.wrench_limits)
    # what the issue measured: 0 s becomes the whole run, now with a warning saying why
    assert_allclose(ev.metrics['saturation_time_s'], 4.0, atol=0.021)
    (warning,) = [w for w in _warnings(ev) if 'the recorded command exceeds' in w]
    assert "exceeds the thruster limits of 'bluerov2_heavy_wu'" in warning
    assert 'not for the recorded vehicle' in warning
    assert 'time at saturation (4.00 s) is counted against those limits' in warning
    code, _, err = _run(capsys, [str(bag), '--replay', str(params)])
    assert code == 0
    assert err.count('warning: replay: the recorded command exceeds') == 1
    # limits given on the command line: the time at saturation is not blamed on the replay
    code, _, err = _run(capsys, [str(bag), '--replay', str(params),
                                 '--wrench-limits', '1000', '1000', '1000', '500', '500',
                                 '500'])
    assert code == 0
    assert 'the recorded command exceeds' in err and 'counted against' not in err


def test_replayed_controller_saturating_where_the_recording_did_not(tmp_path):
    bag = _write_controlled_run(tmp_path / 'bag')
    stiff = _params_file(tmp_path / 'stiff.yaml', k=[200.0] * 6)
    ev = evaluate_bag.evaluate(read_bag(bag), replay=evaluate_bag.load_replay(stiff))
    (warning,) = _warnings(ev)
    assert 'the replayed controller saturates at the thruster limits of ' \
        "'bluerov2_heavy_wu'" in warning
    assert 'where the recorded command did not' in warning
    assert ev.metrics['replay_saturation_time_s'] > 0.5


def test_faithful_replay_warns_about_nothing(tmp_path):
    bag = _write_controlled_run(tmp_path / 'bag')
    replay = evaluate_bag.load_replay(_params_file(tmp_path / 'p.yaml'))
    ev = evaluate_bag.evaluate(read_bag(bag), replay=replay,
                               wrench_limits=replay.wrench_limits, allocator=replay.allocator)
    assert _warnings(ev) == []
    # it saturates, as the recording did, at the same samples
    assert ev.metrics['replay_saturation_time_s'] > 1.0
    assert_allclose(ev.metrics['replay_saturation_time_s'], ev.metrics['saturation_time_s'],
                    atol=1e-9)
