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

"""Tests of the ENU/FLU <-> NED/FRD conversions in uuv_smc.core.geometry.frames."""

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.errors import FrameError
from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry.rotations import (
    quat_angle, quat_from_axis_angle, quat_from_euler, quat_normalize, quat_to_rotmat)

RNG = np.random.default_rng(7)
A_W = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])   # ENU -> NED
A_B = np.diag([1.0, -1, -1])                            # FLU -> FRD


def test_check_convention():
    for name in frames.CONVENTIONS:
        assert frames.check_convention(name) == name
    for bad in ('enu', 'NED_FRD', '', None, 3):
        with pytest.raises(FrameError, match='frame_convention'):
            frames.check_convention(bad)


def test_known_axes():
    # East in ENU is (1, 0, 0); in NED it is (0, 1, 0). Up is -Down.
    assert_allclose(frames.world_position_to_ned([1, 0, 0], 'enu_flu'), [0, 1, 0])
    assert_allclose(frames.world_position_to_ned([0, 0, 2], 'enu_flu'), [0, 0, -2])
    # Left in FLU is -Right in FRD.
    assert_allclose(frames.body_vector_to_frd([0, 1, 0], 'enu_flu'), [0, -1, 0])
    # A vehicle at the ENU identity faces East: in NED that is a yaw of +90 deg.
    q = frames.quat_to_ned_frd([1, 0, 0, 0], 'enu_flu')
    assert_allclose(quat_angle(q, quat_from_euler(0, 0, np.pi / 2)), 0, atol=1e-12)


@pytest.mark.parametrize('k', range(10))
def test_quaternion_matches_matrix_formula(k):
    q_enu = quat_normalize(RNG.normal(size=4))
    q_ned = frames.quat_to_ned_frd(q_enu, 'enu_flu')
    assert_allclose(quat_to_rotmat(q_ned), A_W @ quat_to_rotmat(q_enu) @ A_B, atol=1e-12)
    assert_allclose(np.linalg.norm(q_ned), 1.0, atol=1e-12)


@pytest.mark.parametrize('convention', frames.CONVENTIONS)
def test_pose_round_trip(convention):
    p = RNG.normal(size=(5, 3))
    q = RNG.normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p_n, q_n = frames.pose_to_ned_frd(p, q, convention)
    p_b, q_b = frames.pose_from_ned_frd(p_n, q_n, convention)
    assert_allclose(p_b, p, atol=1e-12)
    assert_allclose(q_b, q, atol=1e-12)
    for i in range(5):  # batched and single calls agree
        assert_allclose(frames.quat_to_ned_frd(q[i], convention), q_n[i], atol=0)


@pytest.mark.parametrize('convention', frames.CONVENTIONS)
@pytest.mark.parametrize('pair', [(frames.twist_to_frd, frames.twist_from_frd),
                                  (frames.wrench_to_frd, frames.wrench_from_frd)])
def test_twist_wrench_round_trip(convention, pair):
    to, back = pair
    x = RNG.normal(size=6)
    assert_allclose(back(to(x, convention), convention), x, atol=0)


@pytest.mark.parametrize('convention', frames.CONVENTIONS)
def test_vector_round_trips(convention):
    v = RNG.normal(size=3)
    assert_allclose(frames.world_vector_from_ned(frames.world_vector_to_ned(v, convention),
                                                 convention), v, atol=0)
    assert_allclose(frames.body_vector_from_frd(frames.body_vector_to_frd(v, convention),
                                                convention), v, atol=0)


def test_ned_frd_is_identity_and_copies():
    v = np.array([1.0, 2, 3])
    out = frames.world_position_to_ned(v, 'ned_frd')
    assert_allclose(out, v, atol=0)
    out[0] = 99.0
    assert v[0] == 1.0


def test_physical_consistency_of_velocity():
    # The same motion described in both conventions: world velocity = R(q) v_body.
    for _ in range(10):
        q_enu = quat_normalize(RNG.normal(size=4))
        v_flu = RNG.normal(size=3)
        v_world_enu = quat_to_rotmat(q_enu) @ v_flu
        q_ned = frames.quat_to_ned_frd(q_enu, 'enu_flu')
        v_frd = frames.body_vector_to_frd(v_flu, 'enu_flu')
        assert_allclose(quat_to_rotmat(q_ned) @ v_frd,
                        frames.world_vector_to_ned(v_world_enu, 'enu_flu'), atol=1e-12)


def test_wrench_moment_is_consistent_with_force_lever():
    # Moment = r x F must hold in both frames (A_b is a proper rotation).
    r, f = RNG.normal(size=3), RNG.normal(size=3)
    tau = frames.wrench_to_frd(np.r_[f, np.cross(r, f)], 'enu_flu')
    r_frd = frames.body_vector_to_frd(r, 'enu_flu')
    assert_allclose(tau[3:], np.cross(r_frd, tau[:3]), atol=1e-12)


