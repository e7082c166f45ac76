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

"""Tests of the body-frame tracking errors (docs/theory.md, section 2)."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.control.tracking import tracking_errors
from uuv_smc.core.geometry.rotations import attitude_error
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_multiply
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.state import DesiredState


def _actual(t):
    """Return an analytic actual motion (p, q) at time t."""
    p = np.array([0.3 * t, -0.2 * t * t, 0.1 * math.sin(t)])
    q = quat_from_euler(0.3 * math.sin(0.7 * t), 0.2 * math.cos(0.5 * t), 0.4 * t)
    return p, q


def _desired_pose(t):
    p = np.array([1.0 + math.cos(t), 2.0 * math.sin(0.5 * t), 0.5 * t])
    q = quat_from_euler(0.1 * t, -0.2 * math.sin(t), 2.5 + 0.8 * t)
    return p, q


def _conj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def _diff(f, t, h=1e-5):
    return (np.asarray(f(t + h)) - np.asarray(f(t - h))) / (2.0 * h)


def _body_rate(qf, t):
    """Return the body angular velocity of q(t) (2 vec(conj(q) q_dot))."""
    qd = _diff(qf, t)
    return 2.0 * quat_multiply(_conj(qf(t)), qd)[1:]


def _world_rate(qf, t):
    qd = _diff(qf, t)
    return 2.0 * quat_multiply(qd, _conj(qf(t)))[1:]


def _desired(t):
    p, q = _desired_pose(t)
    v = _diff(lambda s: _desired_pose(s)[0], t)
    a = _diff(lambda s: _diff(lambda r: _desired_pose(r)[0], s, 1e-4), t, 1e-4)
    w = _world_rate(lambda s: _desired_pose(s)[1], t)
    alpha = _diff(lambda s: _world_rate(lambda r: _desired_pose(r)[1], s), t, 1e-4)
    return DesiredState(p=p, q=q, v=v, w=w, a=a, alpha=alpha)


def _state(t):
    p, q = _actual(t)
    R = quat_to_rotmat(q)
    v_b = R.T @ _diff(lambda s: _actual(s)[0], t)
    w_b = _body_rate(lambda s: _actual(s)[1], t)
    return p, q, np.concatenate((v_b, w_b))


def test_position_error_is_rotated_into_the_body():
    # Yaw 90 deg: body x points to world y (north-east-down), so world +x is body -y.
    q = quat_from_euler(0.0, 0.0, math.pi / 2)
    te = tracking_errors(np.zeros(3), q, np.zeros(6), DesiredState.hold([1.0, 0.0, 0.0], q))
    assert_allclose(te.e[:3], [0.0, -1.0, 0.0], atol=1e-12)
    assert_allclose(te.e[3:], np.zeros(3), atol=1e-12)


@pytest.mark.parametrize('angle', [0.1, 1.0, 2.5, 3.0])
@pytest.mark.parametrize('axis', [(1, 0, 0), (0, 0, 1), (1, -2, 0.5)])
def test_attitude_error_is_axis_times_two_sin_half_angle(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    q = quat_from_euler(0.2, -0.1, 0.7)
    q_d = quat_multiply(q, quat_from_axis_angle(axis, angle))  # rotation about body axis
    _, _, e_th = attitude_error(q, q_d)
    assert_allclose(e_th, 2.0 * math.sin(angle / 2) * axis, atol=1e-12)


@pytest.mark.parametrize('angle', [3.3, 4.0, 6.0])
def test_attitude_error_takes_the_short_way(angle):
    # A rotation by angle > pi about +z is a rotation by 2 pi - angle about -z.
    q_d = quat_from_axis_angle([0.0, 0.0, 1.0], angle)
    _, _, e_th = attitude_error(np.array([1.0, 0.0, 0.0, 0.0]), q_d)
    assert_allclose(e_th, [0.0, 0.0, -2.0 * math.sin((2 * math.pi - angle) / 2)], atol=1e-12)


@pytest.mark.parametrize('flip_q,flip_qd', [(True, False), (False, True), (True, True)])
def test_double_cover_gives_the_same_errors(flip_q, flip_qd):
    t = 0.7
    p, q, nu = _state(t)
    d = _desired(t)
    ref = tracking_errors(p, q, nu, d)
    q2 = -q if flip_q else q
    d2 = DesiredState(p=d.p, q=-d.q if flip_qd else d.q, v=d.v, w=d.w, a=d.a, alpha=d.alpha)
    other = tracking_errors(p, q2, nu, d2)
    for a, b in zip(ref, other):
        assert_allclose(a, b, atol=1e-12)


@pytest.mark.parametrize('t', [0.0, 0.8, 2.1, 3.7])
def test_error_kinematics_match_finite_differences(t):
    def errors(s):
        return tracking_errors(*_state(s), _desired(s))

    te = errors(t)
    h = 1e-4
    e_dot_fd = (errors(t + h).e - errors(t - h).e) / (2 * h)
    nu_d_dot_fd = (errors(t + h).nu_d - errors(t - h).nu_d) / (2 * h)
    assert_allclose(te.e_dot, e_dot_fd, atol=2e-5)
    assert_allclose(te.nu_d_dot, nu_d_dot_fd, atol=2e-4)
    p, q, nu = _state(t)
    assert_allclose(te.nu_tilde, te.nu_d - nu, atol=1e-12)
    R = quat_to_rotmat(q)
    assert_allclose(te.nu_d[:3], R.T @ _desired(t).v, atol=1e-12)


def test_yaw_error_is_continuous_through_180_deg():
    # Desired yaw sweeps 170 -> 190 deg, actual lags by 5 deg; the quaternions
    # change hemisphere on the way, the error vector must not.
    lag = math.radians(5.0)
    ez = []
    for yaw in np.radians(np.linspace(170.0, 190.0, 201)):
        q = quat_from_euler(0.0, 0.0, yaw - lag)
        if q[0] < 0.0:
            q = -q
        q_d = quat_from_euler(0.0, 0.0, yaw)
        ez.append(attitude_error(q, q_d)[2][2])
    assert_allclose(ez, 2.0 * math.sin(lag / 2), atol=1e-12)
