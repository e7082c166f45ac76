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
Tests of the trajectory planner (uuv_smc.core.trajectory).

Tolerances: finite differences use central differences with step ``DT``; their
truncation error is ``jerk * DT^2 / 6`` for smooth parts and ``|jump of jerk| * DT / 4``
next to a knot (the jerk of a quintic chain is discontinuous), hence the tolerances
below. Limits are checked on every sample with a relative slack of 1e-9.
"""

import math

from hypothesis import example
from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.trajectory import Limits
from uuv_smc.core.trajectory import plan_trajectory

DT = 0.004
TOL_V = 1e-4        # m/s, FD of position vs velocity
TOL_A = 4e-3        # m/s^2, FD of velocity vs acceleration
TOL_W = 1e-3        # rad/s, FD of attitude vs angular velocity
TOL_ALPHA = 4e-3    # rad/s^2, FD of angular velocity vs angular acceleration
LIM = Limits(max_speed=1.2, max_accel=0.4, max_yaw_rate=0.6, max_yaw_accel=0.5)
ENDLESS_SPAN = 90.0

CASES = {
    'waypoints_fixed': ('waypoints', {'positions': [[10, 0, 2], [10, 8, 2], [0, 8, 5]],
                                      'yaw_mode': 'fixed', 'yaw': 0.5}),
    'waypoints_tangent': ('waypoints', {'positions': [[10, 0, 2], [10, 8, 2], [0, 8, 5],
                                                      [-3, -2, 0]], 'yaw_mode': 'tangent'}),
    'waypoints_yaws': ('waypoints', {'positions': [[5, 0, 0], [5, 5, 1], [0, 5, 0]],
                                     'yaws': [3.0, -3.0, 1.5], 'yaw_mode': 'waypoint'}),
    'waypoints_3d': ('waypoints', {
        'positions': [[5, 0, 0], [5, 5, 1]], 'yaw_mode': 'waypoint',
        'orientations': [quat_from_euler(0.3, -0.2, 1.0), quat_from_euler(-0.1, 0.4, 2.5)]}),
    'circle_cw': ('circle', {'radius': 6.0}),
    'circle_ccw_center': ('circle', {'radius': 4.0, 'clockwise': False,
                                     'center': [10.0, 3.0, 1.0], 'speed': 0.8}),
    'circle_fixed': ('circle', {'radius': 5.0, 'yaw_mode': 'fixed', 'yaw': -2.0}),
    'helix': ('helix', {'radius': 5.0, 'pitch': 1.5}),
    'figure_eight': ('figure_eight', {'length': 20.0, 'width': 8.0}),
    'lawnmower': ('lawnmower', {'rows': 3, 'row_length': 15.0, 'row_spacing': 4.0,
                                'turn_radius': 1.5}),
    'hold_pose': ('hold', {'position': [2.0, -1.0, 3.0], 'yaw': 2.0}),
}

MOVING_START = DesiredState(p=[1.0, 2.0, 3.0], q=quat_from_euler(0.0, 0.0, 3.1),
                            v=[0.8, -0.5, 0.1], w=[0.0, 0.0, 0.2], a=[0.1, 0.2, 0.0],
                            alpha=[0.0, 0.0, -0.1])
STARTS = {'rest': DesiredState(p=[0.0, 0.0, 1.0], q=quat_from_euler(0.0, 0.0, -2.5)),
          'moving': MOVING_START}


def _span(traj):
    t1 = traj.t_start + (ENDLESS_SPAN if traj.endless else traj.duration + 2.0)
    return traj.t_start, t1


def _dense(traj, dt=DT):
    t0, t1 = _span(traj)
    return traj.sample_many(np.arange(t0, t1, dt))


def _quat_mul(a, b):
    a0, a1, a2, a3 = a.T
    b0, b1, b2, b3 = b.T
    return np.stack([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
                     a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
                     a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0], axis=-1)


def _fd_world_rate(q, dt):
    """Angular velocity in the world frame from q_dot = 0.5 [0, w] * q."""
    qd = (q[2:] - q[:-2]) / (2.0 * dt)
    conj = q[1:-1] * np.array([1.0, -1.0, -1.0, -1.0])
    return 2.0 * _quat_mul(qd, conj)[:, 1:]


def _check_limits(out, lim):
    slack = 1.0 + 1e-9
    assert np.linalg.norm(out['v'], axis=1).max() <= lim.max_speed * slack
    assert np.linalg.norm(out['a'], axis=1).max() <= lim.max_accel * slack
    assert np.linalg.norm(out['w'], axis=1).max() <= lim.max_yaw_rate * slack
    assert np.linalg.norm(out['alpha'], axis=1).max() <= lim.max_yaw_accel * slack


@pytest.fixture(params=sorted(STARTS))
def start(request):
    return STARTS[request.param]


@pytest.mark.parametrize('case', sorted(CASES))
def test_finite_differences_match_derivatives(case, start):
    pattern, params = CASES[case]
    traj = plan_trajectory(pattern, params, start, LIM, t_start=3.0)
    out = _dense(traj)
    p, v, a, q, w, al = (out[k] for k in ('p', 'v', 'a', 'q', 'w', 'alpha'))
    assert_allclose((p[2:] - p[:-2]) / (2 * DT), v[1:-1], atol=TOL_V, rtol=0)
    assert_allclose((v[2:] - v[:-2]) / (2 * DT), a[1:-1], atol=TOL_A, rtol=0)
    assert_allclose(_fd_world_rate(q, DT), w[1:-1], atol=TOL_W, rtol=0)
    assert_allclose((w[2:] - w[:-2]) / (2 * DT), al[1:-1], atol=TOL_ALPHA, rtol=0)
    assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    # No jump anywhere, in particular no quaternion sign flip: |dq| <= |w| dt / 2.
    dq = np.linalg.norm(np.diff(q, axis=0), axis=1)
    assert dq.max() <= 0.5 * LIM.max_yaw_rate * DT * 1.01


@pytest.mark.parametrize('case', sorted(CASES))
def test_limits_hold_on_every_sample(case, start):
    pattern, params = CASES[case]
    traj = plan_trajectory(pattern, params, start, LIM)
    _check_limits(_dense(traj, dt=0.01), LIM)


@pytest.mark.parametrize('case', sorted(CASES))
def test_starts_exactly_at_the_start_state(case):
    pattern, params = CASES[case]
    traj = plan_trajectory(pattern, params, MOVING_START, LIM, t_start=7.0)
    got = traj.sample(7.0)
    for name in ('p', 'v', 'a'):
        assert_allclose(getattr(got, name), getattr(MOVING_START, name), atol=1e-9)
    assert_allclose(got.q, MOVING_START.q, atol=1e-9)  # same sign, not only same attitude
    assert_allclose(got.w[2], MOVING_START.w[2], atol=1e-9)
    assert_allclose(got.alpha[2], MOVING_START.alpha[2], atol=1e-9)
    before = traj.sample(6.0)
    assert_allclose(before.p, got.p, atol=1e-12)


@pytest.mark.parametrize('case', ['waypoints_fixed', 'waypoints_3d', 'lawnmower', 'hold_pose'])
def test_finite_plan_ends_at_rest(case):
    pattern, params = CASES[case]
    traj = plan_trajectory(pattern, params, MOVING_START, LIM)
    assert math.isfinite(traj.duration)
    end = traj.sample(traj.t_end + 5.0)
    for name in ('v', 'a', 'w', 'alpha'):
        assert_allclose(getattr(end, name), 0.0, atol=1e-9)
    last = traj.sample(traj.t_end)
    assert_allclose(last.p, end.p, atol=1e-9)
    assert_allclose(last.v, 0.0, atol=1e-9)


def _passes(traj, waypoints, dt, vmax):
    """Largest distance from a waypoint to the nearest dense sample, minus the grid bound."""
    out = traj.sample_many(np.arange(traj.t_start, traj.t_end + dt, dt))
    d = np.linalg.norm(out['p'][None, :, :] - waypoints[:, None, :], axis=2).min(axis=1)
    return d.max() - 0.5 * vmax * dt


WAYPOINT_TOL = 1e-6   # m, beyond the grid resolution 0.5 * max_speed * dt


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(points=st.lists(st.tuples(*[st.floats(-15.0, 15.0)] * 3), min_size=1, max_size=7),
       vmax=st.floats(0.3, 2.0), amax=st.floats(0.1, 1.0),
       mode=st.sampled_from(['fixed', 'tangent']))
def test_random_waypoints_pass_within_tolerance(points, vmax, amax, mode):
    lim = Limits(max_speed=vmax, max_accel=amax, max_yaw_rate=0.5, max_yaw_accel=0.4)
    wps = np.array(points)
    # A moving start within the limits (as the current state of a previous plan is).
    start = DesiredState(p=MOVING_START.p, q=MOVING_START.q, w=MOVING_START.w,
                         v=0.6 * vmax * MOVING_START.v / np.linalg.norm(MOVING_START.v),
                         a=0.6 * amax * MOVING_START.a / np.linalg.norm(MOVING_START.a))
    traj = plan_trajectory('waypoints', {'positions': wps, 'yaw_mode': mode}, start, lim)
    dt = 0.02
    assert _passes(traj, wps, dt, vmax) <= WAYPOINT_TOL
    out = traj.sample_many(np.arange(traj.t_start, traj.t_end + 1.0, dt))
    _check_limits(out, lim)
    # C1/C2 across every sample: no velocity or acceleration steps.
    assert np.abs(np.diff(out['v'], axis=0)).max() <= amax * dt * 1.001
    assert_allclose(out['p'][-1], wps[-1], atol=1e-9)


def test_hundred_waypoints_are_all_passed():
    rng = np.random.default_rng(4)
    wps = np.cumsum(rng.uniform(-6.0, 6.0, (100, 3)), axis=0)
    traj = plan_trajectory('waypoints', {'positions': wps, 'yaw_mode': 'tangent'},
                           DesiredState(), LIM)
    knots = traj.sample_many(traj.knot_times)['p']
    d = np.linalg.norm(knots[None, :, :] - wps[:, None, :], axis=2).min(axis=1)
    assert d.max() <= 1e-9
    _check_limits(_dense(traj, dt=0.05), LIM)


REPLANS = [('waypoints_tangent', 'waypoints_fixed'), ('circle_cw', 'waypoints_yaws'),
           ('figure_eight', 'circle_ccw_center'), ('lawnmower', 'hold_pose'),
           ('helix', 'figure_eight'), ('waypoints_3d', 'lawnmower')]


@pytest.mark.parametrize('old_case,new_case', REPLANS)
@pytest.mark.parametrize('fraction', [0.23, 0.61])
def test_replanning_mid_segment_is_continuous(old_case, new_case, fraction):
    old = plan_trajectory(*CASES[old_case], STARTS['rest'], LIM, t_start=1.0)
    span = 40.0 if old.endless else old.duration
    t_now = old.t_start + fraction * span
    knots = old.knot_times
    assert not np.any(np.isclose(knots, t_now, atol=1e-3)), 'not mid-segment'
    new = old.replan(*CASES[new_case], t_now)
    a, b = old.sample(t_now), new.sample(t_now)
    for name in ('p', 'v', 'a', 'q'):
        assert_allclose(getattr(b, name), getattr(a, name), atol=1e-9, err_msg=name)
    assert_allclose(b.w[2], a.w[2], atol=1e-9)
    assert_allclose(b.alpha[2], a.alpha[2], atol=1e-9)
    # Stitched signal: old before t_now, new after; finite differences stay consistent.
    ts = t_now + DT * np.arange(-50, 51)
    oo, nn = old.sample_many(ts[ts < t_now]), new.sample_many(ts[ts >= t_now])
    p = np.vstack([oo['p'], nn['p']])
    v = np.vstack([oo['v'], nn['v']])
    acc = np.vstack([oo['a'], nn['a']])
    assert_allclose((p[2:] - p[:-2]) / (2 * DT), v[1:-1], atol=TOL_V, rtol=0)
    assert_allclose((v[2:] - v[:-2]) / (2 * DT), acc[1:-1], atol=TOL_A, rtol=0)
    _check_limits(_dense(new, dt=0.01), LIM)


def test_replan_when_rushing_away_from_the_goal_brakes_first():
    fast = DesiredState(p=[0.0, 0.0, 0.0], v=[LIM.max_speed * 0.97, 0.0, 0.0],
                        a=[0.3, 0.0, 0.0])
    traj = plan_trajectory('waypoints', {'positions': [[-0.5, 0.0, 0.0]]}, fast, LIM)
    out = _dense(traj, dt=0.01)
    slack = 1.0 + 1e-9
    assert np.linalg.norm(out['a'], axis=1).max() <= LIM.max_accel * slack
    assert_allclose(traj.sample(traj.t_end).p, [-0.5, 0.0, 0.0], atol=1e-9)
    assert_allclose((out['p'][2:] - out['p'][:-2]) / 0.02, out['v'][1:-1], atol=TOL_V * 10)


@pytest.mark.parametrize('yaws', [[math.radians(170), math.radians(-170), math.radians(175)],
                                  [math.radians(-179), math.radians(179)]])
def test_yaw_wraps_through_180_without_a_two_pi_turn(yaws):
    start = DesiredState(q=quat_from_euler(0.0, 0.0, math.radians(160)))
    wps = [[3.0 * (i + 1), 0.0, 0.0] for i in range(len(yaws))]
    traj = plan_trajectory('waypoints', {'positions': wps, 'yaws': yaws,
                                         'yaw_mode': 'waypoint'}, start, LIM)
    out = _dense(traj)
    # Total rotation travelled = integral of |w| dt: the short ways, not 2 pi.
    expected = abs(math.remainder(yaws[0] - math.radians(160), 2 * math.pi)) + sum(
        abs(math.remainder(b - a, 2 * math.pi)) for a, b in zip(yaws[:-1], yaws[1:]))
    travelled = np.abs(out['w'][:, 2]).sum() * DT
    assert_allclose(travelled, expected, rtol=0.02)
    assert np.linalg.norm(np.diff(out['q'], axis=0), axis=1).max() < 0.01
    for i, k in enumerate(traj.knot_times[1:]):
        q = traj.sample(k).q
        yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
        assert abs(math.remainder(yaw - yaws[i], 2 * math.pi)) < 1e-9


def test_circle_tangent_yaw_crosses_180_smoothly():
    traj = plan_trajectory('circle', {'radius': 3.0, 'speed': 0.6}, STARTS['rest'], LIM)
    out = traj.sample_many(np.arange(traj.t_end, traj.t_end + 80.0, 0.01))
    yaw = np.arctan2(2 * (out['q'][:, 0] * out['q'][:, 3]), 1 - 2 * out['q'][:, 3] ** 2)
    assert np.any(np.abs(yaw) > 3.1), 'the test must cross +-180 deg'
    assert np.linalg.norm(np.diff(out['q'], axis=0), axis=1).max() < 0.01
    assert_allclose(out['w'][:, 2], 0.6 / 3.0, rtol=1e-9)
    heading = np.arctan2(out['v'][:, 1], out['v'][:, 0])
    assert np.abs(np.remainder(yaw - heading + math.pi, 2 * math.pi) - math.pi).max() < 1e-9


@pytest.mark.parametrize('pattern,params', [
    ('circle', {'radius': 4.0, 'center': [0.0, 0.0, 2.0]}),
    ('helix', {'radius': 4.0, 'center': [0.0, 0.0, 2.0], 'pitch': 2.0}),
])
def test_endless_pattern_ramps_in_then_follows_the_curve(pattern, params):
    start = DesiredState(p=[8.0, 1.0, 0.0])
    traj = plan_trajectory(pattern, params, start, LIM)
    assert traj.endless and traj.duration == math.inf
    assert_allclose(traj.sample(traj.t_start).v, 0.0, atol=1e-12)
    out = traj.sample_many(np.linspace(traj.t_end, traj.t_end + 100.0, 500))
    assert_allclose(np.hypot(out['p'][:, 0], out['p'][:, 1]), 4.0, atol=1e-9)
    speed = np.linalg.norm(out['v'], axis=1)
    assert_allclose(speed, speed[0], rtol=1e-9)
    if pattern == 'helix':
        assert_allclose(np.diff(out['p'][:, 2]) > 0, True)


def test_sampling_is_deterministic():
    a = plan_trajectory(*CASES['waypoints_tangent'], MOVING_START, LIM, t_start=2.0)
    b = plan_trajectory(*CASES['waypoints_tangent'], MOVING_START, LIM, t_start=2.0)
    ts = np.linspace(0.0, a.t_end + 1.0, 777)
    ra, rb = a.sample_many(ts), b.sample_many(ts)
    for name in ('p', 'q', 'v', 'w', 'a', 'alpha'):
        np.testing.assert_array_equal(ra[name], rb[name])
    s1, s2 = a.sample(5.5), a.sample(5.5)
    np.testing.assert_array_equal(s1.p, s2.p)
    np.testing.assert_array_equal(s1.p, a.sample_many([5.5])['p'][0])


def test_hold_without_pose_stops_smoothly_and_stays():
    traj = plan_trajectory('hold', {}, MOVING_START, LIM)
    out = _dense(traj, dt=0.01)
    _check_limits(out, LIM)
    end = traj.sample(traj.t_end + 10.0)
    assert_allclose(end.v, 0.0)
    assert np.linalg.norm(end.p - MOVING_START.p) < 5.0
    rest = plan_trajectory('hold', {}, STARTS['rest'], LIM)
    assert_allclose(rest.sample(100.0).p, STARTS['rest'].p)
    assert_allclose(rest.sample(100.0).q, STARTS['rest'].q)


@pytest.mark.parametrize('pattern,params,limits', [
    ('spiral', {}, None),
    ('waypoints', {}, None),
    ('waypoints', {'positions': [[0.0, 0.0, float('nan')]]}, None),
    ('waypoints', {'positions': [[0.0, 1.0]]}, None),
    ('waypoints', {'positions': [[1.0, 0.0, 0.0]], 'yaw_mode': 'sideways'}, None),
    ('waypoints', {'positions': [[1.0, 0.0, 0.0]], 'orientations': [[0, 0, 0, 0]]}, None),
    ('circle', {'radius': -1.0}, None),
    ('lawnmower', {'rows': 3, 'row_spacing': 2.0, 'turn_radius': 1.5}, None),
    ('hold', {}, {'max_speed': 0.0}),
    ('hold', {}, {'max_speed': 1.0, 'top_speed': 2.0}),
])
def test_invalid_requests_raise(pattern, params, limits):
    with pytest.raises(TrajectoryError):
        plan_trajectory(pattern, params, DesiredState(), limits)


def test_invalid_start_raises():
    bad = DesiredState(p=[0.0, float('inf'), 0.0])
    with pytest.raises(TrajectoryError, match='start.p'):
        plan_trajectory('hold', {}, bad, LIM)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=st.sampled_from(sorted(CASES)), seed=st.integers(0, 2 ** 31 - 1),
       vfrac=st.floats(0.0, 0.9), afrac=st.floats(0.0, 0.9), wfrac=st.floats(-0.9, 0.9),
       alfrac=st.floats(-0.5, 0.5), tilt=st.floats(0.0, 0.4))
# Found by hypothesis on a fresh clone: 87.5 % of the speed limit and accelerating
# outwards; a single braking quintic overshot the limit (1.2009 m/s) before the
# acceleration release segment existed.
@example(case='circle_ccw_center', seed=12220, vfrac=0.875, afrac=0.890625, wfrac=0.0,
         alfrac=0.0, tilt=0.0)
def test_random_start_states_within_limits_stay_within_limits(case, seed, vfrac, afrac,
                                                              wfrac, alfrac, tilt):
    """
    Start states well inside the limits (as a replan sees them): limits and continuity.

    Not every state inside the limits has a continuation within them (a yaw rate near
    its limit with the yaw acceleration pushing further needs a jerk the quintic family
    does not have), hence |alpha| <= 0.5 of its limit here.
    """
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(2, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    start = DesiredState(
        p=rng.uniform(-3.0, 3.0, 3), q=quat_from_euler(tilt, -0.5 * tilt, rng.uniform(-4, 4)),
        v=vfrac * LIM.max_speed * dirs[0], a=afrac * LIM.max_accel * dirs[1],
        w=[0.0, 0.0, wfrac * LIM.max_yaw_rate], alpha=[0.0, 0.0, alfrac * LIM.max_yaw_accel])
    traj = plan_trajectory(*CASES[case], start, LIM, t_start=2.0)
    out = traj.sample_many(np.arange(2.0, 2.0 + min(traj.duration + 1.0, 60.0), 0.01))
    _check_limits(out, LIM)
    assert np.abs(np.diff(out['v'], axis=0)).max() <= LIM.max_accel * 0.01 * 1.001
    assert np.linalg.norm(np.diff(out['q'], axis=0), axis=1).max() <= \
        0.5 * LIM.max_yaw_rate * 0.01 * 1.001
    got = traj.sample(2.0)
    for name in ('p', 'v', 'a', 'q'):
        assert_allclose(getattr(got, name), getattr(start, name), atol=1e-9, err_msg=name)
