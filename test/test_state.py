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

"""Desired-state helpers: distance between references and the continuity rule."""

import math

import numpy as np
import pytest

from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.state import continues
from uuv_smc.core.geometry.state import CONTINUITY_ANGLE_RAD
from uuv_smc.core.geometry.state import CONTINUITY_POSITION_M
from uuv_smc.core.geometry.state import desired_distance
from uuv_smc.core.geometry.state import DesiredState


def test_distance_is_position_and_rotation_angle():
    a = DesiredState(p=[1.0, 2.0, 3.0], q=quat_from_euler(0.0, 0.0, 0.2))
    b = DesiredState(p=[1.0, 2.0, 5.0], q=-quat_from_euler(0.0, 0.0, 0.5))  # -q: same attitude
    position, angle = desired_distance(a, b)
    assert position == pytest.approx(2.0, abs=1e-12)
    assert angle == pytest.approx(0.3, abs=1e-9)


@pytest.mark.parametrize('dp, dyaw, expected', [
    (0.0, 0.0, True),
    (0.5 * CONTINUITY_POSITION_M, 0.5 * CONTINUITY_ANGLE_RAD, True),
    (2.0 * CONTINUITY_POSITION_M, 0.0, False),
    (0.0, 2.0 * CONTINUITY_ANGLE_RAD, False),
    (0.0, 2.0 * math.pi - 0.5 * CONTINUITY_ANGLE_RAD, True),  # yaw wrap is no jump
])
def test_continuity_rule(dp, dyaw, expected):
    old = DesiredState(p=[3.0, -1.0, 2.0], q=quat_from_euler(0.1, 0.0, 3.1))
    new = DesiredState(p=old.p + np.array([dp, 0.0, 0.0]),
                       q=quat_from_euler(0.1, 0.0, 3.1 + dyaw), v=[5.0, 0.0, 0.0])
    assert continues(old, new) is expected
