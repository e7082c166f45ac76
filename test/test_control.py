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

"""Tests of the control laws, the gain schema and its validation."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.control.gains import schema_prefix
from uuv_smc.core.control.laws import ControllerConfigError
from uuv_smc.core.control.laws import default_gains
from uuv_smc.core.control.laws import GAIN_SCHEMAS
from uuv_smc.core.control.laws import make_controller
from uuv_smc.core.control.laws import validate_gains
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.model.vehicle_file import load_vehicle

TYPES = ('smc', 'inverse_dynamics', 'pid')
RHO = [0.3, 0.3, 0.3, 1.0, 1.0, 1.0]
SMC_VARIANTS = [
    {'robust_term': 'unit_vector', 'rho': RHO}, {'robust_term': 'saturation', 'rho': RHO},
    {'robust_term': 'super_twisting'},
    {'robust_term': 'unit_vector', 'adaptive': True, 'rho': RHO},
    {'surface': 'plain', 'robust_term': 'unit_vector', 'rho': RHO}, {'rho_mode': 'bounds'},
]


@pytest.fixture(scope='module')
def vb():
    return load_vehicle('bluerov2_heavy')


@pytest.fixture(scope='module')
def wu():
    return load_vehicle('bluerov2_heavy_wu')


@pytest.fixture(scope='module')
def rexrov():
    return load_vehicle('rexrov')


def _state(seed=0):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=3)
    q = quat_from_euler(*rng.uniform(-0.5, 0.5, size=2), rng.uniform(-3, 3))
    nu = rng.normal(scale=0.3, size=6)
    desired = DesiredState(p=p + rng.normal(scale=0.5, size=3),
                           q=quat_from_euler(0.1, -0.2, 1.0), v=rng.normal(size=3) * 0.2,
                           w=rng.normal(size=3) * 0.1, a=rng.normal(size=3) * 0.1,
                           alpha=rng.normal(size=3) * 0.1)
    return p, q, nu, desired


# --- gain schema ----------------------------------------------------------------------

@pytest.mark.parametrize('schema', sorted(GAIN_SCHEMAS))
def test_schema_defaults_are_valid(schema):
    for name, spec in GAIN_SCHEMAS[schema].items():
        assert spec.name == name
        assert spec.kind in ('float', 'float6', 'bool', 'str')
        assert spec.description
        if spec.kind == 'float6':
            assert len(spec.default) == 6
            assert min(spec.default) >= spec.min and max(spec.default) <= spec.max
        elif spec.kind == 'float':
            assert spec.min <= spec.default <= spec.max
        elif spec.kind == 'str':
            assert spec.default in spec.choices
    assert validate_gains(schema, {}) == default_gains(schema)   # 'smc' and 'pid' are types


@pytest.mark.parametrize('ctype,gains,field', [
    ('smc', {'k': [-1.0, 1, 1, 1, 1, 1]}, 'smc.k'),
    ('smc', {'boundary_layer': [0.0] * 6}, 'smc.boundary_layer'),
    ('smc', {'lambda': [1.0] * 5}, 'smc.lambda'),
    ('smc', {'rho': [float('nan')] * 6}, 'smc.rho'),
    ('smc', {'robust_term': 'bang_bang'}, 'smc.robust_term'),
    ('smc', {'adaptive': 'yes'}, 'smc.adaptive'),
    ('smc', {'adapt_max': 0.5}, 'smc.adapt_max'),
    ('smc', {'no_such_gain': 1.0}, 'smc.no_such_gain'),
    ('inverse_dynamics', {'lambda': -1.0}, 'smc.lambda'),
    ('pid', {'kp': [1, 2, 3, 4, 5, -6]}, 'pid.kp'),
    ('pid', {'kd': 'fast'}, 'pid.kd'),
    ('pid', {'restoring_feedforward': 1.0}, 'pid.restoring_feedforward'),
])
def test_invalid_gains_are_refused_naming_the_gain(vb, ctype, gains, field):
    with pytest.raises(ControllerConfigError, match=field.replace('.', r'\.')):
        validate_gains(ctype, gains)
    with pytest.raises(ControllerConfigError, match=field.replace('.', r'\.')):
        make_controller(ctype, vb, gains)


def test_unknown_controller_type_is_refused(vb):
    with pytest.raises(ControllerConfigError, match='controller_type'):
        make_controller('lqr', vb, {})


def test_set_gains_is_atomic(vb):
    ctrl = make_controller('smc', vb, {})
    before = ctrl.gains
    with pytest.raises(ControllerConfigError, match='smc.boundary_layer'):
        ctrl.set_gains({'k': [9.0] * 6, 'boundary_layer': [0.1, 0.1, 0.1, 0.0, 0.1, 0.1]})
    assert ctrl.gains == before
    ctrl.set_gains({'k': [9.0] * 6})
    assert ctrl.gains['k'] == [9.0] * 6
    assert ctrl.gains['lambda'] == before['lambda']


def test_scalar_broadcast_to_six(vb):
    ctrl = make_controller('pid', vb, {'kp': 5.0})
    assert ctrl.gains['kp'] == [5.0] * 6


def test_wrench_limits_are_validated(vb):
    with pytest.raises(ControllerConfigError, match='wrench_limits'):
        make_controller('smc', vb, {}, wrench_limits=[1.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    with pytest.raises(ControllerConfigError, match='wrench_limits'):
        make_controller('smc', vb, {}, wrench_limits=[1.0, 1.0])


# --- the law --------------------------------------------------------------------------

def test_hot_path_terms_match_the_readable_model(vb, wu, rexrov):
    # The controller's vector forms of C, D and g equal the readable matrices of the one
    # model (and g the rotation-matrix form of eq. 4.6), to round-off.
    from uuv_smc.core.geometry.rotations import quat_to_rotmat
    from uuv_smc.core.model.dynamics import VehicleModel
    for params in (vb, wu, rexrov):
        model = VehicleModel(params)
        for seed in range(5):
            _, q, nu, _ = _state(seed)
            assert_allclose(model.coriolis_forces(nu), model.C(nu) @ nu,
                            rtol=1e-12, atol=1e-10)
            assert_allclose(model.damping_forces(nu), model.D(nu) @ nu,
                            rtol=1e-12, atol=1e-10)
            R = quat_to_rotmat(q)
            f_g = R.T @ np.array([0.0, 0.0, params.weight])
            f_b = -R.T @ np.array([0.0, 0.0, params.buoyancy])
            g = -np.concatenate([f_g + f_b, np.cross(params.r_g, f_g) +
                                 np.cross(params.r_b, f_b)])
            assert_allclose(model.g(q), g, rtol=1e-12, atol=1e-10)
            assert_allclose(model.g(3.0 * q), g, rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize('variant', SMC_VARIANTS)
def test_inverse_dynamics_decouples_with_the_exact_model(vb, variant):
    # With the exact model the commanded acceleration is M^-1 (tau - n(nu, q)) and
    # equals the outer loop a = nu_d_dot + 2 Lambda e_dot + Lambda^2 e + K s + delta_a:
    # check a - delta_a against the definition computed here from the errors.
    from uuv_smc.core.control.tracking import tracking_errors
    ctrl = make_controller('smc', vb, variant)
    from uuv_smc.core.model.dynamics import VehicleModel
    nom = VehicleModel(vb)
    p, q, nu, d = _state(3)
    out = ctrl.update(0.0, p, q, nu, d, 0.02)
    te = tracking_errors(p, q, nu, d)
    g = ctrl.gains
    lam, k = np.array(g['lambda']), np.array(g['k'])
    if g['surface'] == 'integral':
        s = te.nu_tilde + 2 * lam * te.e
        a_eq = te.nu_d_dot + 2 * lam * te.e_dot + lam ** 2 * te.e + k * s
    else:
        s = te.nu_tilde + lam * te.e
        a_eq = te.nu_d_dot + lam * te.e_dot + k * s
    assert_allclose(out.s, s, atol=1e-12)
    n = nom.forces(q, nu)
    assert_allclose(np.linalg.solve(vb.M, out.tau_eq - n), a_eq, atol=1e-9)
    assert_allclose(out.tau, out.tau_eq + out.tau_robust, atol=1e-9)
    # the robust term points along s in each 3-block (sliding condition s' delta_a >= 0)
    delta_a = np.linalg.solve(vb.M, out.tau_robust)
    assert s[:3] @ delta_a[:3] > 0.0 and s[3:] @ delta_a[3:] > 0.0


def test_unit_vector_term_outside_and_inside_the_boundary_layer(vb):
    ctrl = make_controller('smc', vb, {'robust_term': 'unit_vector', 'surface': 'plain',
                                       'rho': [2.0, 2.0, 2.0, 3.0, 3.0, 3.0],
                                       'boundary_layer': [0.1] * 6})
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for scale, expect_norm in ((10.0, None), (0.01, None)):
        nu = -scale * np.array([0.3, 0.4, 0.0, 0.0, 0.6, 0.8])   # s = -nu (e = 0)
        out = ctrl.update(0.0, np.zeros(3), q, nu, DesiredState(), 0.0)
        delta_a = np.linalg.solve(vb.M, out.tau_robust)
        s = out.s
        if np.linalg.norm(s[:3]) > 0.1:
            assert_allclose(delta_a[:3], 2.0 * s[:3] / np.linalg.norm(s[:3]), rtol=1e-9)
            assert_allclose(delta_a[3:], 3.0 * s[3:] / np.linalg.norm(s[3:]), rtol=1e-9)
        else:
            assert_allclose(delta_a[:3], 2.0 * s[:3] / 0.1, rtol=1e-9)
            assert_allclose(delta_a[3:], 3.0 * s[3:] / 0.1, rtol=1e-9)


def test_inverse_dynamics_has_no_robust_term_but_the_same_equivalent_part(vb):
    gains = {'rho': [5.0] * 6}
    smc = make_controller('smc', vb, gains)
    inv = make_controller('inverse_dynamics', vb, gains)
    p, q, nu, d = _state(1)
    a = smc.update(0.0, p, q, nu, d, 0.02)
    b = inv.update(0.0, p, q, nu, d, 0.02)
    assert_allclose(b.tau_robust, 0.0)
    assert_allclose(b.tau_eq, a.tau_eq, atol=1e-12)
    assert np.linalg.norm(a.tau_robust) > 0.0


def test_pid_law(vb):
    ctrl = make_controller('pid', vb, {'kp': [10, 20, 30, 1, 2, 3], 'kd': [1, 2, 3, 4, 5, 6],
                                       'restoring_feedforward': False})
    # identity attitude, desired 1 m north and 0.1 rad yaw, actual moving 0.2 m/s north
    d = DesiredState.hold([1.0, 0.0, 0.0], quat_from_euler(0.0, 0.0, 0.1))
    out = ctrl.update(0.0, np.zeros(3), [1.0, 0, 0, 0], [0.2, 0, 0, 0, 0, 0], d, 0.0)
    expect = np.array([10 * 1.0 - 1 * 0.2, 0, 0, 0, 0, 3 * 2 * math.sin(0.05)])
    assert_allclose(out.tau, expect, atol=1e-12)


@pytest.mark.parametrize('ctype', TYPES)
def test_q_and_minus_q_give_the_same_control(vb, ctype):
    a = make_controller(ctype, vb, {})
    b = make_controller(ctype, vb, {})
    for k in range(5):
        p, q, nu, d = _state(10 + k)
        d_neg = DesiredState(p=d.p, q=-d.q, v=d.v, w=d.w, a=d.a, alpha=d.alpha)
        ta = a.update(0.02 * k, p, q, nu, d, 0.02).tau
        tb = b.update(0.02 * k, p, -q, nu, d_neg if k % 2 else d, 0.02).tau
        assert_allclose(ta, tb, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize('ctype', TYPES)
def test_wrench_is_saturated_and_finite(vb, ctype):
    lim = np.array([50.0, 50.0, 60.0, 5.0, 5.0, 6.0])
    # the bounded approach off: this checks the clip itself on an unbounded demand
    ctrl = make_controller(ctype, vb, {'approach_fraction': 0.0}, wrench_limits=lim)
    d = DesiredState.hold([100.0, -50.0, 30.0], quat_from_euler(0.0, 0.0, 3.0))
    out = ctrl.update(0.0, np.zeros(3), [1.0, 0, 0, 0], np.zeros(6), d, 0.02)
    assert out.saturated
    assert np.all(np.abs(out.tau) <= lim + 1e-12)
    assert np.max(np.abs(out.tau) / lim) == pytest.approx(1.0)
    bad = ctrl.update(0.0, np.zeros(3), [1.0, 0, 0, 0], [np.nan] * 6, d, 0.02)
    assert np.all(np.isfinite(bad.tau))
    for q, qd in (([0.0] * 4, d.q), ([1.0, 0, 0, 0], [0.0] * 4)):
        zero_q = DesiredState(p=d.p, q=qd)
        out = ctrl.update(0.0, np.zeros(3), q, np.zeros(6), zero_q, 0.02)
        assert_allclose(out.tau, 0.0)
        assert out.saturated


@pytest.mark.parametrize('ctype', ['smc', 'pid'])
def test_integral_freezes_while_saturated_and_resets(vb, ctype):
    lim = np.full(6, 1.0)
    # the bounded approach off: its own freeze is tested in test_approach.py
    ctrl = make_controller(ctype, vb, {'approach_fraction': 0.0}, wrench_limits=lim)
    d = DesiredState.hold([5.0, 0.0, 0.0], [1.0, 0, 0, 0])
    first = ctrl.update(0.0, np.zeros(3), [1.0, 0, 0, 0], np.zeros(6), d, 0.1)
    for k in range(50):
        out = ctrl.update(0.1 * k, np.zeros(3), [1.0, 0, 0, 0], np.zeros(6), d, 0.1)
    assert first.saturated and out.saturated
    assert_allclose(out.tau_eq, first.tau_eq, atol=1e-12)   # z did not wind up
    ctrl.set_wrench_limits(None)
    for k in range(10):
        ctrl.update(0.1 * k, np.zeros(3), [1.0, 0, 0, 0], np.zeros(6), d, 0.1)
    wound = ctrl.update(1.0, np.zeros(3), [1.0, 0, 0, 0], np.zeros(6), d, 0.1)
    assert abs(wound.tau_eq[0]) > abs(first.tau_eq[0])
    ctrl.reset_integral()
    again = ctrl.update(1.0, np.zeros(3), [1.0, 0, 0, 0], np.zeros(6), d, 0.1)
    assert_allclose(again.tau_eq, first.tau_eq, atol=1e-12)


def test_adaptive_gain_grows_outside_the_layer_and_is_bounded(vb):
    ctrl = make_controller('smc', vb, {'adaptive': True, 'adapt_rate': 10.0, 'rho': RHO,
                                       'adapt_max': 3.0, 'robust_term': 'unit_vector'})
    rho0 = np.array(ctrl.gains['rho'])
    d = DesiredState.hold([3.0, 0.0, 0.0], [1.0, 0, 0, 0])
    for k in range(200):
        ctrl.update(0.02 * k, np.zeros(3), [1.0, 0, 0, 0], np.zeros(6), d, 0.02)
    assert np.all(rho0 > 0.0)
    assert_allclose(ctrl.rho[:3], 3.0 * rho0[:3])          # clamped at adapt_max
    assert_allclose(ctrl.rho[3:], rho0[3:])                # rotation block inside the layer
    ctrl.reset()
    assert_allclose(ctrl.rho, rho0)


def test_rho_from_bounds_exceeds_the_direct_margin(vb):
    direct = make_controller('smc', vb, {'robust_term': 'saturation', 'rho': RHO})
    bounds = make_controller('smc', vb, {'robust_term': 'saturation', 'rho': RHO,
                                         'rho_mode': 'bounds'})
    p, q, nu, d = _state(4)
    a = direct.update(0.0, p, q, nu, d, 0.0)
    b = bounds.update(0.0, p, q, nu, d, 0.0)
    assert np.all(np.abs(b.tau_robust) >= np.abs(a.tau_robust) - 1e-12)
    assert np.linalg.norm(b.tau_robust) > np.linalg.norm(a.tau_robust)


def test_set_nominal_swaps_the_model(vb, wu):
    ctrl = make_controller('inverse_dynamics', vb, {})
    p, q, nu, d = _state(5)
    a = ctrl.update(0.0, p, q, nu, d, 0.0).tau
    ctrl.set_nominal(wu)
    b = ctrl.update(0.0, p, q, nu, d, 0.0).tau
    assert np.linalg.norm(a - b) > 1.0
    with pytest.raises(ControllerConfigError, match='nominal'):
        ctrl.set_nominal(None)


@pytest.mark.parametrize('name', ['smc_bluerov2_heavy', 'smc_rexrov'])
def test_shipped_configs_are_valid(name):
    from uuv_smc.core.control.builder import load_controller_config
    cfg = load_controller_config(name)
    assert cfg['controller_type'] in TYPES
    params = load_vehicle(cfg['vehicle_config'])
    for ctype in TYPES:
        make_controller(ctype, params, cfg[schema_prefix(ctype)])


def test_config_with_a_bad_gain_names_file_and_gain(tmp_path):
    from uuv_smc.core.control.builder import load_controller_config
    path = tmp_path / 'bad.yaml'
    path.write_text('/**:\n  ros__parameters:\n    controller_type: smc\n'
                    '    smc: {boundary_layer: [0.1, 0.1, 0.1, 0.1, 0.1, 0.0]}\n')
    with pytest.raises(ControllerConfigError, match=r'bad\.yaml.*smc\.boundary_layer'):
        load_controller_config(path)
    path.write_text('just: a vehicle file\n')
    with pytest.raises(ControllerConfigError, match='ros__parameters'):
        load_controller_config(path)


@pytest.mark.parametrize('name', ['smc_rexrov'])
def test_start_estimate_reduces_the_transient_of_a_heavier_plant(name):
    from uuv_smc.core.config import read_ros_params
    from uuv_smc.core.config import resolve_config
    from uuv_smc.core.control.builder import build_controller
    from uuv_smc.core.simulation import closed_loop as cl
    flat = read_ros_params(resolve_config(name))
    shipped = flat['smc.start_estimate']
    assert shipped > 0.0
    peak = {}
    for window in (0.0, shipped):
        built = build_controller(dict(flat, **{'smc.start_estimate': window}))
        nominal = built.vehicle
        plant = nominal.replace(mass=nominal.mass * 1.1)   # 10 % heavier, the same volume
        out = cl.simulate(plant, nominal, None, None, cl.StationKeeping(), 4.0,
                          controller=built.controller)
        peak[window] = np.linalg.norm(out['p_d'] - out['p'], axis=1).max()
    # the start-up sinking is at least 40 % smaller with the shipped window
    assert peak[shipped] < 0.6 * peak[0.0]


def test_start_estimate_hands_the_unmodelled_force_to_v_once(vb):
    # sta_k2 = 0: v changes only by the hand-over, so it can be read afterwards
    ctrl = make_controller('smc', vb, {'start_estimate': 0.1, 'sta_k2': [0.0] * 6})
    model = ctrl.nominal
    q = np.array([1.0, 0.0, 0.0, 0.0])
    p = np.array([0.0, 0.0, 1.0])
    desired = DesiredState.hold(p, q)
    extra = np.array([0.01, 0.0, 0.05, 0.0, 0.0, 0.01])  # unmodelled acceleration
    dt = 0.02
    nu = np.zeros(6)
    done = []
    for k in range(10):
        out = ctrl.update(k * dt, p, q, nu, desired, dt)
        done.append(ctrl._est is None)
        n_hat = model.coriolis_forces(nu) + model.damping_forces(nu) + model.g(q)
        nu = nu + (np.linalg.solve(model.M, out.tau - n_hat) + extra) * dt
    # handed over at t = 0.1 s (the sixth sample), then the estimator is gone
    assert done == [False] * 5 + [True] * 5
    # the momentum balance is exact for this Euler plant: v = -M^-1 d = -extra, in the
    # force block only (a moment estimate is left to the integrals)
    assert_allclose(ctrl._v, np.concatenate((-extra[:3], np.zeros(3))), atol=1e-9)


def test_start_estimate_is_not_fooled_by_the_thruster_lag(vb):
    # From a 20 deg roll the first commands are large and the thrusters lag them; with
    # the exact model and weak rotational gains without a super-twisting integral (so
    # nothing would unlearn a wrong v) the vehicle must recover as it does without the
    # estimate.
    from uuv_smc.core.geometry.rotations import quat_angle
    from uuv_smc.core.geometry.rotations import quat_from_axis_angle
    from uuv_smc.core.simulation import closed_loop as cl
    q0 = quat_from_axis_angle([1.0, 0.0, 0.0], math.radians(20.0))
    x0 = np.concatenate(([0.0, 0.0, 2.0], q0, np.zeros(6)))
    weak = {'start_estimate': 0.3, 'lambda': [1.0, 1.0, 1.0, 0.3, 0.3, 0.3],
            'k': [2.0, 2.0, 2.0, 0.1, 0.1, 0.1], 'sta_k1': [0.7, 0.7, 0.7, 0.0, 0.0, 0.0],
            'sta_k2': [3.92, 3.92, 3.92, 0.0, 0.0, 0.0]}
    out = cl.simulate(vb, vb, 'smc', weak, cl.StationKeeping(), 20.0, x0=x0)
    tilt = np.degrees([quat_angle(a, b) for a, b in zip(out['q'], out['q_d'])])
    assert np.max(tilt) < 25.0 and tilt[-1] < 5.0
