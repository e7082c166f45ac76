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

"""Nearest-point reference on an untimed path (core.trajectory.polyline)."""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.core.trajectory.polyline import PolylineReference


def test_nearest_point_segment_fraction_and_attitude():
    q0 = quat_from_axis_angle([0, 0, 1], 0.0)
    q1 = quat_from_axis_angle([0, 0, 1], 1.0)
    ref = PolylineReference([[0, 0, 0], [4, 0, 0], [4, 4, 0]], [q0, q1, -q1])
    x = np.array([[1.0, 2.0, 0.0], [5.0, -1.0, 0.0], [3.0, 3.0, 1.0], [np.nan, 0, 0]])
    seg, frac, point = ref.nearest(x)
    assert_allclose(point[:3], [[1, 0, 0], [4, 0, 0], [4, 3, 0]], atol=1e-12)
    assert (seg[0], seg[2]) == (0, 1) and frac[0] == 0.25 and frac[2] == 0.75
    assert np.all(np.isnan(point[3]))
    out = ref.sample_many(np.zeros(4), x)
    # a quarter along the first leg: a quarter of the 1 rad turn
    assert_allclose(out['q'][0], quat_from_axis_angle([0, 0, 1], 0.25), atol=1e-12)
    assert_allclose(out['q'][2], q1, atol=1e-12)      # -q1 is the same attitude
    assert not np.any(out['v']) and out['p'].shape == (4, 3)


def test_single_waypoint_and_bad_input():
    ref = PolylineReference([1.0, 2.0, 3.0], [1.0, 0.0, 0.0, 0.0])
    out = ref.sample_many([0.0, 1.0], np.zeros((2, 3)))
    assert_allclose(out['p'], [[1, 2, 3], [1, 2, 3]], atol=0.0)
    with pytest.raises(TrajectoryError, match='measured positions'):
        ref.sample_many([0.0])
    with pytest.raises(TrajectoryError, match='finite'):
        PolylineReference([[0, 0, np.nan]], [[1, 0, 0, 0]])
