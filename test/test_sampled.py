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

"""Tests of SampledTrajectory (the contract's trajectory semantics) and from_trajectory."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory import Limits
from uuv_smc.core.trajectory import plan_trajectory
from uuv_smc.core.trajectory.sampled import from_trajectory
from uuv_smc.core.trajectory.sampled import SampledTrajectory

AXIS = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
RATE = 0.4   # rad/s about AXIS (world frame)


def _analytic(t):
    """Smooth reference: sinusoids in position, constant-rate rotation about AXIS."""
    t = np.asarray(t, dtype=float)
    om = np.array([0.5, 0.3, 0.2])
    amp = np.array([2.0, -1.0, 0.5])
    p = amp * np.sin(om * t[:, None])
    v = amp * om * np.cos(om * t[:, None])
    a = -amp * om ** 2 * np.sin(om * t[:, None])
    q = np.array([quat_from_axis_angle(AXIS, RATE * x) for x in t])
    w = np.tile(AXIS * RATE, (len(t), 1))
    return p, q, v, w, a, np.zeros((len(t), 3))


def _make(times):
    p, q, v, w, a, al = _analytic(times)
    return SampledTrajectory(times, p, q, v, w, a, al)


def test_before_first_point_is_the_first_point():
    traj = _make(np.array([10.0, 10.5, 11.0]))
    got = traj.sample(3.0)
    assert_allclose(got.p, traj.p[0])
    assert_allclose(got.v, traj.v[0])
    assert_allclose(got.a, traj.a[0])
    assert_allclose(got.w, traj.w[0])
    assert_allclose(got.q, traj.q[0])


def test_after_last_point_holds_with_zero_rates():
    traj = _make(np.array([10.0, 10.5, 11.0]))
    at_end = traj.sample(11.0)
    assert_allclose(at_end.v, traj.v[-1], atol=1e-12)
    got = traj.sample(11.0 + 1e-6)
    assert_allclose(got.p, traj.p[-1])
    assert_allclose(got.q, traj.q[-1])
    for name in ('v', 'w', 'a', 'alpha'):
        assert_allclose(getattr(got, name), 0.0, atol=0.0)
    many = traj.sample_many([20.0, 30.0])
    assert_allclose(many['v'], 0.0, atol=0.0)
    assert_allclose(many['p'], np.tile(traj.p[-1], (2, 1)))


def test_points_are_reproduced_exactly():
    times = np.linspace(0.0, 5.0, 11)
    traj = _make(times)
    out = traj.sample_many(times)
    for name in ('p', 'v', 'a', 'w'):
        assert_allclose(out[name], getattr(traj, name), atol=1e-12)
    assert_allclose(np.abs(np.einsum('ij,ij->i', out['q'], traj.q)), 1.0, atol=1e-12)


@pytest.mark.parametrize('h,tol_p,tol_v,tol_a', [
    (0.1, 1e-9, 1e-7, 1e-5), (0.5, 2e-6, 2e-5, 5e-4)])
def test_interpolation_accuracy_between_points(h, tol_p, tol_v, tol_a):
    """Quintic Hermite: error O(h^6); slerp of a constant-rate rotation is exact."""
    times = np.arange(0.0, 20.0 + h / 2, h)
    traj = _make(times)
    ts = np.linspace(0.0, 20.0, 3001)
    p, q, v, w, a, _ = _analytic(ts)
    out = traj.sample_many(ts)
    assert_allclose(out['p'], p, atol=tol_p, rtol=0)
    assert_allclose(out['v'], v, atol=tol_v, rtol=0)
    assert_allclose(out['a'], a, atol=tol_a, rtol=0)
    assert_allclose(np.abs(np.einsum('ij,ij->i', out['q'], q)), 1.0, atol=1e-12)
    assert_allclose(out['w'], w, atol=1e-12)


def test_quintic_motion_is_reproduced_exactly():
    rng = np.random.default_rng(1)
    c = rng.normal(size=(6, 3))
    times = np.array([0.0, 0.7, 2.0])

    def poly(t, d=0):
        t = np.asarray(t, dtype=float)
        out = np.zeros((len(t), 3))
        for k in range(d, 6):
            out += math.perm(k, d) * c[k] * t[:, None] ** (k - d)
        return out

    q = np.tile([1.0, 0.0, 0.0, 0.0], (3, 1))
    traj = SampledTrajectory(times, poly(times), q, v=poly(times, 1), a=poly(times, 2))
    ts = np.linspace(0.0, 2.0, 57)
    out = traj.sample_many(ts)
    assert_allclose(out['p'], poly(ts), atol=1e-10)
    assert_allclose(out['v'], poly(ts, 1), atol=1e-9)
    assert_allclose(out['a'], poly(ts, 2), atol=1e-8)


def test_scalar_and_vectorised_sampling_agree():
    times = np.cumsum(np.random.default_rng(2).uniform(0.05, 0.3, 40))
    traj = _make(times)
    ts = np.concatenate([[times[0] - 1.0, times[0], times[-1], times[-1] + 1.0],
                         np.random.default_rng(3).uniform(times[0], times[-1], 200)])
    many = traj.sample_many(ts)
    for i, t in enumerate(ts):
        one = traj.sample(t)
        for name in ('p', 'q', 'v', 'w', 'a', 'alpha'):
            assert_allclose(getattr(one, name), many[name][i], atol=1e-12, err_msg=name)


def test_opposite_quaternion_signs_interpolate_the_short_way():
    q0 = quat_from_axis_angle([0.0, 0.0, 1.0], 0.2)
    q1 = -quat_from_axis_angle([0.0, 0.0, 1.0], 0.4)     # same as +q, 0.2 rad further
    traj = SampledTrajectory([0.0, 1.0], [[0, 0, 0], [0, 0, 0]], [q0, q1])
    mid = traj.sample(0.5).q
    expected = quat_from_axis_angle([0.0, 0.0, 1.0], 0.3)
    assert_allclose(abs(float(np.dot(mid, expected))), 1.0, atol=1e-12)


def test_single_point():
    traj = SampledTrajectory([5.0], [[1.0, 2.0, 3.0]], [[1.0, 0.0, 0.0, 0.0]],
                             v=[[0.1, 0.0, 0.0]])
    assert_allclose(traj.sample(4.0).v, [0.1, 0.0, 0.0])
    assert_allclose(traj.sample(5.0).v, [0.1, 0.0, 0.0])
    assert_allclose(traj.sample(6.0).v, 0.0)
    assert_allclose(traj.sample_many([4.0, 6.0])['p'], [[1, 2, 3], [1, 2, 3]])


GOOD = {'t': [0.0, 1.0], 'p': np.zeros((2, 3)), 'q': np.tile([1.0, 0, 0, 0], (2, 1))}


@pytest.mark.parametrize('change,field', [
    ({'t': [0.0, 0.0]}, 't'),
    ({'t': [1.0, 0.5]}, 't'),
    ({'t': [0.0, float('nan')]}, 't'),
    ({'t': []}, 't'),
    ({'p': np.zeros((3, 3))}, 'p'),
    ({'p': [[0, 0, 0], [0, float('inf'), 0]]}, 'p'),
    ({'q': [[1, 0, 0, 0], [2, 0, 0, 0]]}, 'q'),
    ({'q': [[1, 0, 0, 0], [0, 0, 0, 0]]}, 'q'),
    ({'v': [[0, 0, 0], [0, float('nan'), 0]]}, 'v'),
])
def test_invalid_input_raises_naming_the_field(change, field):
    kwargs = {**GOOD, **change}
    with pytest.raises(TrajectoryError, match=rf'^{field}'):
        SampledTrajectory(**kwargs)


def test_from_trajectory_spacing_ends_and_offset():
    lim = Limits(max_speed=1.0, max_accel=0.3)
    plan = plan_trajectory('waypoints', {'positions': [[4.0, 2.0, 1.0]]}, DesiredState(), lim)
    sampled = from_trajectory(plan, 100.0, 0.0, plan.t_end, 0.1)
    assert_allclose(sampled.t[0], 100.0)
    assert_allclose(sampled.t[-1], 100.0 + plan.t_end)
    assert np.all(np.diff(sampled.t) <= 0.1 + 1e-9)
    ts = np.linspace(0.0, plan.t_end, 997)
    ref = plan.sample_many(ts)
    got = sampled.sample_many(ts + 100.0)
    # Measured bound of the node's 0.1 s sampling (docs of trajectory_generator).
    assert_allclose(got['p'], ref['p'], atol=1e-5)
    assert_allclose(got['v'], ref['v'], atol=2e-4)
    with pytest.raises(TrajectoryError, match='dt'):
        from_trajectory(plan, 0.0, 0.0, 1.0, 0.0)
    with pytest.raises(TrajectoryError, match='t_end'):
        from_trajectory(plan, 0.0, 2.0, 1.0, 0.1)


def test_grid_origin_makes_overlapping_windows_bit_identical():
    # Rolling horizons of one plan, started at different grid points, must carry the very
    # same points where they overlap (else a lockstep loop depends on which one is used).
    traj = plan_trajectory('helix', {'radius': 3.0, 'pitch': 1.0}, DesiredState(),
                           t_start=12.3)
    dt = 0.1
    windows = [from_trajectory(traj, 0.0, traj.t_start + k * dt, traj.t_start + k * dt + 20.0,
                               dt, grid_origin=traj.t_start) for k in (0, 7, 93)]
    for later in windows[1:]:
        first = np.searchsorted(windows[0].t, later.t[0])
        n = len(windows[0].t) - first
        assert n > 10
        assert np.array_equal(later.t[:n], windows[0].t[first:])
        for key in ('p', 'q', 'v', 'w', 'a', 'alpha'):
            assert np.array_equal(getattr(later, key)[:n], getattr(windows[0], key)[first:]), key
