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

"""Tests of the quaternion algebra in uuv_smc.core.geometry.rotations."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.errors import FrameError
from uuv_smc.core.geometry.rotations import cross3
from uuv_smc.core.geometry.rotations import (
    quat_angle, quat_conjugate, quat_from_axis_angle, quat_from_euler, quat_multiply,
    quat_normalize, quat_rate_matrix, quat_rotate, quat_slerp, quat_to_euler,
    quat_to_rotmat, rotmat_to_quat, skew)

RNG = np.random.default_rng(12345)
QUATS = [quat_normalize(RNG.normal(size=4)) for _ in range(20)]


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_skew_is_cross_product():
    for _ in range(10):
        a, b = RNG.normal(size=3), RNG.normal(size=3)
        assert_allclose(skew(a) @ b, np.cross(a, b), atol=1e-12)
        assert_allclose(skew(a), -skew(a).T, atol=0)


@pytest.mark.parametrize('seed', range(5))
def test_cross3_is_the_cross_product(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=3), rng.normal(size=3)
    out = cross3(a.tolist(), b)
    assert isinstance(out, tuple)
    assert_allclose(out, np.cross(a, b), rtol=0, atol=1e-12)


@pytest.mark.parametrize('q', QUATS)
def test_rotmat_is_proper_rotation(q):
    R = quat_to_rotmat(q)
    assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


@pytest.mark.parametrize('q', QUATS)
def test_rotmat_matches_sandwich_product(q):
    v = RNG.normal(size=3)
    rotated = quat_multiply(quat_multiply(q, np.r_[0.0, v]), quat_conjugate(q))
    assert_allclose(rotated[0], 0.0, atol=1e-12)
    assert_allclose(quat_to_rotmat(q) @ v, rotated[1:], atol=1e-12)
    assert_allclose(quat_rotate(q, v), rotated[1:], atol=1e-12)


def test_multiply_composes_rotations():
    for q1, q2 in zip(QUATS[:10], QUATS[10:]):
        assert_allclose(quat_to_rotmat(quat_multiply(q1, q2)),
                        quat_to_rotmat(q1) @ quat_to_rotmat(q2), atol=1e-12)


@pytest.mark.parametrize('q', QUATS)
def test_rotmat_to_quat_round_trip(q):
    back = rotmat_to_quat(quat_to_rotmat(q))
    assert back[0] >= 0.0
    assert_allclose(back, q * np.sign(q[0]), atol=1e-12)


@pytest.mark.parametrize('angle', [0.0, 1e-9, 0.5, math.pi - 1e-9, math.pi])
@pytest.mark.parametrize('axis', [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, -2, 0.5)])
def test_rotmat_to_quat_near_half_turn(axis, angle):
    q = quat_from_axis_angle(axis, angle)
    R = quat_to_rotmat(q)
    assert_allclose(quat_to_rotmat(rotmat_to_quat(R)), R, atol=1e-12)


def test_axis_angle_about_z():
    q = quat_from_axis_angle([0, 0, 2.0], 0.3)
    assert_allclose(quat_to_rotmat(q), _rz(0.3), atol=1e-12)


@pytest.mark.parametrize('rpy', [(0.1, -0.2, 0.3), (-1.0, 0.5, 2.5), (3.0, -1.2, -3.0)])
def test_euler_matches_zyx_matrices(rpy):
    roll, pitch, yaw = rpy
    q = quat_from_euler(roll, pitch, yaw)
    assert_allclose(quat_to_rotmat(q), _rz(yaw) @ _ry(pitch) @ _rx(roll), atol=1e-12)
    assert_allclose(quat_to_euler(q), rpy, atol=1e-12)


def test_normalize():
    assert_allclose(quat_normalize([2.0, 0, 0, 0]), [1, 0, 0, 0], atol=0)
    assert_allclose(np.linalg.norm(quat_normalize([1.0, 2, 3, 4])), 1.0, atol=1e-15)


@pytest.mark.parametrize('bad', [[0, 0, 0, 0], [np.nan, 0, 0, 1], [np.inf, 0, 0, 0],
                                 [1, 0, 0]])
def test_normalize_rejects(bad):
    with pytest.raises(FrameError, match='quaternion'):
        quat_normalize(bad)


def test_angle_and_double_cover():
    q1 = QUATS[0]
    q2 = quat_multiply(q1, quat_from_axis_angle([0.3, -1, 2], 0.7))
    assert_allclose(quat_angle(q1, q2), 0.7, atol=1e-12)
    assert_allclose(quat_angle(q1, -q2), 0.7, atol=1e-12)
    assert_allclose(quat_angle(q1, q1), 0.0, atol=1e-7)
    assert_allclose(quat_angle(q1, quat_multiply(q1, quat_from_axis_angle([1, 0, 0], 3.0))),
                    3.0, atol=1e-12)


@pytest.mark.parametrize('s', [0.0, 0.25, 0.5, 1.0])
def test_slerp_follows_geodesic(s):
    q0 = QUATS[1]
    q1 = quat_multiply(q0, quat_from_axis_angle([1, 2, 3], 1.2))
    qs = quat_slerp(q0, -q1, s)  # the sign of q1 must not matter
    expected = quat_multiply(q0, quat_from_axis_angle([1, 2, 3], 1.2 * s))
    assert_allclose(quat_angle(qs, expected), 0.0, atol=1e-7)
    assert_allclose(np.linalg.norm(qs), 1.0, atol=1e-12)


def test_slerp_nearly_equal():
    q0 = QUATS[2]
    q1 = quat_multiply(q0, quat_from_axis_angle([0, 0, 1], 1e-5))
    assert_allclose(quat_angle(quat_slerp(q0, q1, 0.5), q0), 0.5e-5, rtol=1e-3)


@pytest.mark.parametrize('q', QUATS[:5])
def test_rate_matrix_is_half_q_times_omega(q):
    w = RNG.normal(size=3)
    assert_allclose(quat_rate_matrix(q) @ w, 0.5 * quat_multiply(q, np.r_[0.0, w]),
                    atol=1e-12)
    # q' q_dot = 0: the unit norm is preserved by the exact kinematics
    assert_allclose(q @ (quat_rate_matrix(q) @ w), 0.0, atol=1e-12)


def test_rate_matrix_integrates_body_rotation():
    # Constant body rate: q(t) = q0 * exp(omega t / 2); a finite difference of the exact
    # solution must equal T(q) omega.
    q0 = QUATS[3]
    w = np.array([0.3, -0.5, 0.8])
    h = 1e-6
    n = np.linalg.norm(w)
    q_h = quat_multiply(q0, quat_from_axis_angle(w / n, n * h))
    assert_allclose((q_h - q0) / h, quat_rate_matrix(q0) @ w, atol=1e-5)
    # Rdot = R S(omega) (Fossen eq. 2.30)
    R_dot = (quat_to_rotmat(q_h) - quat_to_rotmat(q0)) / h
    assert_allclose(R_dot, quat_to_rotmat(q0) @ skew(w), atol=1e-5)
