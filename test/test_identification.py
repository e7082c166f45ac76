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

"""Identification core on data of the core simulator: accuracy, honesty, files."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.identification.files import BOUND_FLOOR, bounds_yaml, uncertainty_bounds
from uuv_smc.core.identification.files import vehicle_yaml
from uuv_smc.core.identification.fit import identify
from uuv_smc.core.identification.model import prior_values
from uuv_smc.core.identification.result import DOFS, IdentificationError
from uuv_smc.core.identification.signals import applied_wrench
from uuv_smc.core.model.plant import Plant
from uuv_smc.core.model.vehicle_file import load_vehicle, vehicle_from_dict
import yaml

RATE = 50.0
#: Wrench amplitude per DOF of the open-loop multi-sine (N, N m).
AMPLITUDE = np.array([25.0, 25.0, 30.0, 0.3, 0.3, 1.0])


def _multisine(t, amplitude, dofs, seed=0):
    """Return a (N, 6) wrench: per DOF four sines, frequencies distinct across DOFs."""
    rng = np.random.default_rng(seed)
    tau = np.zeros((len(t), 6))
    for i in dofs:
        w = np.geomspace(0.2, 2.5, 4) * (1.0 + 0.07 * i)
        phase = rng.uniform(0.0, 2.0 * math.pi, 4)
        tau[:, i] = amplitude[i] / 2.0 * np.sin(np.outer(t, w) + phase).sum(axis=1)
    return tau


def _run(vehicle, duration, dofs=range(6), current=None, seed=0):
    """Fly the plant open loop; return t, q, nu, commanded and delivered wrench."""
    plant = Plant(vehicle, current=current, x0=np.r_[0, 0, 5.0, 1, 0, 0, 0, np.zeros(6)])
    n = int(duration * RATE)
    t = np.arange(n) / RATE
    cmd = _multisine(t, AMPLITUDE, list(dofs), seed)
    q, nu, delivered = np.zeros((n, 4)), np.zeros((n, 6)), np.zeros((n, 6))
    for k in range(n):
        q[k], nu[k], delivered[k] = plant.q, plant.nu, plant.wrench
        plant.step(1.0 / RATE, tau=cmd[k])
    return t, q, nu, cmd, delivered


#: The simulated truth ([VB]) and the wrong prior ([WU]).
VB, WU = load_vehicle('bluerov2_heavy'), load_vehicle('bluerov2_heavy_wu')


@pytest.fixture(scope='module')
def vb():
    return VB


@pytest.fixture(scope='module')
def wu():
    return WU


@pytest.fixture(scope='module')
def calm(vb):
    return _run(vb, 60.0)


@pytest.fixture(scope='module')
def calm_result(vb, wu, calm):
    t, q, nu, cmd, _ = calm
    tau = applied_wrench(t, t, cmd, vb.thrusters)
    return identify(t, q, nu, tau, wu, estimate_current=False)


def _damping(vehicle, i, u):
    return vehicle.linear_damping[i, i] * u + vehicle.quadratic_damping[i] * u * u


def test_applied_wrench_matches_the_plants_thrusters(vb, calm):
    t, _, _, cmd, delivered = calm
    # the plant integrates the lag with RK4 substeps, the reconstruction exactly
    assert_allclose(applied_wrench(t, t, cmd, vb.thrusters), delivered, atol=2e-3)
    thrust = np.array([np.linalg.pinv(vb.allocation_matrix) @ c for c in cmd[:50]])
    tau = applied_wrench(t[:50], t[:50], thrust, vb.thrusters, kind='thrust')
    assert_allclose(tau, applied_wrench(t[:50], t[:50], cmd[:50], vb.thrusters), atol=1e-9)
    with pytest.raises(IdentificationError, match='thruster_cmd: 3 values'):
        applied_wrench(t[:5], t[:5], np.zeros((5, 3)), vb.thrusters, kind='thrust')


def test_identifies_the_vb_model_from_a_wrong_prior(vb, calm_result):
    res = calm_result
    for i, d in enumerate(DOFS):
        assert res.dof_status[d]['identified'], (d, res.dof_status[d])
        # noise-free data: the effective inertia within 3 %, the damping force at the
        # run's RMS speed within 3 %, the held-out simulation close to the measurement
        # (roll and pitch, stiff and lightly damped, within 15 %)
        assert_allclose(res.effective_inertia[d], vb.M[i, i], rtol=0.03, err_msg=d)
        u = res.speed_rms[i]
        assert_allclose(_damping(res.vehicle, i, u), _damping(vb, i, u), rtol=0.03,
                        err_msg=d)
        assert res.nrmse[d] < (0.15 if d in ('roll', 'pitch') else 0.05), (d, res.nrmse[d])
    # the prior's CG offset couples sway/roll and surge/pitch in M_RB (kept, as the
    # rigid-body data are the prior's): W - B within 0.15 N of 0.98 N
    assert_allclose(res.values['net_weight'], vb.weight - vb.buoyancy, atol=0.15)
    assert_allclose(res.values['restoring_moment.z'], -vb.buoyancy * vb.r_b[2], rtol=0.05)


def test_current_is_a_parameter_not_a_damping_bias(vb, wu):
    t, q, nu, cmd, _ = _run(vb, 60.0, current=(0.2, -0.1, 0.0), seed=1)
    tau = applied_wrench(t, t, cmd, vb.thrusters)
    res = identify(t, q, nu, tau, wu, estimate_current=True)
    assert_allclose(res.current[:2], [0.2, -0.1], atol=0.01)
    for i in (0, 1, 2, 5):
        u = res.speed_rms[i]
        assert_allclose(_damping(res.vehicle, i, u), _damping(vb, i, u), rtol=0.05,
                        err_msg=DOFS[i])


def test_a_dof_the_run_does_not_excite_keeps_the_prior(vb, wu):
    t, q, nu, cmd, _ = _run(vb, 30.0, dofs=[0])   # surge only
    tau = applied_wrench(t, t, cmd, vb.thrusters)
    res = identify(t, q, nu, tau, wu, estimate_current=False)
    prior = prior_values(wu)
    assert res.dof_status['surge']['identified']
    for d in ('sway', 'roll', 'yaw'):
        assert not res.dof_status[d]['identified'], d
        assert 'not excited' in res.dof_status[d]['reason']
        for name in (f'added_mass.{d}', f'linear_damping.{d}', f'quadratic_damping.{d}'):
            assert res.source[name] == 'prior'
            assert res.values[name] == prior[name]
            assert math.isnan(res.stderr[name])


def test_fixed_values_are_kept_and_bad_input_is_refused(vb, wu, calm):
    t, q, nu, cmd, _ = calm
    tau = applied_wrench(t, t, cmd, vb.thrusters)
    res = identify(t[:1500], q[:1500], nu[:1500], tau[:1500], wu, estimate_current=False,
                   fixed={'mass': 13.5, 'quadratic_damping.surge': 141.0})
    assert res.values['quadratic_damping.surge'] == 141.0
    assert res.source['quadratic_damping.surge'] == 'fixed'
    assert res.vehicle.mass == 13.5
    with pytest.raises(IdentificationError, match='--fix mas: unknown name'):
        identify(t, q, nu, tau, wu, fixed={'mas': 13.5})
    with pytest.raises(IdentificationError, match='too short'):
        identify(t[:100], q[:100], nu[:100], tau[:100], wu)
    bad = nu.copy()
    bad[10, 3] = math.nan
    with pytest.raises(IdentificationError, match='nu: holds non-finite'):
        identify(t, q, bad, tau, wu)


def test_written_files_load_and_carry_the_intervals(wu, calm_result, tmp_path):
    res = calm_result
    text = vehicle_yaml(res, wu, 'myrov', ['run1'], '2026-12-12')
    loaded = vehicle_from_dict(yaml.safe_load(text), source='myrov.yaml')
    assert_allclose(loaded.M, res.vehicle.M, rtol=1e-5)
    assert_allclose(loaded.linear_damping, res.vehicle.linear_damping, rtol=1e-5, atol=1e-9)
    assert_allclose(loaded.quadratic_damping, res.vehicle.quadratic_damping, rtol=1e-5)
    assert_allclose(loaded.weight - loaded.buoyancy, res.values['net_weight'], atol=1e-3)
    assert len(loaded.thrusters) == len(wu.thrusters)
    for d in DOFS:
        name = f'added_mass.{d}'
        tag = f'{d} {res.values[name]:.6g}'
        assert tag in text, tag
    assert '[ID]' in text
    (tmp_path / 'myrov.yaml').write_text(text)
    params = yaml.safe_load(bounds_yaml(res, str(tmp_path / 'myrov.yaml'), ['run1'], 'x'))
    ros = params['/**']['ros__parameters']
    assert load_vehicle(ros['vehicle_config']).name == 'myrov'
    bounds = uncertainty_bounds(res)
    for key in ('mass_uncertainty', 'damping_uncertainty', 'restoring_uncertainty'):
        assert BOUND_FLOOR <= ros['smc'][key] == pytest.approx(bounds[key], rel=1e-5)
    assert_allclose(ros['smc']['disturbance_bound'], 3.0 * res.residual_rms, rtol=1e-5)


def test_an_effective_inertia_below_the_rigid_body_is_refused(wu, calm):
    # with --fix mass=40 the rigid-body mass exceeds the surge, sway and heave effective
    # inertias (19.9, 20.6, 32.2 kg): only a negative added mass could fit, which is
    # physically impossible, so those DOFs keep the prior's values
    t, q, nu, cmd, delivered = calm
    res = identify(t, q, nu, delivered, wu, estimate_current=False, fixed={'mass': 40.0})
    for d in ('surge', 'sway', 'heave'):
        assert not res.dof_status[d]['identified'], (d, res.effective_inertia[d])
        assert 'below the rigid-body 40' in res.dof_status[d]['reason']
        assert res.source[f'added_mass.{d}'] == 'prior'
        assert res.values[f'added_mass.{d}'] >= 0.0
    assert res.dof_status['yaw']['identified']


def test_a_model_worse_than_the_heldout_mean_is_refused(wu, calm, monkeypatch):
    # the held-out NRMSE judges the model: above the limit a DOF is refused and refitted
    # with the prior's values (the limit lowered so that the noise-free fit fails it)
    from uuv_smc.core.identification import checks as identification_checks
    t, q, nu, cmd, delivered = calm
    monkeypatch.setattr(identification_checks, 'MAX_NRMSE', 0.02)
    res = identify(t, q, nu, delivered, wu, estimate_current=False)
    refused = [d for d in DOFS if 'held-out NRMSE' in res.dof_status[d]['reason']]
    assert refused, res.nrmse
    for d in refused:
        assert res.source[f'linear_damping.{d}'] == 'prior'
    for d in DOFS:
        assert not res.dof_status[d]['identified'] or res.nrmse[d] <= 0.02, (d, res.nrmse)


@pytest.mark.parametrize('name, value', [
    ('linear_damping.surge', -50.0), ('quadratic_damping.yaw', -1.0),
    ('added_mass.heave', -3.0)])
def test_an_impossible_fixed_value_names_the_fix(wu, calm, name, value):
    t, q, nu, cmd, delivered = calm
    with pytest.raises(IdentificationError, match=f'--fix {name}={value:g}: must be >= 0'):
        identify(t, q, nu, delivered, wu, estimate_current=False, fixed={name: value})


def test_command_saturation_counts_commands_beyond_the_thrusters(vb):
    from uuv_smc.core.identification.checks import command_saturation
    cmd = np.zeros((10, 6))
    cmd[:, 0] = 1.0                        # 1 N surge: far inside
    cmd[:3, 0] = 1e4                        # 3 of 10 far beyond
    frac, ratio = command_saturation(cmd, vb.thrusters)
    assert_allclose(frac, 0.3, atol=1e-12)
    assert ratio > 10.0
    thrust = np.full((4, len(vb.thrusters)), vb.thrusters[0].max_thrust * 0.5)
    thrust[0, 2] = vb.thrusters[2].max_thrust * 3.0
    frac, ratio = command_saturation(thrust, vb.thrusters, kind='thrust')
    assert_allclose([frac, ratio], [0.25, 3.0], rtol=1e-9)


def test_the_window_is_judged_against_the_noise_per_dof():
    from uuv_smc.core.identification.checks import check_window
    t = np.arange(3000) / RATE
    clean = 0.2 * np.sin(np.outer(t, 0.5 + 0.1 * np.arange(6)))
    noise = np.random.default_rng(3).normal(0.0, 0.01, clean.shape)
    one = clean + noise * (np.arange(6) == 5) * 5.0       # only yaw is very noisy
    assert check_window([one], 1.0 / RATE, 1.0, [True] * 6) == {}
    reasons = check_window([one], 1.0 / RATE, 0.3, [True] * 6)
    assert list(reasons) == ['yaw'], reasons
    assert 'window too short for its noise' in reasons['yaw']
    # a DOF the run does not excite is not judged
    assert check_window([one], 1.0 / RATE, 0.3, [True] * 5 + [False]) == {}
    # the window too short for most of the excited DOFs: the run is refused
    with pytest.raises(IdentificationError, match=r'--window 0.1: too short for the '
                       r'velocity noise \(5 samples\) in 6 of the 6 excited DOFs.*use '
                       r'--window [0-9.]+ or longer'):
        check_window([clean + noise * 5.0], 1.0 / RATE, 0.1, [True] * 6)
