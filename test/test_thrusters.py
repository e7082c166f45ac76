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

"""Tests of thruster allocation, saturation and lag."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.errors import VehicleConfigError
from uuv_smc.core.model.thrusters import allocation_matrix, ThrusterAllocator, ThrusterBank
from uuv_smc.core.model.vehicle import Thruster
from uuv_smc.core.model.vehicle_file import load_vehicle

VEHICLES = ('bluerov2_heavy', 'bluerov2_heavy_wu', 'rexrov')


@pytest.fixture(scope='module', params=VEHICLES)
def vehicle(request):
    return load_vehicle(request.param)


def test_allocation_matrix_columns():
    t = Thruster(position=[0.5, 0.2, -0.1], direction=[0, 1, 0], min_thrust=-1,
                 max_thrust=1)
    B = allocation_matrix([t])
    # force along +y at r: moment r x F = (-(-0.1) * 1, 0, 0.5 * 1)... computed by hand
    assert_allclose(B[:, 0], [0, 1, 0, 0.1, 0.0, 0.5], atol=1e-15)


def test_allocation_identity_inside_limits(vehicle):
    alloc = ThrusterAllocator(vehicle)
    rng = np.random.default_rng(0)
    lim = alloc.wrench_limits
    for _ in range(50):
        direction = rng.normal(size=6)
        tau = direction / np.max(np.abs(direction) / lim) / 6.0  # well inside
        f = alloc.allocate(tau)
        assert alloc.scale_factor(alloc.T_pinv @ tau) == 1.0
        assert_allclose(alloc.wrench(f), tau, atol=1e-9 * np.abs(tau).max())
        assert np.all(f <= alloc.f_max) and np.all(f >= alloc.f_min)


def test_direction_preserved_outside_limits(vehicle):
    alloc = ThrusterAllocator(vehicle)
    rng = np.random.default_rng(1)
    for _ in range(50):
        tau = rng.normal(size=6) * alloc.wrench_limits * 5.0
        f = alloc.allocate(tau)
        w = alloc.wrench(f)
        assert np.all(f <= alloc.f_max + 1e-9) and np.all(f >= alloc.f_min - 1e-9)
        # w = s tau with 0 < s < 1
        s = (w @ tau) / (tau @ tau)
        assert 0.0 < s < 1.0
        assert_allclose(w, s * tau, atol=1e-9 * np.abs(tau).max())
        # at least one thruster is at its limit (the scaling is not over-conservative)
        at_max = np.isclose(f, alloc.f_max, rtol=1e-9)
        at_limit = at_max | np.isclose(f, alloc.f_min, rtol=1e-9)
        assert at_limit.any()


def test_wrench_limits_are_tight(vehicle):
    alloc = ThrusterAllocator(vehicle)
    lim = alloc.wrench_limits
    assert lim.shape == (6,) and np.all(lim > 0)
    for j in range(6):
        for sign in (1.0, -1.0):
            e = np.zeros(6)
            e[j] = sign * lim[j]
            assert_allclose(alloc.wrench(alloc.allocate(e)), e, atol=1e-9 * lim[j])
        # 1 % more in the weaker direction is out of reach
        e = np.zeros(6)
        e[j] = 1.01 * lim[j]
        f_pos = alloc.T_pinv @ e
        f_neg = -f_pos
        assert min(alloc.scale_factor(f_pos), alloc.scale_factor(f_neg)) < 1.0


def test_bluerov_surge_limit_by_hand():
    # Four horizontal thrusters at 45 deg; reverse thrust (34.5 N at 14 V) limits:
    # X_max = 4 * 34.5 * cos(45 deg).
    alloc = ThrusterAllocator(load_vehicle('bluerov2_heavy'))
    assert_allclose(alloc.wrench_limits[0], 4 * 34.5 * math.cos(math.pi / 4), rtol=1e-3)
    assert_allclose(alloc.wrench_limits[2], 4 * 34.5, rtol=1e-9)


def test_rank_deficient_allocator_rejected():
    ts = [Thruster(position=[0, 0, 0], direction=[1, 0, 0], min_thrust=-1, max_thrust=1)
          for _ in range(6)]
    with pytest.raises(VehicleConfigError, match='rank'):
        ThrusterAllocator(ts)
    with pytest.raises(VehicleConfigError, match='thrusters'):
        ThrusterAllocator([])


def test_thruster_bank_lag_is_exact():
    v = load_vehicle('bluerov2_heavy')
    bank = ThrusterBank(v)
    tc = v.thrusters[0].time_constant
    cmd = np.array([10.0, -10.0, 20.0, 0, 0, 0, 0, 0])
    for _ in range(10):
        bank.step(cmd, tc / 10)
    assert_allclose(bank.state, cmd * (1 - math.exp(-1.0)), rtol=1e-12)
    # one big step equals many small ones (exact discretisation)
    bank2 = ThrusterBank(v)
    bank2.step(cmd, tc)
    assert_allclose(bank2.state, bank.state, rtol=1e-12)


def test_thruster_bank_saturation_and_instant():
    ts = [Thruster(position=[0, 0, 0], direction=[1, 0, 0], min_thrust=-2, max_thrust=3,
                   time_constant=0.0),
          Thruster(position=[0, 0, 0], direction=[1, 0, 0], min_thrust=-2, max_thrust=3,
                   time_constant=0.1)]
    bank = ThrusterBank(ts)
    bank.step([10.0, -10.0], 0.01)
    assert bank.state[0] == 3.0
    assert -2.0 < bank.state[1] < 0.0
    for _ in range(200):
        bank.step([10.0, -10.0], 0.01)
    assert_allclose(bank.state, [3.0, -2.0], rtol=1e-8)  # exp(-20) left
