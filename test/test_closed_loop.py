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

"""Closed-loop tests of the controllers on the simulated plant (issue 3 list)."""

import math

import numpy as np
import pytest

from uuv_smc.core.control.builder import load_controller_config
from uuv_smc.core.control.gains import schema_prefix
from uuv_smc.core.control.laws import validate_gains
from uuv_smc.core.geometry.rotations import quat_angle
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import closed_loop as cl

CONFIG = load_controller_config('smc_bluerov2_heavy')


@pytest.fixture(scope='module')
def vb():
    return load_vehicle('bluerov2_heavy')


@pytest.fixture(scope='module')
def wu():
    return load_vehicle(CONFIG['vehicle_config'])


def _gains(ctype):
    return CONFIG[schema_prefix(ctype)]


def _offset_start(center):
    q0 = quat_from_axis_angle(np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0), math.radians(45.0))
    p0 = np.asarray(center) + np.full(3, 1.0 / math.sqrt(3.0))     # 1 m away
    return np.concatenate((p0, q0, np.zeros(6)))


class YawSweep:
    """Hold a position and turn at a constant yaw rate (through +-180 deg)."""

    def __init__(self, yaw0, rate):
        self.yaw0, self.rate = yaw0, rate

    def sample(self, t):
        yaw = self.yaw0 + self.rate * t
        return DesiredState(p=[0.0, 0.0, 2.0],
                            q=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)],
                            w=[0.0, 0.0, self.rate])


def _exact_run(vb, gains, rate):
    ref = cl.StationKeeping(p=(0.0, 0.0, 2.0))
    return cl.simulate(vb, vb, 'smc', gains, ref, 16.0, x0=_offset_start((0, 0, 2)),
                       ideal_actuators=True, control_rate=rate)


@pytest.mark.parametrize('variant', [{}, {'robust_term': 'saturation', 'rho': [0.5] * 6},
                                     {'robust_term': 'unit_vector', 'rho': [0.5] * 6}])
def test_exact_model_converges_from_offset(vb, variant):
    # Exact nominal model, ideal actuators, no disturbance, 50 Hz: from a 1 m / 45 deg
    # offset the pose error is below 1 mm and 0.1 deg within 15 s.
    out = _exact_run(vb, dict(_gains('smc'), **variant), 50.0)
    ep = np.linalg.norm(out['p_d'] - out['p'], axis=1)
    ea = np.degrees([quat_angle(a, b) for a, b in zip(out['q'], out['q_d'])])
    assert ep[0] == pytest.approx(1.0) and ea[0] == pytest.approx(45.0)
    late = out['t'] >= 15.0
    assert np.max(ep[late]) < 1e-3
    assert np.max(ea[late]) < 0.1


@pytest.mark.parametrize('variant', [{}, {'robust_term': 'saturation', 'rho': [0.5] * 6},
                                     {'robust_term': 'unit_vector', 'rho': [0.5] * 6}])
def test_sliding_variable_decreases_monotonically_after_reaching(vb, variant):
    # The continuous-time property, checked at 400 Hz (at 50 Hz the zero-order hold
    # perturbs it by up to ~1 % per step with the super-twisting gains). Reaching
    # phase: until every |s_i| stays inside its boundary layer. Unit-vector and
    # saturation terms: ||s|| decreases. Super-twisting: the layer's Lyapunov function
    # W = sum(s_i^2 / 2 + eps_i v_i^2 / (2 k2_i)) decreases (docs/theory.md, sec. 6),
    # with v recovered from the robust wrench: v = M^-1 tau_robust - (k1 |s|^1/2 + rho) s/eps.
    # the law's own reaching phase: the bounded approach (theory sec. 7) off
    gains = validate_gains('smc', dict(_gains('smc'), approach_fraction=0.0, **variant))
    out = _exact_run(vb, gains, 400.0)
    s = out['s']
    eps = np.array(gains['boundary_layer'])
    inside = np.all(np.abs(s) < eps, axis=1)
    start = np.flatnonzero(~inside).max() + 1
    assert out['t'][start] < 3.0
    if gains['robust_term'] == 'super_twisting':
        k1, k2 = np.array(gains['sta_k1']), np.array(gains['sta_k2'])
        v = np.linalg.solve(vb.M, out['tau_robust'].T).T - \
            (k1 * np.sqrt(np.abs(s)) + np.array(gains['rho'])) * s / eps
        lyap = np.sum(0.5 * s ** 2 + 0.5 * eps / k2 * v ** 2, axis=1)
    else:
        lyap = np.linalg.norm(s, axis=1)
    # monotone over four orders of magnitude; below that the zero-order hold sets an
    # O(dt) floor (the wrench is constant over a period while e keeps moving)
    above = lyap[start:] > 1e-4 * lyap[start]
    assert np.count_nonzero(above) > 100
    assert np.all(np.diff(lyap[start:])[above[:-1]] < 0.0)
    assert np.max(lyap[out['t'] >= 15.0]) < 1e-6 * lyap[start]