def test_forward_in_enu_moves_along_flu_x():
    # A vehicle yawed 30 deg (ENU, counter-clockwise from East) and pitched nose-up is
    # driven "forward" (+x in FLU). Integrate the NED kinematics and convert back: the
    # ENU displacement is along the vehicle's FLU x axis.
    q_enu = quat_from_euler(0.0, -0.2, np.deg2rad(30.0))  # ENU pitch < 0 is nose up
    p_enu = np.array([1.0, 2.0, -3.0])
    twist_flu = np.array([0.5, 0, 0, 0, 0, 0])
    p_ned, q_ned = frames.pose_to_ned_frd(p_enu, q_enu, 'enu_flu')
    nu = frames.twist_to_frd(twist_flu, 'enu_flu')
    for _ in range(100):
        p_ned = p_ned + 0.01 * quat_to_rotmat(q_ned) @ nu[:3]
    p_end = frames.world_position_from_ned(p_ned, 'enu_flu')
    x_axis = quat_to_rotmat(q_enu)[:, 0]
    assert_allclose(p_end - p_enu, 0.5 * x_axis, atol=1e-12)
    assert x_axis[0] > 0 and x_axis[1] > 0 and x_axis[2] > 0  # north-east and up
    # The NED heading of the same vehicle is 90 - 30 = 60 deg from North.
    heading = np.arctan2(quat_to_rotmat(q_ned)[1, 0], quat_to_rotmat(q_ned)[0, 0])
    assert_allclose(np.rad2deg(heading), 60.0, atol=1e-9)


def test_turning_left_in_flu_is_negative_yaw_rate_in_frd():
    q = quat_from_axis_angle([0, 0, 1], 0.1)  # yaw left in ENU
    q_ned = frames.quat_to_ned_frd(q, 'enu_flu')
    q0_ned = frames.quat_to_ned_frd([1, 0, 0, 0], 'enu_flu')
    # NED heading decreases by 0.1 rad
    yaw = np.arctan2(quat_to_rotmat(q_ned)[1, 0], quat_to_rotmat(q_ned)[0, 0])
    yaw0 = np.arctan2(quat_to_rotmat(q0_ned)[1, 0], quat_to_rotmat(q0_ned)[0, 0])
    assert_allclose(yaw - yaw0, -0.1, atol=1e-12)
    assert_allclose(frames.twist_to_frd([0, 0, 0, 0, 0, 0.1], 'enu_flu')[5], -0.1)


@pytest.mark.parametrize('func,bad', [
    (frames.world_position_to_ned, [1, 2]),
    (frames.body_vector_to_frd, 3.0),
    (frames.twist_to_frd, np.zeros(5)),
    (frames.quat_to_ned_frd, np.zeros(3)),
])
def test_bad_shapes(func, bad):
    with pytest.raises(FrameError):
        func(bad, 'enu_flu')


def test_plant_driven_forward_in_enu_moves_along_flu_x():
    # Through the whole chain: ENU/FLU pose and wrench -> NED/FRD plant -> back to ENU.
    from uuv_smc.core.model.plant import Plant
    from uuv_smc.core.model.vehicle_file import load_vehicle
    v = load_vehicle('bluerov2_heavy')
    v = v.replace(volume=v.mass / v.rho)  # neutrally buoyant: no sinking
    q_enu = quat_from_euler(0.0, 0.0, np.deg2rad(-120.0))
    p_enu = np.array([3.0, -1.0, -2.0])
    p_ned, q_ned = frames.pose_to_ned_frd(p_enu, q_enu, 'enu_flu')
    plant = Plant(v, ideal_actuators=True, x0=np.r_[p_ned, q_ned, np.zeros(6)])
    tau = frames.wrench_to_frd([20.0, 0, 0, 0, 0, 0], 'enu_flu')
    for _ in range(250):
        plant.step(0.02, tau=tau)
    p_end, q_end = frames.pose_from_ned_frd(plant.p, plant.q, 'enu_flu')
    d = p_end - p_enu
    assert np.linalg.norm(d) > 1.0
    assert_allclose(d / np.linalg.norm(d), quat_to_rotmat(q_enu)[:, 0], atol=1e-9)
    assert_allclose(quat_angle(q_end, q_enu), 0.0, atol=1e-7)
    twist = frames.twist_from_frd(plant.nu, 'enu_flu')
    assert twist[0] > 0.3 and np.all(np.abs(twist[1:]) < 1e-9)


def test_world_twist_to_body():
    # v_world = R v_body (Fossen eq. 2.40) for both halves, single and batched, either
    # convention (the function only needs q and the twist in the same world frame).
    qs = np.array([quat_normalize(RNG.normal(size=4)) for _ in range(5)])
    body = RNG.normal(size=(5, 6))
    world = np.array([np.r_[quat_to_rotmat(q) @ b[:3], quat_to_rotmat(q) @ b[3:]]
                      for q, b in zip(qs, body)])
    assert_allclose(frames.world_twist_to_body(world, qs), body, atol=1e-12)
    assert_allclose(frames.world_twist_to_body(world[2], 3.0 * qs[2]), body[2], atol=1e-12)
    # ENU/FLU in, then to FRD, equals NED in, in NED/FRD
    q_enu = qs[0]
    nu_flu = frames.world_twist_to_body(world[0], q_enu)
    q_ned = frames.quat_to_ned_frd(q_enu, 'enu_flu')
    world_ned = np.r_[A_W @ world[0, :3], A_W @ world[0, 3:]]
    assert_allclose(frames.twist_to_frd(nu_flu, 'enu_flu'),
                    frames.world_twist_to_body(world_ned, q_ned), atol=1e-12)
    with pytest.raises(FrameError, match='quaternion'):
        frames.world_twist_to_body(world[0], np.zeros(4))
    with pytest.raises(FrameError, match='twist'):
        frames.world_twist_to_body(world[0, :3], qs[0])
