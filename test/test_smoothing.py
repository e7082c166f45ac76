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

"""Smoothed derivatives and pose velocities (core.smoothing)."""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations_batch import quat_exp_many
from uuv_smc.core.geometry.rotations_batch import quat_rotate_many
from uuv_smc.core.smoothing import continuous_quaternions
from uuv_smc.core.smoothing import pose_velocities
from uuv_smc.core.smoothing import smoothed_derivative

RNG = np.random.default_rng(7)


@pytest.mark.parametrize('window', [0.0, 0.3, 1.0])
def test_quadratic_is_differentiated_exactly_on_irregular_stamps(window):
    t = np.cumsum(RNG.uniform(0.01, 0.03, 200))
    y = np.stack([1.0 + 2.0 * t - 0.5 * t * t, -3.0 * t], axis=1)
    value, slope = smoothed_derivative(t, y, window)
    assert_allclose(value, y, atol=1e-9)
    assert_allclose(slope, np.stack([2.0 - t, np.full_like(t, -3.0)], axis=1), atol=1e-8)


def test_two_samples_and_bad_input():
    _, slope = smoothed_derivative([0.0, 2.0], [1.0, 5.0])
    assert_allclose(slope, [2.0, 2.0], atol=1e-12)
    with pytest.raises(UuvSmcError, match='at least 2'):
        smoothed_derivative([0.0], [1.0])
    with pytest.raises(UuvSmcError, match='strictly increasing'):
        smoothed_derivative([0.0, 1.0, 1.0], [1.0, 2.0, 3.0])


def test_noise_is_smoothed_by_a_wider_window():
    t = np.arange(2000) * 0.02
    y = 0.5 * t + RNG.normal(0.0, 0.005, t.size)
    errors = [np.std(smoothed_derivative(t, y, w)[1] - 0.5) for w in (0.0, 0.5, 2.0)]
    assert errors[0] > errors[1] > errors[2]


@pytest.mark.parametrize('body', [True, False])
def test_pose_velocities_of_a_constant_twist(body):
    # constant body angular velocity about a fixed axis, constant world velocity; the
    # quaternion sign flips at random (q and -q are the same attitude)
    t = np.cumsum(RNG.uniform(0.015, 0.025, 300))
    omega = np.array([0.1, -0.2, 0.3])
    v_world = np.array([0.5, 0.1, -0.2])
    q = quat_exp_many(t[:, None] * omega)
    p = t[:, None] * v_world
    signs = np.where(RNG.uniform(size=t.size) < 0.3, -1.0, 1.0)
    nu = pose_velocities(t, p, q * signs[:, None], window=0.3, body=body)
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    lin = quat_rotate_many(conj, v_world) if body else np.tile(v_world, (t.size, 1))
    # a fixed axis: omega is the same in body and world axes
    # body axes from the fitted attitude: its error O(1e-6) rotates the velocity
    assert_allclose(nu[:, :3], lin, atol=1e-5)
    assert_allclose(nu[:, 3:], np.tile(omega, (t.size, 1)), atol=1e-4)
    assert np.all(np.einsum('ij,ij->i', *(continuous_quaternions(q * signs[:, None])[k]
                                          for k in (slice(None, -1), slice(1, None))))
                  > 0.0)