def test_sliding_condition_outside_the_boundary_layer(vb):
    # Exact model plus a bounded disturbance (a 0.2 m/s current the controller does not
    # know): outside the boundary layer d/dt (1/2 ||s_b||^2) <= -eta ||s_b|| per 3-block b,
    # with eta = rho - sup ||eta_unc_b||, eta_unc computed from the plant model.
    rho = np.array([4.0, 4.0, 4.0, 8.0, 8.0, 8.0])
    eps = 0.05
    gains = dict(_gains('smc'), surface='plain', robust_term='unit_vector', k=[0.0] * 6,
                 approach_fraction=0.0,
                 rho=rho.tolist(), boundary_layer=[eps] * 6, adaptive=False,
                 rho_mode='direct')
    vc = np.array([0.1, -0.05, 0.02])
    rate = 400.0
    out = cl.simulate(vb, vb, 'smc', gains, cl.StationKeeping(p=(0.0, 0.0, 2.0)), 3.0,
                      control_rate=rate, current={'mean': vc}, x0=_offset_start((0, 0, 2)),
                      ideal_actuators=True)
    model = VehicleModel(vb)
    eta = []
    for q, nu in zip(out['q'], out['nu']):
        nu_r = nu - np.concatenate((quat_to_rotmat(q).T @ vc, np.zeros(3)))
        eta.append(np.linalg.solve(vb.M, model.forces(q, nu, nu) - model.forces(q, nu, nu_r)))
    eta = np.array(eta)
    dt = 1.0 / rate
    checked = 0
    for blk in (slice(0, 3), slice(3, 6)):
        s = out['s'][:, blk]
        sn = np.linalg.norm(s, axis=1)
        eta_slide = rho[blk][0] - np.max(np.linalg.norm(eta[:, blk], axis=1))
        assert eta_slide > 0.3 * rho[blk][0]
        v_dot = (0.5 * sn[2:] ** 2 - 0.5 * sn[:-2] ** 2) / (2 * dt)
        outside = (sn[1:-1] > 2 * eps) & ~out['saturated'][1:-1] & \
            ~out['saturated'][2:] & ~out['saturated'][:-2]
        assert np.count_nonzero(outside) > 20
        # 2 % slack for the zero-order hold and the finite difference
        assert np.all(v_dot[outside] <= -0.98 * eta_slide * sn[1:-1][outside])
        checked += np.count_nonzero(outside)
    assert checked > 100


def _reference(name):
    if name == 'helix':
        return cl.AnalyticHelix()
    if name == 'planned_helix':     # the project's planner, starting from rest
        from uuv_smc.core.trajectory import plan_trajectory
        return plan_trajectory('helix', {'radius': 2.0, 'speed': 0.3, 'pitch': 1.0},
                               DesiredState.hold([0.0, 0.0, 2.0], [1.0, 0.0, 0.0, 0.0]))
    return cl.StationKeeping()


@pytest.mark.parametrize('reference', ['helix', 'station', 'planned_helix'])
def test_robustness_default_smc_beats_the_baselines(vb, wu, reference):
    # WU nominal on the VB plant, 0.3 m/s current, odometry noise, same seed, the
    # shipped gains of config/smc_bluerov2_heavy.yaml.
    ref = _reference(reference)
    res = {}
    for ctype in ('smc', 'inverse_dynamics', 'pid'):
        out = cl.simulate(vb, wu, ctype, _gains(ctype), ref, 40.0,
                          current=cl.ROBUSTNESS_CURRENT, noise=cl.ROBUSTNESS_NOISE, seed=3)
        res[ctype] = cl.metrics(out, settle_time=10.0)
        assert res[ctype]['attitude_max_deg'] < 10.0   # no capsizing (WU r_g trap)
    smc = res['smc']['position_rmse_m']
    assert CONFIG['controller_type'] == 'smc'
    assert smc < 0.8 * res['inverse_dynamics']['position_rmse_m']
    assert smc < 0.8 * res['pid']['position_rmse_m']
    if reference == 'station':
        # integral action: no steady offset despite the current and the wrong model
        assert np.linalg.norm(res['smc']['mean_position_error_m']) < 0.005


