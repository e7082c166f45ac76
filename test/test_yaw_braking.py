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

"""The yaw braking profile of the bounded approach (theory eq. 7.6, ``bounds.brake_yaw``)."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.control import builder
from uuv_smc.core.control import ops
from uuv_smc.core.control.approach import yaw_braking_deceleration
from uuv_smc.core.control.bounds import brake_yaw
from uuv_smc.core.control.gains import schema_prefix
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import closed_loop as cl
from uuv_smc.core.simulation.step_response import step_metrics

#: A yaw deceleration of the RexROV's size (rad/s^2), as the kernel holds it: 1 / (2 a).
A = 3.0
INV_2A = 0.5 / A


def _cases(seed, n):
    """Yield (k, e, e_dot): slopes 1-6 /s, heading errors 1-3 rad of either sign."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (float(rng.uniform(1.0, 6.0)),
               float(rng.choice((-1.0, 1.0)) * rng.uniform(1.0, 3.0)),
               float(rng.standard_normal()))


def _rate(k, e):
    """Return the bounded error-driven yaw rate at ``e`` (the law's ``k e`` where free)."""
    lim, f, _ = brake_yaw(ops.SCALAR, k, e, 0.0, INV_2A)
    return f if lim else k * e


@pytest.mark.parametrize('seed', [1, 2])
def test_over_the_profile_the_rate_is_the_one_that_stops_the_turn_in_the_error(seed):
    for k, e, e_dot in _cases(seed, 20):
        lim, f, _ = brake_yaw(ops.SCALAR, k, e, e_dot, INV_2A)
        binds = k * k * abs(e) > 2.0 * A
        assert lim == binds
        if binds:
            # sqrt(2 a |e|), toward the target; to rounding
            assert_allclose(f, math.copysign(math.sqrt(2.0 * A * abs(e)), e), rtol=1e-14)
            assert abs(f) < abs(k * e)


def test_inside_it_and_off_it_binds_nowhere():
    # |e| <= 2 a / k^2 (the linear law's own range) and a profile turned off (0)
    for e in (0.0, 1e-3, -0.1, 0.5, 2.0 * A / 9.0 * 0.999):
        assert brake_yaw(ops.SCALAR, 3.0, e, 1.0, INV_2A) == (False, None, None)
        assert brake_yaw(ops.SCALAR, 3.0, 10.0 * (e + 1.0), 1.0, 0.0) == (False, None, None)


@pytest.mark.parametrize('seed', [3, 4])
def test_the_derivative_is_the_bounded_rates_time_derivative(seed):
    # central differences of f(e(t)); step 1e-6 s, error O(h^2) plus rounding
    h = 1e-6
    for k, e, e_dot in _cases(seed, 20):
        lim, _, fd = brake_yaw(ops.SCALAR, k, e, e_dot, INV_2A)
        if not lim:
            continue
        numeric = (_rate(k, e + h * e_dot) - _rate(k, e - h * e_dot)) / (2.0 * h)
        assert_allclose(fd, numeric, rtol=1e-6, atol=1e-9)


def test_a_batch_gets_each_case_the_scalar_bits():
    rows = list(_cases(5, 16))
    # every other case with its profile off (the batch's 0 for a case without one)
    inv = np.array([INV_2A if i % 2 else 0.0 for i in range(len(rows))])
    k, e, ed = (np.array([r[i] for r in rows]) for i in range(3))
    lim, f, fd = brake_yaw(ops.ARRAY, k, e, ed, inv)
    for j, row in enumerate(rows):
        s_lim, s_f, s_fd = brake_yaw(ops.SCALAR, row[0], row[1], row[2], float(inv[j]))
        assert bool(lim[j]) == bool(s_lim)
        if s_lim:
            assert f[j] == s_f and fd[j] == s_fd


@pytest.mark.parametrize('vehicle', ['bluerov2_heavy', 'rexrov'])
def test_the_yaw_deceleration_is_the_fraction_of_the_moment_over_the_inertia(vehicle):
    params = load_vehicle(vehicle)
    model = VehicleModel(params)
    _, limits = builder.wrench_limits(params)
    a = yaw_braking_deceleration(model, limits, 0.5)
    assert_allclose(a * model.M[5, 5] / 0.5, limits[5], rtol=1e-12)
    assert yaw_braking_deceleration(model, limits, 0.0) is None
    assert yaw_braking_deceleration(model, np.full(6, np.inf), 0.5) is None


def _turn(ctype, dyaw, fraction):
    params = read_ros_params(resolve_config('smc_rexrov'))
    params['controller_type'] = ctype
    params[f'{schema_prefix(ctype)}.braking_fraction'] = fraction
    b = builder.build_controller(params)
    plant = load_vehicle(read_ros_params(resolve_config('plant_rexrov'),
                                         'plant_simulator')['vehicle_config'])
    p = np.array((0.0, 0.0, 60.0))
    out = cl.simulate(plant, b.vehicle, ctype, None,
                      cl.StationKeeping(p=p, q=quat_from_euler(0.0, 0.0, dyaw)), 12.0,
                      controller=b.controller,
                      x0=np.concatenate((p, (1.0, 0.0, 0.0, 0.0), np.zeros(6))),
                      substep=0.01)
    return step_metrics(out, p, yaw_target=dyaw)


@pytest.mark.parametrize('ctype', ['smc', 'pid'])
def test_a_half_turn_overshoots_less_with_the_yaw_profile(ctype):
    # the RexROV turning 170 deg on the spot: past the target by 9.1 (smc) and 11.6 deg
    # (pid) with braking_fraction 0 (no profile), 7.3 and 9.5 deg with the shipped 0.5
    # (measured; the margin below is a degree)
    off = _turn(ctype, math.radians(170.0), 0.0)['yaw_overshoot_deg']
    on = _turn(ctype, math.radians(170.0), 0.5)
    assert on['yaw_overshoot_deg'] < off - 1.0, (on, off)
    assert max(on['max_roll_deg'], on['max_pitch_deg']) <= 10.0
