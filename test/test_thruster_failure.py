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

"""Tests of thruster failures: reallocation over the rest, controllability, injection."""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.control.builder import load_controller_config
from uuv_smc.core.control.builder import wrench_limits
from uuv_smc.core.control.laws import make_controller
from uuv_smc.core.errors import ThrusterFailureError
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.model.plant import Plant
from uuv_smc.core.model.plant import PlantError
from uuv_smc.core.model.thrusters import allocator_without
from uuv_smc.core.model.thrusters import check_controllable
from uuv_smc.core.model.thrusters import ThrusterAllocator
from uuv_smc.core.model.vehicle import Thruster
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import closed_loop as cl

HEAVY_VERTICAL = (4, 5, 6, 7)   # t5 .. t8 of config/bluerov2_heavy.yaml


@pytest.fixture(scope='module')
def heavy():
    return load_vehicle('bluerov2_heavy')


@pytest.mark.parametrize('vehicle_name', ['bluerov2_heavy', 'rexrov'])
def test_single_failure_reallocates_exactly_within_the_new_limits(vehicle_name):
    vehicle = load_vehicle(vehicle_name)
    intact = ThrusterAllocator(vehicle)
    rng = np.random.default_rng(5)
    for i in range(len(vehicle.thrusters)):
        alloc = allocator_without(vehicle, [i])
        lim = alloc.wrench_limits
        assert np.all(lim > 0.0) and np.all(lim <= intact.wrench_limits * (1 + 1e-12))
        for _ in range(20):
            direction = rng.normal(size=6)
            tau = direction / np.max(np.abs(direction) / lim) / 6.0   # well inside
            f = alloc.allocate(tau)
            assert f[i] == 0.0                                        # exactly, not ~0
            # the rest deliver the whole wrench (tolerance: pinv round-off)
            assert_allclose(intact.wrench(f), tau, atol=1e-9 * np.abs(tau).max())
            assert np.all(f <= alloc.f_max + 1e-12) and np.all(f >= alloc.f_min - 1e-12)
        big = alloc.allocate(rng.normal(size=6) * lim * 10.0)         # saturates
        assert big[i] == 0.0


def test_losing_a_vertical_halves_the_heave_limit(heavy):
    intact = ThrusterAllocator(heavy).wrench_limits
    for i in HEAVY_VERTICAL:
        lim = allocator_without(heavy, [i]).wrench_limits
        # three verticals left: each DOF the verticals serve (Z, K, M) loses half,
        # horizontal thrust is untouched up to the horizontals' share (tolerance 2 %)
        assert_allclose(lim[[2, 3, 4]], intact[[2, 3, 4]] / 2.0, rtol=1e-9)
        assert_allclose(lim[[1, 5]], intact[[1, 5]], rtol=1e-9)
        assert_allclose(lim[0], intact[0], rtol=0.02)


@pytest.mark.parametrize('disabled, lost', [
    ([4, 5], 'Z'), ([0, 1, 2, 3], 'X, Y'), ([0, 1], 'Y'), ([4, 5, 6, 7], 'Z, K, M')])
def test_uncontrollable_rest_is_refused_with_the_dofs_lost(heavy, disabled, lost):
    with pytest.raises(ThrusterFailureError, match='cannot produce a pure') as info:
        allocator_without(heavy, disabled)
    message = str(info.value)
    assert f'thrusters.disabled {disabled}' in message
    for dof in lost.split(', '):
        assert dof in message.split('pure ')[1].split(' wrench')[0].split(', ')
    assert 'rank' in message


@pytest.mark.parametrize('bad, reason', [([8], 'out of range'), ([-1], 'out of range'),
                                         ([1.5], 'not a thruster index'),
                                         ([True], 'not a thruster index')])
def test_invalid_indices_are_refused(heavy, bad, reason):
    with pytest.raises(ThrusterFailureError, match=reason):
        allocator_without(heavy, bad)


def test_one_way_thrusters_cannot_push_back():
    # a cube of six bidirectional thrusters controls every DOF; made one-way (reverse
    # thrust 0), the pseudo-inverse allocation cannot push any DOF both ways
    dirs = [(1, 0, 0), (1, 0, 0), (0, 1, 0), (0, 1, 0), (0, 0, 1), (0, 0, 1)]
    pos = [(0, 0.2, 0), (0, -0.2, 0), (0, 0, 0.2), (0, 0, -0.2), (0.2, 0, 0), (0, 0.2, 0)]
    both = [Thruster(position=p, direction=d, min_thrust=-10.0, max_thrust=10.0)
            for p, d in zip(pos, dirs)]
    assert check_controllable(both, []) == tuple(range(6))
    one_way = [Thruster(position=p, direction=d, min_thrust=0.0, max_thrust=10.0)
               for p, d in zip(pos, dirs)]
    with pytest.raises(ThrusterFailureError, match=r'cannot push [+-][XYZKMN] within'):
        check_controllable(one_way, [])


