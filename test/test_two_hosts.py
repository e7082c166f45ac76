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
Plant and controller on two hosts (network namespaces); the link cut for 3 s and restored.

Needs root for ``ip netns`` (the development and CI machines run the suite as root);
the namespaces are deleted when the test ends, also when it fails.

The bounds are the nodes' timeouts plus :data:`MARGIN` for a loaded 2-core machine
(delivery, executor and scheduling latency); measured values are far below them
(docs/reliability.md: zero wrench 0.55 s, zero input 0.48 s, answers 0.05 s).
"""

import two_hosts

#: The controller's odom_timeout and the plant's cmd_timeout of the test (s).
ODOM_TIMEOUT = 0.5
CMD_TIMEOUT = 0.5
#: The plant's odometry period (50 Hz, its default) and the controller's watchdog period
#: (min(1 / zero_wrench_rate, odom_timeout / 2) with zero_wrench_rate 10 Hz) (s).
ODOM_PERIOD = 0.02
WATCHDOG_PERIOD = 0.1
#: Latency allowance of a loaded CI machine (s).
MARGIN = 1.5
CUT_SECONDS = 3.0
#: zero wrench from the controller after the cut: its timeout and one watchdog period
CONTROLLER_ZERO_BOUND = ODOM_TIMEOUT + WATCHDOG_PERIOD + MARGIN       # 2.1 s
#: zero input at the plant after the cut: its timeout and one step
PLANT_ZERO_BOUND = CMD_TIMEOUT + ODOM_PERIOD + MARGIN                 # 2.02 s
#: after the restore: one odometry to the controller and its answer back
RESTORE_BOUND = 2 * ODOM_PERIOD + MARGIN                              # 1.54 s


def test_ip_netns_works_here():
    ok, reason = two_hosts.available()
    assert ok, f'ip netns is needed by the two-host test: {reason}'


def test_link_cut_times_out_both_sides_and_control_resumes(ros_env, tmp_path):
    assert max(CONTROLLER_ZERO_BOUND, PLANT_ZERO_BOUND) < CUT_SECONDS
    result = two_hosts.link_cut(
        ros_env, tmp_path, cut_seconds=CUT_SECONDS,
        plant_args=['-p', f'cmd_timeout:={CMD_TIMEOUT}'],
        controller_args=['-p', f'odom_timeout:={ODOM_TIMEOUT}'])
    controller_log = open(result['logs']['controller']).read()
    plant_log = open(result['logs']['plant']).read()
    assert result['answers_before'] > 50, controller_log
    # before the cut the plant was driven (so that a zero input afterwards means something)
    assert result['plant_input_before_cut'] > 0.0, plant_log
    # during the cut: the controller published zero wrenches from odom_timeout on (and
    # nothing else until the restore), at zero_wrench_rate ...
    zero = result['controller_zero_after_cut']
    assert zero is not None and zero <= CONTROLLER_ZERO_BOUND, (zero, controller_log)
    assert result['controller_zeros_during_cut'] >= 5, controller_log
    # ... and the plant integrated a zero input from cmd_timeout on: it did not hold the
    # last wrench
    zero = result['plant_zero_after_cut']
    assert zero is not None and zero <= PLANT_ZERO_BOUND, (zero, plant_log)
    # after the restore: answers to fresh odometry reach the plant and drive it again
    # (the stale backlog delivered at the restore is zero or ignored)
    back = result['first_answer_after']
    assert back is not None and back <= RESTORE_BOUND, (back, controller_log)
    back = result['plant_input_back_after_restore']
    assert back is not None and back <= RESTORE_BOUND, (back, plant_log)
    left = two_hosts._ip('netns', 'list').stdout.split()
    assert not set(result['namespaces']) & set(left), left
