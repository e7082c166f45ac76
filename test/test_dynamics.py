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

"""Physics tests of the 6-DOF model, the RK4 plant, the ocean current and the sensors."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations import (
    quat_angle, quat_from_euler, quat_normalize, quat_to_euler, quat_to_rotmat)
from uuv_smc.core.model.current import OceanCurrent
from uuv_smc.core.model.dynamics import coriolis_matrix
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.plant import DEFAULT_SUBSTEP, Plant, PlantError
from uuv_smc.core.model.sensors import OdometryNoise
from uuv_smc.core.model.vehicle_file import load_vehicle

VEHICLES = ('bluerov2_heavy', 'bluerov2_heavy_wu', 'rexrov')


@pytest.fixture(scope='module', params=VEHICLES)
def vehicle(request):
    return load_vehicle(request.param)


@pytest.fixture(scope='module')
def bluerov():
    return load_vehicle('bluerov2_heavy')


def _neutral(v):
    """Return a neutrally buoyant variant with no restoring moment (B = W, r_b = r_g)."""
    return v.replace(volume=v.mass / v.rho, r_b=v.r_g)


def _random_state(rng, speed=1.0):
    q = quat_normalize(rng.normal(size=4))
    return np.r_[rng.normal(size=3), q, speed * rng.normal(size=6)]


def test_coriolis_is_skew_symmetric(vehicle):
    rng = np.random.default_rng(1)
    model = VehicleModel(vehicle)
    for _ in range(20):
        nu = rng.normal(size=6) * 2.0
        for C in (model.C_RB(nu), model.C_A(nu)):
            assert_allclose(C, -C.T, atol=0)
            assert abs(nu @ C @ nu) <= 1e-12 * np.linalg.norm(nu) ** 2 * np.abs(C).max()


def test_coriolis_matches_rigid_body_formula():
    # Fossen eq. 3.57 for r_g = 0: C_RB nu = [m w x v; w x (I w)].
    v = load_vehicle('bluerov2_heavy')
    rng = np.random.default_rng(2)
    nu = rng.normal(size=6)
    vel, w = nu[:3], nu[3:]
    expected = np.r_[v.mass * np.cross(w, vel), np.cross(w, v.inertia @ w)]
    assert_allclose(coriolis_matrix(v.M_RB, nu) @ nu, expected, atol=1e-12)


def test_restoring_forces_independent_formula(bluerov):
    # g(eta) in Euler form (Fossen eq. 4.15) for r_g = 0, r_b = (0, 0, z_b).
    model = VehicleModel(bluerov)
    W, B, zb = bluerov.weight, bluerov.buoyancy, bluerov.r_b[2]
    for phi, theta, psi in [(0.3, -0.2, 1.0), (-1.0, 0.7, -2.0), (0.0, 0.0, 0.5)]:
        q = quat_from_euler(phi, theta, psi)
        expected = np.array([
            (W - B) * math.sin(theta),
            -(W - B) * math.cos(theta) * math.sin(phi),
            -(W - B) * math.cos(theta) * math.cos(phi),
            -zb * B * math.cos(theta) * math.sin(phi),
            -zb * B * math.sin(theta),
            0.0])
        assert_allclose(model.g(q), expected, atol=1e-12)


@pytest.mark.parametrize('current', [None, (0.3, -0.2, 0.1)])
def test_generated_derivative_matches_reference(vehicle, current):
    rng = np.random.default_rng(3)
    model = VehicleModel(vehicle)
    plant = Plant(vehicle, ideal_actuators=True, current=current)
    for _ in range(10):
        x = _random_state(rng)
        tau = rng.normal(size=6) * 20.0
        plant.reset(x)
        ref = model.state_derivative(x, tau, None if current is None else np.array(current))
        assert_allclose(plant.derivative(tau), ref, rtol=1e-12, atol=1e-10)


def test_generated_derivative_with_thrusters(vehicle):
    rng = np.random.default_rng(4)
    model = VehicleModel(vehicle)
    plant = Plant(vehicle, ideal_actuators=False, current=(0.1, 0.2, 0.0))
    n = len(vehicle.thrusters)
    tc = np.array([t.time_constant for t in vehicle.thrusters])
    f = rng.uniform(-10, 10, size=n)
    cmd = rng.uniform(-10, 10, size=n)
    x = _random_state(rng)
    plant._x = x.tolist() + f.tolist()  # white-box: set the thrust states
    tau = vehicle.allocation_matrix @ f
    ref = np.r_[model.state_derivative(x, tau, np.array([0.1, 0.2, 0.0])), (cmd - f) / tc]
    assert_allclose(plant.derivative(cmd), ref, rtol=1e-12, atol=1e-10)


def test_kinetic_energy_never_increases_without_input(vehicle):
    v = _neutral(vehicle)
    rng = np.random.default_rng(5)
    model = VehicleModel(v)
    plant = Plant(v, ideal_actuators=True, x0=_random_state(rng, speed=1.0))
    energy = [model.kinetic_energy(plant.nu)]
    for _ in range(500):
        plant.step(0.02)
        energy.append(model.kinetic_energy(plant.nu))
    energy = np.array(energy)
    assert np.all(np.diff(energy) <= 1e-12 * energy[0])
    assert energy[-1] < 0.5 * energy[0]  # damping really dissipates


def test_kinetic_energy_conserved_without_damping(bluerov):
    # Without damping and restoring forces the energy is exactly conserved by the
    # model; RK4 must keep it to its truncation error.
    v = _neutral(bluerov).replace(linear_damping=np.zeros(6), quadratic_damping=np.zeros(6))
    model = VehicleModel(v)
    x0 = np.r_[0, 0, 0, 1, 0, 0, 0, 0.5, -0.2, 0.1, 0.4, -0.3, 0.6]
    plant = Plant(v, ideal_actuators=True, x0=x0)
    e0 = model.kinetic_energy(plant.nu)
    for _ in range(250):
        plant.step(0.02)
    assert_allclose(model.kinetic_energy(plant.nu), e0, rtol=1e-7)


def test_statically_stable_vehicle_rights_itself(bluerov):
    assert bluerov.r_b[2] < bluerov.r_g[2]  # CB above CG in FRD
    x0 = np.r_[0, 0, 0, quat_from_euler(math.radians(30.0), 0, 0), np.zeros(6)]
    plant = Plant(bluerov, ideal_actuators=True, x0=x0)
    rolls = []
    for _ in range(3000):  # 60 s
        plant.step(0.02)
        rolls.append(math.degrees(quat_to_euler(plant.q)[0]))
    last = np.abs(np.array(rolls[-500:]))
    assert last.max() < 3.0
    # and the opposite (CB below CG) capsizes: the test can fail
    unstable = Plant(bluerov.replace(r_b=-bluerov.r_b), ideal_actuators=True, x0=x0)
    for _ in range(1000):
        unstable.step(0.02)
    assert abs(math.degrees(quat_to_euler(unstable.q)[0])) > 90.0


@pytest.mark.parametrize('force,ideal', [(30.0, True), (-20.0, True), (80.0, True),
                                         (10.0, False), (-8.0, False)])
def test_steady_surge_speed(bluerov, force, ideal):
    # Neutrally buoyant, CB above CG. Through the thrusters round-off excites pitch, and
    # the Munk moment (M_33 - M_11) u w of the [VB] model overcomes the 1.3 N m/rad
    # restoring moment above u ~ 0.33 m/s (a real property of the passive vehicle),
    # so the thruster cases stay below that speed.
    v = bluerov.replace(volume=bluerov.mass / bluerov.rho)
    dl, dq = v.linear_damping[0, 0], v.quadratic_damping[0]
    # root of |X| = d_l u + d_q u^2 with the sign of X
    u_expected = math.copysign((-dl + math.sqrt(dl * dl + 4 * dq * abs(force))) / (2 * dq),
                               force)
    plant = Plant(v, ideal_actuators=ideal)
    for _ in range(1500):  # 30 s
        plant.step(0.02, tau=[force, 0, 0, 0, 0, 0])
    if not ideal:  # the allocator must deliver the wrench exactly inside the limits
        assert_allclose(plant.wrench, [force, 0, 0, 0, 0, 0], atol=1e-9)
    assert_allclose(plant.nu[0], u_expected, rtol=0.01)
    assert_allclose(plant.nu[1:], 0.0, atol=1e-9)


def _rk4_error(v, substep, reference):
    plant = Plant(v, substep=substep, ideal_actuators=False,
                  x0=np.r_[0, 0, 0, quat_from_euler(0.2, -0.1, 0.3), 0.3, -0.2, 0.1,
                           0.2, -0.3, 0.4])
    plant.step(2.0, thrust=[20, -15, 10, 5, -10, 8, 12, -6])
    return np.r_[plant.p - reference.p, plant.q - reference.q, plant.nu - reference.nu]


def test_rk4_fourth_order_convergence(bluerov):
    # Smooth model (quadratic damping |u|u is not C^2 at u = 0): error ratio ~16 per
    # halving of the step.
    v = bluerov.replace(quadratic_damping=np.zeros(6))
    ref = Plant(v, substep=0.0005, ideal_actuators=False,
                x0=np.r_[0, 0, 0, quat_from_euler(0.2, -0.1, 0.3), 0.3, -0.2, 0.1,
                         0.2, -0.3, 0.4])
    ref.step(2.0, thrust=[20, -15, 10, 5, -10, 8, 12, -6])
    errors = [np.linalg.norm(_rk4_error(v, h, ref)) for h in (0.04, 0.02, 0.01)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for r in ratios:
        assert 12.0 < r < 20.0, (errors, ratios)


def test_quaternion_norm_stays_one(vehicle):
    rng = np.random.default_rng(6)
    plant = Plant(vehicle, ideal_actuators=False, x0=_random_state(rng, 0.5),
                  current=OceanCurrent(mean=(0.3, 0, 0), sigma=0.1, time_constant=5, seed=1))
    for k in range(500):
        plant.step(0.02, tau=rng.normal(size=6) * 50.0)
        assert abs(np.linalg.norm(plant.q) - 1.0) < 1e-14


def test_current_carries_the_vehicle(bluerov):
    # A neutrally buoyant vehicle at rest in a steady current ends up moving with it.
    v = _neutral(bluerov)
    vc = np.array([0.3, -0.2, 0.05])
    x0 = np.r_[0, 0, 0, quat_from_euler(0.0, 0.0, 0.7), np.zeros(6)]
    plant = Plant(v, ideal_actuators=True, current=vc, x0=x0)
    for _ in range(3000):
        plant.step(0.02)
    v_world = quat_to_rotmat(plant.q) @ plant.nu[:3]
    assert_allclose(v_world, vc, atol=2e-3)


def test_moving_with_the_water_feels_no_force(bluerov):
    # nu_r = 0: no damping, no added-mass force; the state must stay uniform motion.
    v = _neutral(bluerov)
    vc = np.array([0.4, 0.1, 0.0])
    q0 = quat_from_euler(0.0, 0.0, 1.1)
    nu0 = np.r_[quat_to_rotmat(q0).T @ vc, np.zeros(3)]
    plant = Plant(v, ideal_actuators=True, current=vc, x0=np.r_[0, 0, 0, q0, nu0])
    for _ in range(100):
        plant.step(0.02)
    assert_allclose(plant.nu, nu0, atol=1e-12)
    assert_allclose(plant.p, 2.0 * vc, atol=1e-12)


def test_thruster_lag_and_saturation(bluerov):
    plant = Plant(bluerov, ideal_actuators=False)
    tc = bluerov.thrusters[0].time_constant
    big = [100.0] * 8  # above the 44.4 N limit
    plant.step(tc, thrust=[10.0] + [0.0] * 7)
    assert_allclose(plant.thrust[0], 10.0 * (1.0 - math.exp(-1.0)), rtol=1e-5)
    for _ in range(50):
        plant.step(0.02, thrust=big)
    assert_allclose(plant.thrust, [t.max_thrust for t in bluerov.thrusters], rtol=1e-6)
    assert np.all(plant.thrust <= [t.max_thrust for t in bluerov.thrusters])
    assert_allclose(plant.wrench, bluerov.allocation_matrix @ plant.thrust, atol=1e-12)


def test_saturated_wrench_keeps_direction(bluerov):
    plant = Plant(bluerov, ideal_actuators=False)
    tau = np.array([300.0, 100.0, -50.0, 0.0, 0.0, 10.0])
    for _ in range(50):
        plant.step(0.02, tau=tau)
    w = plant.wrench
    assert np.linalg.norm(w) < np.linalg.norm(tau)
    assert_allclose(w / np.linalg.norm(w), tau / np.linalg.norm(tau), atol=1e-6)


def test_ideal_actuators_apply_the_wrench_exactly(bluerov):
    plant = Plant(bluerov, ideal_actuators=True)
    tau = [1000.0, 0, 0, 0, 0, 0]  # far beyond the thrusters
    plant.step(0.02, tau=tau)
    assert_allclose(plant.wrench, tau, atol=0)


def test_step_splits_into_substeps(bluerov):
    a = Plant(bluerov, substep=0.005)
    b = Plant(bluerov, substep=0.005)
    a.step(0.02, tau=[10, 0, 5, 0, 0, 1])
    for _ in range(4):
        b.step(0.005, tau=[10, 0, 5, 0, 0, 1])
    assert_allclose(a.x, b.x, atol=1e-15)
    assert_allclose(a.t, 0.02) and DEFAULT_SUBSTEP > 0


def test_reproducible_with_seeded_current(bluerov):
    def run():
        cur = OceanCurrent(mean=(0.2, 0, 0), sigma=(0.05, 0.05, 0.01), time_constant=3.0,
                           seed=42)
        plant = Plant(bluerov, current=cur)
        for _ in range(100):
            plant.step(0.02, tau=[5, 1, 0, 0, 0, 0.2])
        return plant.x
    assert np.array_equal(run(), run())


@pytest.mark.parametrize('kwargs,match', [
    ({'substep': 0.0}, 'substep'),
    ({'substep': float('nan')}, 'substep'),
    ({'x0': np.zeros(12)}, 'x0'),
    ({'x0': np.zeros(13)}, 'x0'),
    ({'current': (1.0, 2.0)}, 'current'),
])
def test_plant_rejects_bad_arguments(bluerov, kwargs, match):
    with pytest.raises(UuvSmcError, match=match):
        Plant(bluerov, **kwargs)


def test_plant_step_rejects_bad_input(bluerov):
    plant = Plant(bluerov)
    with pytest.raises(PlantError, match='not both'):
        plant.step(0.02, tau=np.zeros(6), thrust=np.zeros(8))
    with pytest.raises(PlantError, match='thrust'):
        plant.step(0.02, thrust=np.zeros(7))
    with pytest.raises(PlantError, match='dt'):
        plant.step(0.0)
    x = plant.x
    with pytest.raises(PlantError, match='tau'):
        plant.step(0.02, tau=[1, 2, 3, 4, 5, float('nan')])
    with pytest.raises(PlantError, match='tau'):
        plant.step(0.02, tau=[1, 2, 3])
    with pytest.raises(PlantError, match='thrust'):
        Plant(bluerov, ideal_actuators=True).step(0.02, thrust=[0.0] * 7 + [float('inf')])
    assert np.array_equal(plant.x, x)
    with pytest.raises(PlantError, match='thrust'):
        Plant(bluerov.replace(thrusters=()), ideal_actuators=True).step(0.02, thrust=[1.0])


# Ocean current --------------------------------------------------------------------------

def test_current_statistics_and_determinism():
    cur = OceanCurrent(mean=(0.5, -0.1, 0.0), sigma=(0.2, 0.1, 0.0), time_constant=2.0,
                       seed=7)
    samples = np.array([cur.step(0.5).copy() for _ in range(40000)])
    assert_allclose(samples.mean(axis=0), [0.5, -0.1, 0.0], atol=0.02)
    assert_allclose(samples.std(axis=0), [0.2, 0.1, 0.0], rtol=0.08, atol=1e-12)
    # lag-one autocorrelation equals exp(-dt / T_c) for the exact discretisation
    b = samples[:, 0] - samples[:, 0].mean()
    rho = (b[1:] @ b[:-1]) / (b @ b)
    assert_allclose(rho, math.exp(-0.25), atol=0.02)
    again = OceanCurrent(mean=(0.5, -0.1, 0.0), sigma=(0.2, 0.1, 0.0), time_constant=2.0,
                         seed=7)
    assert np.array_equal(np.array([again.step(0.5).copy() for _ in range(100)]),
                          samples[:100])


@pytest.mark.parametrize('kwargs,match', [
    ({'mean': (1, 2)}, 'mean'), ({'sigma': (-1, 0, 0)}, 'sigma'),
    ({'time_constant': 0.0}, 'time_constant'), ({'mean': (np.nan, 0, 0)}, 'mean')])
def test_current_rejects_bad_arguments(kwargs, match):
    with pytest.raises(UuvSmcError, match=match):
        OceanCurrent(**kwargs)


# Odometry noise -------------------------------------------------------------------------

def test_odometry_noise_statistics():
    noise = OdometryNoise(0.01, 0.002, 0.03, 0.004, seed=3)
    q0 = quat_from_euler(0.3, 0.2, -1.0)
    p0, nu0 = np.array([1.0, 2.0, 3.0]), np.arange(6.0)
    draws = [noise.apply(p0, q0, nu0) for _ in range(4000)]
    dp = np.array([d[0] - p0 for d in draws])
    dnu = np.array([d[2] - nu0 for d in draws])
    angles = np.array([quat_angle(q0, d[1]) for d in draws])
    assert_allclose(dp.std(axis=0), 0.01, rtol=0.06)
    assert_allclose(dnu[:, :3].std(axis=0), 0.03, rtol=0.06)
    assert_allclose(dnu[:, 3:].std(axis=0), 0.004, rtol=0.06)
    # |delta| of an isotropic 3-D Gaussian: rms = sigma sqrt(3)
    assert_allclose(np.sqrt(np.mean(angles ** 2)), 0.002 * math.sqrt(3), rtol=0.06)
    for d in draws[:20]:
        assert_allclose(np.linalg.norm(d[1]), 1.0, atol=1e-12)


def test_odometry_noise_zero_and_reproducible():
    q0 = quat_from_euler(0.1, 0.0, 0.0)
    p, q, nu = OdometryNoise(seed=1).apply([1, 2, 3], q0, np.ones(6))
    assert_allclose(p, [1, 2, 3], atol=0)
    assert_allclose(q, q0, atol=0)
    a = OdometryNoise(0.1, 0.1, 0.1, 0.1, seed=5).apply([0, 0, 0], q0, np.zeros(6))
    b = OdometryNoise(0.1, 0.1, 0.1, 0.1, seed=5).apply([0, 0, 0], q0, np.zeros(6))
    for x, y in zip(a, b):
        assert np.array_equal(x, y)
    with pytest.raises(UuvSmcError, match='sigma_position'):
        OdometryNoise(-0.1)