def test_plant_failure_injection_zeroes_the_thrust_and_can_be_repaired(heavy):
    plant = Plant(heavy)
    cmd = np.full(8, 10.0)
    plant.step(0.2, thrust=cmd)
    assert plant.thrust[4] > 9.0
    plant.set_failed_thrusters([4])
    assert plant.failed_thrusters == (4,)
    assert plant.thrust[4] == 0.0
    for _ in range(5):
        plant.step(0.02, thrust=cmd)
        assert plant.thrust[4] == 0.0 and plant.thrust_command[4] == 0.0
    assert plant.thrust[5] > 9.0
    plant.set_failed_thrusters([])
    plant.step(0.2, thrust=cmd)
    assert plant.thrust[4] > 9.0
    with pytest.raises(PlantError, match='out of range'):
        plant.set_failed_thrusters([9])
    with pytest.raises(PlantError, match='ideal_actuators'):
        Plant(heavy, ideal_actuators=True).set_failed_thrusters([0])


def _helix_with_failure(failed, reallocate, t_fail=20.0, duration=40.0, rate=50.0,
                        current=None, seed=0):
    """
    Track the analytic helix ([VB] plant, [WU] nominal); fail ``failed`` at ``t_fail``.

    The controller allocates its wrench to thrusters itself (the plant takes thrusts);
    with ``reallocate`` it learns of the failure at once (``thrusters.disabled``: the
    allocator over the rest and its wrench limits). ``current``: a
    :data:`uuv_smc.core.simulation.closed_loop.ROBUSTNESS_CURRENT`-like dict. Returns the position
    error RMS from 5 s to the failure, RMS after it and the largest error after it (m).
    """
    cfg = load_controller_config('smc_bluerov2_heavy')
    nominal = load_vehicle(cfg['vehicle_config'])
    ref = cl.AnalyticHelix()
    alloc = ThrusterAllocator(nominal)
    ctrl = make_controller('smc', nominal, cfg['smc'], alloc.wrench_limits)
    d0 = ref.sample(0.0)
    rt = quat_to_rotmat(d0.q).T
    plant = Plant(load_vehicle('bluerov2_heavy'),
                  x0=np.concatenate((d0.p, d0.q, rt @ d0.v, rt @ d0.w)),
                  current=None if current is None else cl._build_current(current, seed))
    dt = 1.0 / rate
    n = int(round(duration * rate))
    k_fail = int(round(t_fail * rate))
    err = np.zeros(n)
    for k in range(n):
        t = k * dt
        if k == k_fail:
            plant.set_failed_thrusters(failed)
            if reallocate:  # as smc_controller does on thrusters.disabled
                alloc, limits = wrench_limits(nominal, failed)
                ctrl.set_wrench_limits(limits)
        out = ctrl.update(t, plant.p, plant.q, plant.nu, ref.sample(t), dt)
        plant.step(dt, thrust=alloc.allocate(out.tau))
        err[k] = np.linalg.norm(plant.p - ref.sample(t + dt).p)
    before = err[int(5.0 * rate):k_fail]
    after = err[k_fail:]
    return np.sqrt(np.mean(before ** 2)), np.sqrt(np.mean(after ** 2)), after.max()


@pytest.mark.parametrize('failed', [4, 7])
def test_heavy_loses_a_vertical_thruster_mid_helix_and_keeps_tracking(failed):
    rms_before, rms_after, max_after = _helix_with_failure([failed], reallocate=True)
    _, rms_unaware, _ = _helix_with_failure([failed], reallocate=False)
    # Reallocated over the other seven, the error stays at the sub-millimetre level of
    # the intact vehicle (measured 0.19 mm before, 0.08-0.12 mm after, 0.6 mm at most);
    # an allocator unaware of the failure lets the vehicle sag and roll (3-6 mm RMS).
    assert rms_after < 1e-3 and max_after < 2e-3
    assert rms_after < 2.0 * rms_before
    assert rms_unaware > 10.0 * rms_after
