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

"""The scenario harness' pure helpers: ROS arguments and the plan's start pose."""

import math

import pytest

from uuv_smc.core.config import resolve_config
from uuv_smc.tools.scenario import node_arguments
from uuv_smc.tools.scenario import plant_start


def test_node_arguments_mirror_the_command_line():
    args = node_arguments('plant_rexrov', {'mode': 'lockstep', 'odom_rate': 100.0,
                                           'ideal_actuators': True, 'initial.position':
                                           [1.0, 2.0, -3.0]})
    assert args[:3] == ['--ros-args', '--params-file', str(resolve_config('plant_rexrov'))]
    assert args[3:] == ['-p', "mode:='lockstep'", '-p', 'odom_rate:=100.0',
                        '-p', 'ideal_actuators:=true',
                        '-p', 'initial.position:=[1.0, 2.0, -3.0]']


@pytest.mark.parametrize('config, position', [
    ('plant_bluerov2_heavy_current', [0.0, 0.0, -2.0]),
    ('plant_rexrov_current', [0.0, 0.0, -20.0]),
])
def test_plan_starts_where_the_simulator_starts(config, position):
    assert plant_start(config) == {'start.position': position, 'start.yaw': 0.0}


@pytest.mark.parametrize('orientation', [
    [0.1, -0.2, 2.5],                                    # roll, pitch, yaw
    [0.0, 0.0, math.sin(1.25), math.cos(1.25)],          # quaternion x, y, z, w
])
def test_start_yaw_from_either_orientation_form(orientation):
    start = plant_start('plant_bluerov2_heavy', {'initial.orientation': orientation})
    assert start['start.yaw'] == pytest.approx(2.5, abs=1e-12)
