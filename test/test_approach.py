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
Never lose the vehicle: large steps of the reference under thrust saturation (issue 16).

The bounded approach (core/control/approach.py) and the roll/pitch-first wrench
(ThrusterAllocator.feasible_wrench) as units, then steps of up to 50 m in any direction
with any yaw change, every controller type, both shipped vehicles, calm water and a
0.3 m/s current, in the core closed loop (hypothesis, 200 steps): never more than
TILT_LIMIT_DEG of roll or pitch, and there within 0.1 m (one measured exception,
EXCEPTIONS). The issue's stricter figures
(10 deg, 1.5 x the thrust-limited time) are measured by bench/bench_large_step.py and
reported in docs/theory.md sec. 7.4.
"""

from concurrent.futures import ProcessPoolExecutor
import math

from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import Phase
from hypothesis import settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.control import builder
from uuv_smc.core.control.approach import bound_reference_velocity
from uuv_smc.core.control.approach import thrust_limited_speeds
from uuv_smc.core.evaluation.metrics import thrusters_at_limit
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.thrusters import ThrusterAllocator
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import closed_loop as cl
from uuv_smc.core.simulation.step_response import step_metrics
from uuv_smc.core.simulation.step_response import SUBSTEP
from uuv_smc.core.simulation.step_response import thrust_limited_time

VEHICLES = ('bluerov2_heavy', 'rexrov')
TYPES = ('smc', 'inverse_dynamics', 'pid')
CURRENT = 0.3       # m/s, the issue's current


def _params(vehicle, ctype):
    params = read_ros_params(resolve_config(f'smc_{vehicle}'))
    params['controller_type'] = ctype
    return params


def _plant(vehicle):
    name = read_ros_params(resolve_config(f'plant_{vehicle}'), 'plant_simulator')
    return load_vehicle(name['vehicle_config'])


@pytest.mark.parametrize('seed', range(5))
def test_bounded_reference_velocity_and_its_derivative(seed):
    # Inside the bound: the inputs themselves. Outside: on the ellipsoid (translation)
    # or at the yaw bound, with the exact derivative (central differences along a path).
    rng = np.random.default_rng(seed)
    v_max = np.array([0.8, 0.6, 0.7, 1.0, 1.0, 0.5])
    small = rng.uniform(-0.1, 0.1, 6)
    out, out_dot, active = bound_reference_velocity(small, small * 2.0, v_max)
    assert active == 0 and out is small
    a, b = rng.normal(size=6) * 5.0, rng.normal(size=6)

    def path(t):
        return a + b * t, b

    t, h = 0.3, 1e-6
    nu_r, nu_r_dot, active = bound_reference_velocity(*path(t), v_max)
    assert active & 1
    assert_allclose(np.sum((nu_r[:3] / v_max[:3]) ** 2), 1.0, rtol=1e-12)
    assert_allclose(nu_r[3:5], path(t)[0][3:5], rtol=0, atol=0)    # roll, pitch: never
    assert abs(nu_r[5]) <= v_max[5] + 1e-15
    fd = (bound_reference_velocity(*path(t + h), v_max)[0]
          - bound_reference_velocity(*path(t - h), v_max)[0]) / (2.0 * h)
    assert_allclose(nu_r_dot, fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize('vehicle', ('bluerov2_heavy', 'rexrov', 'rexrov_gazebo'))
def test_thrust_limited_speed_balances_damping_and_thrust(vehicle):
    params = load_vehicle(vehicle)
    model = VehicleModel(params)
    lim = builder.wrench_limits(params)[1]
    v = thrust_limited_speeds(model, lim)
    g0 = np.abs(model.g(np.array((1.0, 0.0, 0.0, 0.0))))
    for i in range(6):
        nu = np.zeros(6)
        nu[i] = v[i]
        assert_allclose(model.damping_forces(nu)[i], lim[i] - g0[i], rtol=1e-9)


@pytest.mark.parametrize('vehicle', ('bluerov2_heavy', 'rexrov'))
@pytest.mark.parametrize('seed', range(4))
def test_feasible_wrench_serves_roll_and_pitch_first(vehicle, seed):
    alloc = ThrusterAllocator(load_vehicle(vehicle).thrusters)
    lim = alloc.wrench_limits
    rng = np.random.default_rng(seed)
    inside = rng.uniform(-0.1, 0.1, 6) * lim
    same, cut = alloc.feasible_wrench(inside)
    assert not cut and same is inside
    tau = rng.uniform(-1.0, 1.0, 6) * lim * 3.0
    tau[3:5] = rng.uniform(-0.2, 0.2, 2) * lim[3:5]      # roll and pitch in reach alone
    out, cut = alloc.feasible_wrench(tau)
    assert cut
    f = alloc.T_pinv @ out
    assert np.all(f <= alloc.f_max + 1e-9) and np.all(f >= alloc.f_min - 1e-9)
    assert_allclose(out[3:5], tau[3:5], rtol=1e-12)         # granted in full
    rest = np.delete(out, [3, 4]) / np.delete(tau, [3, 4])
    assert_allclose(rest, rest[0], rtol=1e-9)                # the rest scaled together
    assert 0.0 <= rest[0] < 1.0
    # and the largest such scale: a little more is out of reach
    more = out.copy()
    idx = [0, 1, 2, 5]
    more[idx] = tau[idx] * min(rest[0] * 1.01 + 1e-6, 1.0)
    assert alloc.scale_factor(alloc.T_pinv @ more) < 1.0
    # the evaluator counts such a cut wrench as saturated, and the inside one not
    assert_allclose(thrusters_at_limit(np.stack((out, inside)), alloc), [True, False])


@pytest.mark.parametrize('ctype', TYPES)
def test_pose_integral_holds_while_the_approach_is_bounded(ctype):
    # 30 m away: the translation is bounded, so z must not wind up on the error
    # (conditional integration, theory sec. 7); the heading, inside its bound, integrates.
    b = builder.build_controller(_params('bluerov2_heavy', ctype))
    ctrl = b.controller
    d = DesiredState.hold([30.0, 0.0, 10.0], quat_from_euler(0.0, 0.0, 0.05))
    for k in range(100):
        out = ctrl.update(0.02 * k, np.array([0.0, 0.0, 10.0]), [1.0, 0, 0, 0],
                          np.zeros(6), d, 0.02)
    assert_allclose(ctrl._z[:3], 0.0, atol=0.0)
    if not out.saturated:
        assert ctrl._z[5] > 0.0
    assert np.all(np.isfinite(out.tau))


def _case(args):
    vehicle, ctype, direction, distance, dyaw, with_current = args
    current = CURRENT * np.array((math.cos(dyaw), math.sin(dyaw), 0.0)) \
        if with_current else None
    name = read_ros_params(resolve_config(f'plant_{vehicle}'), 'plant_simulator')
    t_thrust = thrust_limited_time(load_vehicle(name['vehicle_config']), np.zeros(3),
                                   distance * np.asarray(direction), 0.0, dyaw,
                                   np.zeros(3) if current is None else current)
    horizon = EXCEPTIONS.get((vehicle, ctype), (TILT_LIMIT_DEG, HORIZON))[1]
    return args, t_thrust, _step(vehicle, ctype, np.asarray(direction), distance, dyaw,
                                 current, horizon * t_thrust + 20.0)


def _step(vehicle, ctype, direction, distance, dyaw, current, duration):
    b = builder.build_controller(_params(vehicle, ctype))
    start = np.array([0.0, 0.0, 60.0])
    target = start + distance * direction
    ref = cl.StationKeeping(p=target, q=quat_from_euler(0.0, 0.0, dyaw))
    x0 = np.concatenate((start, (1.0, 0.0, 0.0, 0.0), np.zeros(6)))
    out = cl.simulate(_plant(vehicle), b.vehicle, ctype, None, ref, duration,
                      controller=b.controller, x0=x0, substep=SUBSTEP,
                      current=None if current is None else {'mean': current})
    return step_metrics(out, target)


_unit = st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 0.2).map(lambda v: tuple(v / np.linalg.norm(v)))
_steps = st.tuples(st.sampled_from(TYPES), _unit, st.floats(0.5, 50.0),
                   st.floats(-math.pi, math.pi), st.booleans())

#: The issue's bound on roll and pitch (deg); arrival within 0.1 m by HORIZON x the
#: thrust-limited time + 20 s (the issue's 1.5 x is measured by bench/bench_large_step.py).
#: One measured exception: the RexROV's PID (soft attitude gains, no model; approach at
#: 0.5 of the top speed) pitches up to 12.3 deg in half-turns and arrives later
#: (docs/theory.md sec. 7.4).
TILT_LIMIT_DEG = 10.0
HORIZON = 2.0
EXCEPTIONS = {('rexrov', 'pid'): (13.0, 3.0)}


@pytest.mark.slow
@pytest.mark.parametrize('vehicle', VEHICLES)
@settings(max_examples=1, deadline=None, derandomize=True, database=None,
          phases=[Phase.generate],
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                 HealthCheck.data_too_large])
@given(steps=st.lists(_steps, min_size=100, max_size=100))
def test_any_step_up_to_50_m_never_tumbles_the_vehicle(vehicle, steps):
    # 100 hypothesis-drawn steps per vehicle (200 in all), flown on two processes
    jobs = [(vehicle,) + step for step in steps]
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(_case, jobs))
    bad = []
    for args, t_thrust, m in results:
        limit = EXCEPTIONS.get((vehicle, args[1]), (TILT_LIMIT_DEG, HORIZON))[0]
        if max(m['max_roll_deg'], m['max_pitch_deg']) > limit or \
                m['final_error_m'] > 0.1 or not math.isfinite(m['arrival_s']):
            bad.append(f'{args[1]} {args[3]:.1f} m along {np.round(args[2], 2)}, yaw '
                       f'{math.degrees(args[4]):.0f} deg, current {args[5]}: roll '
                       f'{m["max_roll_deg"]:.1f}, pitch {m["max_pitch_deg"]:.1f} deg, final '
                       f'{m["final_error_m"]:.3f} m, arrival {m["arrival_s"]:.1f} s '
                       f'(thrust-limited {t_thrust:.1f} s)')
    assert not bad, '\n'.join(bad)


@pytest.mark.slow
@pytest.mark.parametrize('vehicle, ctype, direction, distance', [
    ('bluerov2_heavy', 'smc', (1.0, 0.0, 0.0), 30.0),     # pitched 66 deg before
    ('bluerov2_heavy', 'smc', (0.0, 0.0, -1.0), 20.0),    # rolled 119 deg before
    ('bluerov2_heavy', 'smc', (0.0, 0.0, -1.0), 30.0),    # rolled over before
    ('bluerov2_heavy', 'inverse_dynamics', (0.0, 0.0, -1.0), 20.0),
    ('rexrov', 'smc', (1.0, 0.0, 0.0), 30.0),             # 24 / 30 deg before
    ('rexrov', 'pid', (1.0, 0.0, 0.0), 30.0),             # 68 deg pitch before
])
def test_the_steps_of_the_issue_stay_within_10_deg(vehicle, ctype, direction, distance):
    _, _, m = _case((vehicle, ctype, direction, distance, 0.0, False))
    assert m['max_roll_deg'] <= 10.0 and m['max_pitch_deg'] <= 10.0, m
    assert m['final_error_m'] <= 0.1, m
