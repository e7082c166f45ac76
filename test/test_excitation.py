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

"""The excitation reference: within the limits, consistent derivatives, one DOF at a time."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_from_euler, quat_multiply, quat_to_euler
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory.excitation import EXCITATION_DOFS, ExcitationTrajectory

LIMITS = {'max_speed': 0.8, 'max_accel': 0.5, 'max_yaw_rate': 0.8, 'max_yaw_accel': 1.0}
START = DesiredState(p=[1.0, -2.0, 5.0], q=quat_from_euler(0.0, 0.0, 0.7))


@pytest.fixture(scope='module')
def ref():
    return ExcitationTrajectory(START, LIMITS, t_start=10.0, segment=20.0, joint=30.0)


@pytest.fixture(scope='module')
def samples(ref):
    ts = np.arange(ref.t_start - 1.0, ref.t_end + 1.0, 0.01)
    return ref.sample_many(ts)


def test_within_the_limits(samples):
    # the amplitude is chosen on a grid: allow 1 % over the (0.9 x) limits between points
    assert np.linalg.norm(samples['v'], axis=1).max() <= LIMITS['max_speed'] * 1.01
    assert np.linalg.norm(samples['a'], axis=1).max() <= LIMITS['max_accel'] * 1.01
    assert np.linalg.norm(samples['w'], axis=1).max() <= LIMITS['max_yaw_rate'] * 1.01
    assert np.linalg.norm(samples['alpha'], axis=1).max() <= LIMITS['max_yaw_accel'] * 1.01
    # and it uses them: most of the speed and rate budget is reached
    assert np.linalg.norm(samples['v'], axis=1).max() > 0.5 * LIMITS['max_speed']
    assert np.linalg.norm(samples['w'], axis=1).max() > 0.3 * LIMITS['max_yaw_rate']


def test_derivatives_are_consistent(samples):
    h = 0.01
    for x, dx in (('p', 'v'), ('v', 'a'), ('w', 'alpha')):
        fd = (samples[x][2:] - samples[x][:-2]) / (2 * h)
        assert_allclose(fd, samples[dx][1:-1], atol=2e-3, err_msg=dx)
    # attitude: q(t+h) = exp(w h / 2) q(t) with the world angular velocity
    q = samples['q']
    for k in range(100, len(q) - 1, 97):
        w = samples['w'][k]
        angle = np.linalg.norm(w) * h
        axis = w / max(np.linalg.norm(w), 1e-12)
        dq = np.r_[math.cos(angle / 2), math.sin(angle / 2) * axis]
        pred = quat_multiply(dq, q[k])
        assert_allclose(abs(pred @ q[k + 1]), 1.0, atol=1e-6)


def test_starts_and_ends_at_rest_on_the_start_pose(ref, samples):
    for idx in (0, -1):
        assert_allclose(samples['p'][idx], START.p, atol=1e-9)
        assert_allclose(abs(samples['q'][idx] @ START.q), 1.0, atol=1e-12)
        for key in ('v', 'a', 'w', 'alpha'):
            assert_allclose(samples[key][idx], 0.0, atol=1e-9)
    assert ref.duration == pytest.approx(6 * (20.0 + 3.0) + 30.0 + 3.0 + 3.0)


@pytest.mark.parametrize('index', range(6))
def test_each_segment_moves_one_dof(ref, index):
    t0 = ref.t_start + 3.0 + index * 23.0
    s = ref.sample_many(np.linspace(t0, t0 + 20.0, 2001))
    yaw0 = 0.7
    c, sn = math.cos(yaw0), math.sin(yaw0)
    body = (s['p'] - START.p) @ np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1]])
    eul = np.array([quat_to_euler(q) for q in s['q']]) - [0.0, 0.0, yaw0]
    motion = np.r_[np.abs(body).max(axis=0), np.abs(eul).max(axis=0)]
    moved = motion > 1e-9
    assert moved.tolist() == [i == index for i in range(6)], (EXCITATION_DOFS[index], motion)


def test_invalid_parameters_are_refused():
    with pytest.raises(TrajectoryError, match='excitation.dofs'):
        ExcitationTrajectory(START, LIMITS, dofs=['surge', 'surf'])
    with pytest.raises(TrajectoryError, match='excitation: unknown parameter'):
        ExcitationTrajectory(START, LIMITS, segmnet=3.0)
    with pytest.raises(TrajectoryError, match='excitation.amplitude'):
        ExcitationTrajectory(START, LIMITS, amplitude=1.5)
