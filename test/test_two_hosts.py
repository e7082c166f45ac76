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
Plant and controller on two hosts (network namespaces); the link cut for 2 s and restored.

Needs root for ``ip netns`` (the development and CI machines run the suite as root);
the namespaces are deleted when the test ends, also when it fails.
"""

import two_hosts


def test_ip_netns_works_here():
    ok, reason = two_hosts.available()
    assert ok, f'ip netns is needed by the two-host test: {reason}'


def test_link_cut_times_out_both_sides_and_control_resumes(ros_env, tmp_path):
    result = two_hosts.link_cut(ros_env, tmp_path, cut_seconds=2.0,
                                plant_args=['-p', 'cmd_timeout:=0.5'])
    controller_log = open(result['logs']['controller']).read()
    assert result['answers_before'] > 50, controller_log
    plant_log = open(result['logs']['plant']).read()
    # during the cut: the controller's odom_timeout fired (zero wrench), the plant's
    # cmd_timeout too (zero input: it does not hold the last wrench) ...
    assert result['controller_timeout_after_cut'] is not None, controller_log
    assert result['plant_timeout_after_cut'] is not None, plant_log
    # ... and after the restore control resumed on fresh odometry
    assert result['controller_back_after_restore'] is not None, controller_log
    assert result['first_answer_after'] is not None
    left = two_hosts._ip('netns', 'list').stdout.split()
    assert not set(result['namespaces']) & set(left), left