def test_yaw_tracking_through_180_deg_without_flip_or_jump(vb):
    ref = YawSweep(math.radians(150.0), math.radians(6.0))     # 150 -> 270 deg in 20 s
    out = cl.simulate(vb, vb, 'smc', _gains('smc'), ref, 20.0, ideal_actuators=True)
    ea = np.degrees([quat_angle(a, b) for a, b in zip(out['q'], out['q_d'])])
    assert np.max(ea) < 0.5
    # actual heading, unwrapped, goes smoothly the short way through 180 deg
    yaw = np.unwrap([math.atan2(2 * (q[0] * q[3] + q[1] * q[2]),
                                1 - 2 * (q[2] ** 2 + q[3] ** 2)) for q in out['q']])
    assert abs(yaw[-1] - math.radians(150.0 + 6.0 * 19.98)) < math.radians(0.5)
    assert np.all(np.diff(yaw) > 0.0)
    jumps = np.linalg.norm(np.diff(out['tau'], axis=0), axis=1)
    assert np.max(jumps[10:]) < 0.5     # N / step: no jump when q crosses a hemisphere


def test_closed_loop_accepts_any_reference_and_is_deterministic(vb, wu):
    class Line:

        def sample(self, t):
            return DesiredState(p=[0.1 * t, 0.0, 1.0], v=[0.1, 0.0, 0.0])

    runs = [cl.simulate(vb, wu, 'smc', _gains('smc'), Line(), 2.0,
                        current=cl.ROBUSTNESS_CURRENT, noise=cl.ROBUSTNESS_NOISE, seed=7)
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0]['tau'], runs[1]['tau'])
    assert runs[0]['tau'].shape == (100, 6) and np.all(np.isfinite(runs[0]['tau']))
    other = cl.simulate(vb, wu, 'smc', _gains('smc'), Line(), 2.0,
                        current=cl.ROBUSTNESS_CURRENT, noise=cl.ROBUSTNESS_NOISE, seed=8)
    assert not np.array_equal(other['tau'], runs[0]['tau'])


def test_chattering_index_definition():
    tau = np.zeros((5, 6))
    tau[1, 0] = 3.0
    tau[2, 0] = 3.0
    tau[2, 5] = 4.0
    # steps: |3|, |(0..4)| = 4, |(-3, .., -4)| = 5, 0  -> mean 3
    assert cl.chattering_index(tau) == pytest.approx(3.0)


def test_same_code_flies_the_rexrov():
    # A 1.9 t vehicle with its own params file and a deliberately wrong nominal model.
    cfg = load_controller_config('smc_rexrov')
    plant = load_vehicle('rexrov')
    nominal = plant.replace(added_mass=0.8 * np.diag(np.diag(plant.added_mass)),
                            linear_damping=0.6 * plant.linear_damping,
                            quadratic_damping=0.6 * plant.quadratic_damping)
    out = cl.simulate(plant, nominal, 'smc', cfg['smc'], cl.AnalyticHelix(radius=4.0, period=80.0),
                      40.0, current=cl.ROBUSTNESS_CURRENT, noise=cl.ROBUSTNESS_NOISE)
    m = cl.metrics(out, settle_time=10.0)
    assert m['position_rmse_m'] < 0.02
    assert m['attitude_max_deg'] < 2.0
    assert m['saturation_fraction'] == 0.0


@pytest.mark.parametrize('ctype', ['smc', 'inverse_dynamics', 'pid'])
def test_wu_nominal_capsizing_trap(vb, wu, ctype):
    # The WU nominal cancels ~2.26 N m/rad of righting moment, the VB vehicle has
    # ~1.32: with weak rotational gains the inverse dynamics capsizes the vehicle from
    # a 20 deg roll; the shipped gains recover it.
    q0 = quat_from_axis_angle([1.0, 0.0, 0.0], math.radians(20.0))
    x0 = np.concatenate(([0.0, 0.0, 2.0], q0, np.zeros(6)))
    ref = cl.StationKeeping()
    shipped = cl.simulate(vb, wu, ctype, _gains(ctype), ref, 20.0, x0=x0)
    ea = np.degrees([quat_angle(a, b) for a, b in zip(shipped['q'], shipped['q_d'])])
    assert np.max(ea[shipped['t'] >= 10.0]) < 1.0
    if ctype != 'pid':
        weak = dict(_gains(ctype), **{'lambda': [1.0, 1.0, 1.0, 0.3, 0.3, 0.3],
                                      'k': [2.0, 2.0, 2.0, 0.1, 0.1, 0.1],
                                      'sta_k1': [0.7, 0.7, 0.7, 0.0, 0.0, 0.0],
                                      'sta_k2': [3.92, 3.92, 3.92, 0.0, 0.0, 0.0]})
        bad = cl.simulate(vb, wu, ctype, weak, ref, 20.0, x0=x0)
        eb = np.degrees([quat_angle(a, b) for a, b in zip(bad['q'], bad['q_d'])])
        assert np.max(eb) > 60.0
        # control experiment: the same weak gains with the right (VB) nominal model
        # do not capsize, so it is the model's r_g that does
        fine = cl.simulate(vb, vb, ctype, weak, ref, 20.0, x0=x0)
        ef = np.degrees([quat_angle(a, b) for a, b in zip(fine['q'], fine['q_d'])])
        assert np.max(ef) < 25.0
