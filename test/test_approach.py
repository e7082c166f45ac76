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
TILT_LIMIT_DEG of roll or pitch, and there within 0.1 m (EXCEPTIONS: none left). The
issue's 1.5 x the thrust-limited time is measured by bench/bench_large_step.py and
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
from uuv_smc.core.simulation.step_response import holds_velocity
from uuv_smc.core.simulation.step_response import step_case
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


def test_the_governor_seeks_the_thrust_while_bounded_and_returns_to_one_after():
    # inverse_dynamics on the BlueROV2 cruised at 0.55 of the top speed: its K s' alone
    # cannot make up the WU model's damping error, and kappa stopped at 1. Bounded and
    # unsaturated, kappa now rises above 1 (to the edge of the thrust); released, back to 1.
    ctrl = builder.build_controller(_params('bluerov2_heavy', 'inverse_dynamics')).controller
    far = DesiredState.hold([30.0, 0.0, 10.0], [1.0, 0.0, 0.0, 0.0])
    nu = np.array([0.6, 0.0, 0.0, 0.0, 0.0, 0.0])
    ks, sat = [], []
    for k in range(150):
        out = ctrl.update(0.02 * k, np.array([0.0, 0.0, 10.0]), [1.0, 0, 0, 0], nu, far, 0.02)
        ks.append(ctrl.governor_kappa)
        sat.append(out.saturated)
    assert max(ks) > 1.2
    # it rises only while the wrench has headroom, at GOV_RECOVER = 0.5/s
    rises = np.diff(ks) > 0.0
    assert not np.any(rises & np.array(sat[1:]))
    assert np.max(np.diff(ks)) <= 0.5 * 0.02 + 1e-12
    near = DesiredState.hold([0.0, 0.0, 10.0], [1.0, 0.0, 0.0, 0.0])
    k0 = ctrl.governor_kappa
    for k in range(int((k0 - 1.0) / 0.01) + 2):
        ctrl.update(3.0 + 0.02 * k, np.array([0.0, 0.0, 10.0]), [1.0, 0, 0, 0], np.zeros(6),
                    near, 0.02)
    assert_allclose(ctrl.governor_kappa, 1.0, rtol=0, atol=0)


def test_pid_coriolis_feedforward_adds_the_nominal_munk_moment():
    # the RexROV's PID: in a bounded approach the nominal C(nu) nu of the velocity flown is
    # added in roll and pitch (the Munk moment (Z_wdot - X_udot) u w held it nose down);
    # nothing else changes
    params = _params('rexrov', 'pid')
    assert params['pid.coriolis_feedforward'] is True
    off = dict(params)
    off['pid.coriolis_feedforward'] = False
    on_c = builder.build_controller(params).controller
    off_c = builder.build_controller(off).controller
    nu = np.array([1.2, 0.1, 0.5, 0.01, -0.02, 0.05])
    d = DesiredState.hold([30.0, 0.0, 70.0], [1.0, 0.0, 0.0, 0.0])
    a = on_c.update(0.0, np.array([0.0, 0.0, 60.0]), [1.0, 0, 0, 0], nu, d, 0.02)
    b = off_c.update(0.0, np.array([0.0, 0.0, 60.0]), [1.0, 0, 0, 0], nu, d, 0.02)
    munk = VehicleModel(load_vehicle('rexrov')).coriolis_forces(nu)
    assert not a.saturated and not b.saturated
    assert_allclose(a.tau[3:5] - b.tau[3:5], munk[3:5], rtol=1e-9, atol=1e-9)
    assert_allclose(a.tau[[0, 1, 2, 5]], b.tau[[0, 1, 2, 5]], rtol=0, atol=0)


def test_holding_a_speed_level_takes_the_munk_moment_too():
    # the RexROV's added masses differ by 2.9 t (Z_wdot - X_udot): an oblique translation
    # needs (Z_wdot - X_udot) u w of pitch to stay level, so it holds less speed than the
    # damping alone allows (thrust_limited_time counts it)
    params = load_vehicle('rexrov_gazebo')
    model = VehicleModel(params)
    alloc = ThrusterAllocator(params.thrusters)
    nu = np.array([1.3, 0.0, 1.3, 0.0, 0.0, 0.0])
    tau = model.damping_forces(nu) + model.g(np.array((1.0, 0.0, 0.0, 0.0)))
    f = alloc.T_pinv @ tau
    assert np.all(f <= alloc.f_max) and np.all(f >= alloc.f_min)    # the damping alone
    assert abs(model.coriolis_forces(nu)[4]) > 4000.0
    assert not holds_velocity(model, alloc, nu)
    assert holds_velocity(model, alloc, 0.5 * nu)


@pytest.mark.slow
@pytest.mark.parametrize('vehicle, ctype, direction, distance, dyaw', [
    # 31.6 s against 29.0 allowed before: cruised at 0.55 of the top speed
    ('bluerov2_heavy', 'inverse_dynamics', (0.408, 0.318, -0.856), 14.2, 0.26),
    # a half-turn while it descends: pitched 13.3 deg before (the Munk moment)
    ('rexrov', 'pid', (0.958, 0.0, 0.287), 30.0, math.pi),
    # 4.38 s against 3.95 allowed before the PID fed its braking reference forward
    # (theory eq. 7.5): it lagged the profile and closed the rest on its linear law
    ('rexrov', 'pid', (-0.49, 0.85, -0.21), 2.4, math.radians(-144.0)),
])
def test_steps_that_were_late_or_tilted_are_upright_and_on_time(vehicle, ctype, direction,
                                                                distance, dyaw):
    m = step_case(vehicle, ctype, np.asarray(direction), distance, dyaw)
    assert max(m['max_roll_deg'], m['max_pitch_deg']) <= 10.0, m
    assert m['final_error_m'] <= 0.1, m
    assert m['arrival_s'] <= m['allowed_s'], m


@pytest.mark.slow
def test_the_pid_feeds_forward_the_change_of_speed_not_the_turn_of_the_reference():
    # a 46 m RexROV step in the 0.3 m/s current: fed forward whole, nu_r_dot carries the
    # turn of the reference in the body frame (omega x e of a far e), which the PID's
    # missing C(nu) nu does not cancel, and the cruise rocked in heave and pitch to 17 deg;
    # along nu_r only (theory eq. 7.5) it stays level
    dyaw = math.radians(-57.0)
    direction = np.array((-0.72, 0.69, 0.01)) / np.linalg.norm((-0.72, 0.69, 0.01))
    m = step_case('rexrov', 'pid', direction, 46.4, dyaw,
                  CURRENT * np.array((math.cos(dyaw), math.sin(dyaw), 0.0)))
    assert max(m['max_roll_deg'], m['max_pitch_deg']) <= 5.0, m
    assert m['final_error_m'] <= 0.1, m
    assert m['arrival_s'] <= m['allowed_s'], m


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
#: Exceptions (tilt limit, horizon) per (vehicle, controller): none left. The RexROV's
#: PID had (13.0, 3.0) until it fed the Munk moment forward (docs/theory.md sec. 7.2).
TILT_LIMIT_DEG = 10.0
HORIZON = 2.0
EXCEPTIONS = {}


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
