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
Issue 20: the model-aided navigation filter (uuv_smc.core.estimation) on synthetic runs.

The runs come from :mod:`estimation_synth` (the core Plant plus seeded sensor noise), so
these tests do not depend on the simulated sensors of the plant_simulator node.
"""

import dataclasses
import functools
import math

from estimation_synth import make_run
from estimation_synth import params
from estimation_synth import run_filter
import numpy as np
import pytest

from uuv_smc.core.estimation import EstimatorConfig
from uuv_smc.core.estimation import EstimatorConfigError
from uuv_smc.core.estimation import EstimatorError
from uuv_smc.core.estimation import KINEMATIC
from uuv_smc.core.estimation import MODEL_AIDED
from uuv_smc.core.estimation import ModelAidedEstimator
from uuv_smc.core.estimation.errorstate import FilterState
from uuv_smc.core.estimation.errorstate import Predictor
from uuv_smc.core.estimation.errorstate import quat_exp
from uuv_smc.core.estimation.errorstate import quat_log
from uuv_smc.core.geometry.rotations import quat_angle
from uuv_smc.core.geometry.rotations import quat_normalize
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.measurements import DepthMeasurement
from uuv_smc.core.model.measurements import DvlMeasurement
from uuv_smc.core.model.measurements import ImuMeasurement
from uuv_smc.core.model.measurements import PositionFix

CURRENT = (0.2, -0.1, 0.0)


@functools.lru_cache(maxsize=None)
def _run(**kwargs):
    return make_run(**kwargs)


@functools.lru_cache(maxsize=None)
def _filtered(model_aided, **kwargs):
    """Return the run and the filter's output on it (model-aided or kinematic)."""
    run = _run(**kwargs)
    return run, run_filter(ModelAidedEstimator(params() if model_aided else None), run)


def _truth_index(run, t):
    return np.round(np.asarray(t) / 0.02).astype(int)


def _errors(run, out, t_from):
    k = out['t'] >= t_from
    idx = _truth_index(run, out['t'][k])
    ep = out['p'][k] - run.p[idx]
    ev = out['nu'][k] - run.nu[idx]
    ea = np.array([quat_angle(a, b) for a, b in zip(out['q'][k], run.q[idx])])
    return ep, ev, ea


def _rms(e):
    return float(np.sqrt(np.mean(np.sum(e ** 2, axis=1))))


# ---------------------------------------------------------------------------- building blocks

@pytest.mark.parametrize('disturbance', ['current', 'force', 'none'])
def test_filter_model_is_the_vehicle_model(disturbance):
    # The filter's multiplied-out model equals VehicleModel.acceleration to round-off
    # (no model-error parameters given: the nominal model).
    vp = params()
    model = VehicleModel(vp)
    pred = Predictor(model, EstimatorConfig(disturbance=disturbance, model_error='none'))
    rng = np.random.default_rng(3)
    nd = {'current': 3, 'force': 6, 'none': 0}[disturbance]
    for _ in range(20):
        q = quat_normalize(rng.standard_normal(4))
        nu = rng.standard_normal(6)
        tau = 20.0 * rng.standard_normal(6)
        d = rng.standard_normal(nd)
        ref = {'current': lambda: model.acceleration(q, nu, tau, current=d),
               'force': lambda: model.acceleration(q, nu, tau + d),
               'none': lambda: model.acceleration(q, nu, tau)}[disturbance]()
        np.testing.assert_allclose(pred.acceleration(q, nu, d, tau), ref, rtol=1e-12,
                                   atol=1e-12)


@pytest.mark.parametrize('model_error', ['damping', 'bias', 'damping_bias'])
@pytest.mark.parametrize('disturbance', ['current', 'none'])
def test_model_error_parameters_scale_the_damping_and_add_a_wrench(disturbance, model_error):
    # exp(eta) scales each DOF's damping: the filter's model with the parameters equals
    # VehicleModel.acceleration of the vehicle whose damping rows are scaled, driven by
    # tau + the wrench bias.
    vp = params()
    pred = Predictor(VehicleModel(vp), EstimatorConfig(disturbance=disturbance,
                                                       model_error=model_error))
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = quat_normalize(rng.standard_normal(4))
        nu = rng.standard_normal(6)
        tau = 20.0 * rng.standard_normal(6)
        d = 0.3 * rng.standard_normal(3 if disturbance == 'current' else 0)
        eta = rng.standard_normal(6) if 'damping' in model_error else np.zeros(6)
        bias = 5.0 * rng.standard_normal(6) if 'bias' in model_error else np.zeros(6)
        e = np.concatenate([eta] * ('damping' in model_error) + [bias] * ('bias' in model_error))
        scaled = dataclasses.replace(
            vp, linear_damping=np.exp(eta)[:, None] * np.asarray(vp.linear_damping),
            quadratic_damping=np.exp(eta) * np.asarray(vp.quadratic_damping))
        ref = VehicleModel(scaled).acceleration(q, nu, tau + bias,
                                                current=d if d.size else None)
        np.testing.assert_allclose(pred.acceleration(q, nu, d, tau, e), ref, rtol=1e-12,
                                   atol=1e-12)


# every valid pair: a force disturbance with a wrench bias (two wrench biases) is refused
# (test_invalid_settings_are_refused_with_the_field_named)
_MODEL_PAIRS = [(d, m) for d in ('current', 'force', 'none')
                for m in ('none', 'damping', 'bias', 'damping_bias')
                if not (d == 'force' and 'bias' in m)]


@pytest.mark.parametrize('disturbance, model_error', _MODEL_PAIRS)
def test_analytic_model_jacobian_matches_finite_differences(disturbance, model_error):
    model = VehicleModel(params())
    config = EstimatorConfig(disturbance=disturbance, model_error=model_error)
    pred = Predictor(model, config)
    rng = np.random.default_rng(5)
    nd = {'current': 3, 'force': 6, 'none': 0}[disturbance]
    ne = config.n_model_error
    for _ in range(5):
        s = FilterState(0.0, rng.standard_normal(3), quat_normalize(rng.standard_normal(4)),
                        rng.standard_normal(6), rng.standard_normal(nd), np.zeros(3),
                        np.eye(15 + nd + ne), 0.5 * rng.standard_normal(ne))
        tau = 10.0 * rng.standard_normal(6)
        numerical = pred.model_jacobian_numerical(s, tau)
        # forward differences of step 1e-6: agreement to 1e-5 of the largest entry
        np.testing.assert_allclose(pred.model_jacobian(s, tau), numerical, rtol=0.0,
                                   atol=1e-5 * np.max(np.abs(numerical)))


@pytest.mark.parametrize('theta', [[0.0, 0.0, 0.0], [1e-9, 0.0, 0.0], [0.3, -0.2, 0.1],
                                   [0.0, 0.0, 3.1]])
def test_quaternion_exp_log_round_trip(theta):
    np.testing.assert_allclose(quat_log(quat_exp(theta)), theta, rtol=0.0, atol=1e-12)


# ---------------------------------------------------------------------------- behaviour

def test_converges_on_a_synthetic_run_with_consistent_covariance():
    run, out = _filtered(True, duration=30.0, current=CURRENT)
    ep, ev, ea = _errors(run, out, 10.0)
    # Tolerances: below the sensors' own noise (fix 0.3 m per axis; DVL 0.02 m/s per
    # axis, 0.035 m/s in norm; AHRS 0.01 rad per axis, 1 deg in norm).
    assert _rms(ep) < 0.15
    assert _rms(ev[:, :3]) < 0.03
    assert np.degrees(np.sqrt(np.mean(ea ** 2))) < 0.6
    # Honest covariance: at least 95 % of the velocity errors within 3 sigma per axis.
    k = out['t'] >= 10.0
    sig = np.array([np.sqrt(np.diag(n.cov)[6:9]) for n, keep in zip(out['nav'], k) if keep])
    assert np.mean(np.abs(ev[:, :3]) <= 3.0 * sig) >= 0.95
    for nav in out['nav']:
        assert np.all(np.isfinite(nav.cov)) and np.all(np.linalg.eigvalsh(nav.cov) > 0.0)


def test_the_model_gives_a_better_velocity_than_constant_velocity():
    # Same data, same sensors: model-aided against the kinematic mode of the same filter.
    run, model = _filtered(True, duration=30.0, current=CURRENT)
    _, kinematic = _filtered(False, duration=30.0, current=CURRENT)
    _, ev_model, _ = _errors(run, model, 10.0)
    _, ev_kin, _ = _errors(run, kinematic, 10.0)
    assert _rms(ev_model[:, :3]) < _rms(ev_kin[:, :3])
    assert model['nav'][-1].mode == MODEL_AIDED and kinematic['nav'][-1].mode == KINEMATIC


def test_current_estimate_converges_to_the_simulated_current():
    run, out = _filtered(True, duration=30.0, current=CURRENT)
    # Within 20 % of |V_c| (the goal) over the last 10 s, horizontal components.
    current = np.array(CURRENT)
    for nav in out['nav'][-500:]:
        assert np.linalg.norm(nav.disturbance[:2] - current[:2]) <= 0.2 * np.linalg.norm(
            current[:2])


def test_force_bias_estimate_converges_to_an_unmodelled_constant_force():
    # The plant feels tau + bias; the filter is told tau only (disturbance 'force').
    bias = np.array([6.0, -4.0, 3.0, 0.0, 0.0, 0.0])
    run = _run(duration=20.0, seed=4, extra_force=tuple(bias))
    est = ModelAidedEstimator(params(), EstimatorConfig(disturbance='force'))
    out = run_filter(est, run)
    # Within 20 % of |b| over the last 5 s (force components).
    for nav in out['nav'][-250:]:
        assert np.linalg.norm(nav.disturbance[:3] - bias[:3]) <= 0.2 * np.linalg.norm(bias[:3])


def test_a_mismatched_model_does_not_make_the_gate_refuse_the_gyro():
    # With the [WU] parameter set as nominal model (damping 8x off the [VB] plant's) the
    # angular process noise must cover the model's error: the old default (0.05
    # rad/s^2/sqrt(Hz)) gated 231 of the 500 IMU samples of this run.
    run = _run(duration=10.0, current=(0.3, 0.0, 0.0))
    est = ModelAidedEstimator(params('bluerov2_heavy_wu'))
    run_filter(est, run)
    assert est.rejections['imu'] == {}
    assert est.counters['imu']['accepted'] == len(run.t)


@functools.lru_cache(maxsize=None)
def _mismatched(model_error, current_vertical=False):
    """Return the [VB] run in a current and the [WU]-nominal filter's output on it."""
    run = _run(duration=30.0, current=CURRENT)
    est = ModelAidedEstimator(params('bluerov2_heavy_wu'),
                              EstimatorConfig(model_error=model_error,
                                              current_vertical=current_vertical))
    return run, run_filter(est, run)


def test_the_damping_scale_rescues_a_model_whose_damping_is_several_times_off():
    # The [WU] nominal's quadratic damping is 7.8x (surge), 10x (sway) and 5.1x (heave)
    # below the simulated [VB] vehicle's, its linear damping 3.4x / - / 6.4x. Trusted as
    # it is, its prediction is biased and the current absorbs the error; with the damping
    # scale estimated, the velocity error is a fraction of it and the scales come out
    # well above 1 in the translational DOFs.
    run, trusted = _mismatched('none')
    _, scaled = _mismatched('damping')
    _, ev_trusted, _ = _errors(run, trusted, 10.0)
    _, ev_scaled, _ = _errors(run, scaled, 10.0)
    assert _rms(ev_scaled[:, :3]) < 0.5 * _rms(ev_trusted[:, :3])
    eta = scaled['nav'][-1].model_error
    assert eta.shape == (6,) and np.all(np.exp(eta[:3]) > 2.0)
    cur = np.array([nav.disturbance[:2] for nav in scaled['nav'][-500:]])
    err = np.linalg.norm(cur - np.array(CURRENT[:2]), axis=1)
    bad = np.linalg.norm(np.array([nav.disturbance[:2] for nav in trusted['nav'][-500:]])
                         - np.array(CURRENT[:2]), axis=1)
    assert np.mean(err) < np.mean(bad)


def test_the_damping_scale_stays_near_1_on_the_right_model():
    # On its own model the filter has nothing to correct: the scales stay within 25 %
    # (the default estimates the damping scales, then the wrench bias).
    run, out = _filtered(True, duration=30.0, current=CURRENT)
    eta = out['nav'][-1].model_error
    assert eta.shape == (12,) and np.all(np.abs(np.exp(eta[:3]) - 1.0) < 0.25)


def _weight_minus_buoyancy(vp):
    return vp.mass * vp.gravity - vp.rho * vp.gravity * vp.volume


def test_a_buoyancy_error_goes_to_the_heave_bias_and_the_current_comes_out():
    # The [WU] nominal is 2 N buoyant, the simulated [VB] vehicle 1 N heavy. With the
    # damping scale and a 3-D current (the previous default) a vertical current takes
    # that 3 N and the current comes out some 30 % off; with the default wrench bias next
    # to a horizontal current, the heave bias takes the buoyancy error and the current
    # comes out within 10 %.
    run, default = _mismatched('damping_bias')
    _, scale_only = _mismatched('damping', current_vertical=True)

    def current_error(out):
        cur = np.array([nav.disturbance for nav in out['nav'][-500:]])
        return np.mean(np.linalg.norm(cur - np.array(CURRENT), axis=1)) / np.linalg.norm(
            CURRENT)

    assert current_error(default) < 0.1 < current_error(scale_only)
    assert all(nav.disturbance[2] == 0.0 for nav in default['nav'])
    bias = default['nav'][-1].model_error[6:]
    true_bias = _weight_minus_buoyancy(params()) - _weight_minus_buoyancy(
        params('bluerov2_heavy_wu'))
    # the filter's heave bias against the weight difference: within 1 N of about 3 N
    np.testing.assert_allclose(bias[2], true_bias, atol=1.0)


@pytest.mark.parametrize('vertical', [False, True])
def test_the_current_is_horizontal_unless_asked(vertical):
    config = EstimatorConfig(current_vertical=vertical)
    assert (config.initial_sigma_disturbance[2] > 0.0) == vertical
    assert (config.sigma_disturbance[2] > 0.0) == vertical
    run = _run(duration=10.0, current=(0.2, -0.1, 0.05))
    out = run_filter(ModelAidedEstimator(params(), config), run)
    down = np.array([nav.disturbance[2] for nav in out['nav']])
    if vertical:
        assert np.max(np.abs(down)) > 0.0
    else:
        assert np.all(down == 0.0)


def test_a_command_beyond_the_thrusters_acts_as_the_saturated_one():
    limits = ModelAidedEstimator(params()).wrench_limits
    states = []
    for tau in (limits * [3.0, -3.0, 3.0, -3.0, 3.0, -3.0], limits * [1, -1, 1, -1, 1, -1]):
        est = ModelAidedEstimator(params())
        est.reset(0.0)
        assert est.command(0.0, tau)
        states.append(est.estimate(0.5))
    np.testing.assert_allclose(states[0].nu, states[1].nu, rtol=0.0, atol=1e-12)
    assert np.linalg.norm(states[0].nu) > 0.1


def _feed(est, events):
    for t, kind, obj in events:
        if kind == 'command':
            est.command(t, obj)
        else:
            est.update(obj)


def test_a_late_fix_is_fused_at_its_time_exactly_as_if_it_had_come_on_time():
    # Re-propagation is exact: the fix delivered 1 s late gives the same estimate (to
    # round-off) as the same fix delivered in time order.
    run = _run(duration=8.0, current=CURRENT)
    late = ModelAidedEstimator(params())
    _feed(late, run.events)
    ordered = ModelAidedEstimator(params())
    _feed(ordered, sorted(run.events, key=lambda e: e[2].t if e[1] != 'command' else e[0]))
    assert late.counters['position_fix']['late'] == 8      # fixes of t = 0 .. 7 s
    assert ordered.counters['position_fix']['late'] == 0
    a, b = late.estimate(8.0), ordered.estimate(8.0)
    np.testing.assert_allclose(a.p, b.p, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(a.nu, b.nu, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(a.cov, b.cov, rtol=1e-7, atol=1e-12)


def test_a_fix_older_than_the_history_is_refused_and_counted():
    run = _run(duration=8.0, current=CURRENT)
    est = ModelAidedEstimator(params(), {'history': 3.0})
    _feed(est, run.events)
    before = est.estimate(8.0)
    assert not est.update(PositionFix(8.0 - 3.5, before.p + 5.0, np.eye(3)))
    assert est.rejections['position_fix'] == {'too_old': 1}
    np.testing.assert_array_equal(est.estimate(8.0).p, before.p)


def test_dvl_dropout_grows_the_velocity_covariance_and_it_shrinks_when_back():
    run = _run(duration=16.0, current=CURRENT, dvl_gap=(8.0, 13.0))
    _, out = None, run_filter(ModelAidedEstimator(params()), run)
    t = out['t']
    var = np.array([np.trace(n.cov[6:9, 6:9]) for n in out['nav']])
    before = var[np.searchsorted(t, 7.99)]
    during = var[(t >= 8.0) & (t < 13.0)]
    # It grows over the first seconds of the gap (0.5 s apart), then the model and the
    # position fixes bound it; it shrinks back once the DVL returns.
    assert np.all(np.diff(during[:150:25]) > 0.0), during[::25]
    assert during.max() > 1.5 * before, (before, during.max())
    assert var[-1] < 0.7 * during.max(), (var[-1], during.max())
    # and the estimate stays usable: position error at the end of the gap below 0.5 m
    k = np.searchsorted(t, 12.98)
    assert np.linalg.norm(out['p'][k] - run.p[_truth_index(run, t[k])]) < 0.5


def test_without_any_measurement_the_prediction_covariance_grows():
    est = ModelAidedEstimator(params())
    est.reset(0.0)
    est.command(0.0, np.zeros(6))
    traces = [np.trace(est.estimate(t).cov) for t in (0.0, 0.5, 1.0, 2.0)]
    assert np.all(np.diff(traces) > 0.0)
    assert est.t == 0.0                                # estimate() left the filter alone


def test_kinematic_without_a_command_model_aided_with_one_until_it_times_out():
    est = ModelAidedEstimator(params(), {'command_timeout': 1.0})
    est.reset(0.0)
    assert est.estimate(0.5).mode == KINEMATIC
    est.command(0.5, [10.0, 0, 0, 0, 0, 0])
    assert est.estimate(1.0).mode == MODEL_AIDED
    assert est.estimate(1.0).nu[0] > 0.0               # the surge force accelerates it
    assert est.estimate(1.6).mode == KINEMATIC          # the command is 1.1 s old


def test_estimate_before_the_start_and_outside_the_history_raise():
    est = ModelAidedEstimator(None)
    with pytest.raises(EstimatorError, match='not started'):
        est.estimate(0.0)
    assert est.update(DepthMeasurement(10.0, 2.0, 0.01))   # the first measurement starts it
    assert est.t == 10.0 and est.estimate(10.0).p[2] == pytest.approx(2.0, abs=1e-3)
    with pytest.raises(EstimatorError, match='before the history'):
        est.estimate(5.0)
    with pytest.raises(EstimatorError, match='max_gap'):
        est.estimate(100.0)


def test_a_long_gap_restarts_the_filter_instead_of_propagating_blind():
    est = ModelAidedEstimator(None, {'max_gap': 5.0})
    est.reset(0.0, p=[1.0, 2.0, 3.0])
    assert est.update(DepthMeasurement(60.0, 3.0, 0.01))
    assert est.restarts == 1 and est.t == 60.0
    np.testing.assert_allclose(est.estimate(60.0).p[:2], [1.0, 2.0], atol=1e-9)


def test_an_outlier_is_gated_and_a_persistent_offset_eventually_taken():
    est = ModelAidedEstimator(None, {'gate_max_consecutive': 3})
    est.reset(0.0)
    for k in range(5):
        assert est.update(DepthMeasurement(0.1 * k, 0.0, 1e-4))
    assert not est.update(DepthMeasurement(0.5, 50.0, 1e-4))
    assert est.rejections['depth'] == {'gated': 1}
    assert not est.update(DepthMeasurement(0.6, 50.0, 1e-4))
    assert not est.update(DepthMeasurement(0.7, 50.0, 1e-4))
    assert est.update(DepthMeasurement(0.8, 50.0, 1e-4))    # 3 gated in a row: fused
    assert est.estimate(0.8).p[2] == pytest.approx(50.0, abs=0.1)


def test_a_replay_keeps_the_gate_decisions_taken_on_arrival():
    # A late sample arriving while a sensor is in a run of gated samples (the next one
    # will be forced) replays the earlier samples of that sensor as they were fused, not
    # forced: the result equals the same samples delivered in time order.
    def events(late_depth_last):
        out = [DvlMeasurement(0.1 * k, [0.1 + 0.01 * (-1) ** k, 0.0, 0.0], np.eye(3) * 1e-4)
               for k in range(1, 11)]
        out += [DvlMeasurement(1.0 + 0.1 * k, [5.0, 0.0, 0.0], np.eye(3) * 1e-4)
                for k in range(1, 4)]
        depth = DepthMeasurement(0.55, 1.0, 1e-2)
        return out + [depth] if late_depth_last else out[:5] + [depth] + out[5:]

    results = []
    for late in (True, False):
        est = ModelAidedEstimator(None, {'gate_max_consecutive': 3})
        est.reset(0.0)
        for m in events(late):
            est.update(m)
        assert est.rejections['dvl'] == {'gated': 3}
        results.append(est.estimate(1.3))
    np.testing.assert_allclose(results[0].nu, results[1].nu, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(results[0].cov, results[1].cov, rtol=1e-9, atol=1e-15)


def test_unknown_components_are_not_fused():
    est = ModelAidedEstimator(None)
    est.reset(0.0)
    # a horizontal-only fix: z unknown, x and y fused
    assert est.update(PositionFix(0.1, [3.0, 4.0, 99.0], np.diag([0.01, 0.01, 1e12])))
    nav = est.estimate(0.1)
    np.testing.assert_allclose(nav.p, [3.0, 4.0, 0.0], atol=0.05)
    assert not est.update(DepthMeasurement(0.2, 5.0, 1e12))
    assert est.rejections['depth'] == {'unknown_variance': 1}


# ---------------------------------------------------------------------------- hostile input

GARBAGE = [
    ImuMeasurement(1.0, [0, 0, 0, 0], [0, 0, 0], [0, 0, -9.8]),
    ImuMeasurement(1.0, [math.nan, 0, 0, 1], [0, 0, 0], [0, 0, -9.8]),
    ImuMeasurement(1.0, [1, 0, 0, 0], [math.inf, 0, 0], [0, 0, -9.8]),
    ImuMeasurement(1.0, [1, 0, 0, 0], [1e300, 0, 0], [0, 0, -9.8]),
    ImuMeasurement(1.0, [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], cov_q=-np.eye(3)),
    ImuMeasurement(1.0, [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], cov_omega=np.full((3, 3), math.nan)),
    ImuMeasurement(math.nan, [1, 0, 0, 0], [0, 0, 0], [0, 0, 0]),
    DvlMeasurement(1.0, [1e300, 0, 0], np.eye(3)),
    DvlMeasurement(1.0, [0, 0], np.eye(3)),
    DvlMeasurement(1.0, [0, 0, 0], np.eye(2)),
    DvlMeasurement(1.0, [0, 0, 0], [[1, 5, 0], [5, 1, 0], [0, 0, 1]]),   # not PSD
    DvlMeasurement(1.0, ['a', 0, 0], np.eye(3)),
    DepthMeasurement(1.0, math.inf, 0.01),
    DepthMeasurement(1.0, 1.0, -1.0),
    DepthMeasurement(1.0, 1e300, 0.01),
    PositionFix(1.0, [1e308, 0, 0], np.eye(3)),
    PositionFix(math.inf, [0, 0, 0], np.eye(3)),
    PositionFix(1.0, [0, 0, 0], np.full((3, 3), math.inf)),
]


@pytest.mark.parametrize('index', range(len(GARBAGE)))
def test_garbage_is_refused_and_counted(index):
    est = ModelAidedEstimator(params())
    est.reset(0.0)
    est.command(0.0, np.zeros(6))
    assert not est.update(GARBAGE[index])
    sensor = {ImuMeasurement: 'imu', DvlMeasurement: 'dvl', DepthMeasurement: 'depth',
              PositionFix: 'position_fix'}[type(GARBAGE[index])]
    assert est.counters[sensor]['rejected'] == 1 and est.counters[sensor]['accepted'] == 0
    nav = est.estimate(1.0)
    assert all(np.all(np.isfinite(x)) for x in (nav.p, nav.q, nav.nu, nav.cov))


@pytest.mark.parametrize('tau', [[math.nan] * 6, [1e300] * 6, [0.0] * 5, 'x'])
def test_absurd_commands_are_refused(tau):
    est = ModelAidedEstimator(params())
    est.reset(0.0)
    assert not est.command(0.0, tau)
    assert est.counters['command']['rejected'] == 1


def test_a_random_hostile_stream_never_makes_the_estimate_non_finite():
    # Finite but extreme values, tiny and huge covariances, stamps back and forth: every
    # estimate stays finite, every input is accepted or counted as refused.
    rng = np.random.default_rng(11)
    est = ModelAidedEstimator(params())
    est.reset(0.0)
    values = [0.0, 1.0, -1.0, 1e-300, 5e-324, 1e3, -1e3, 1e6, 9e3, 1e-9]
    t = 0.0
    for i in range(400):
        t += rng.choice([0.02, 0.0, -0.5, 0.3, -5.0])
        v = rng.choice(values, size=4)
        var = float(rng.choice([1e-300, 0.0, 1e-6, 1.0, 1e5, 1e300]))
        kind = i % 5
        if kind == 0:
            m = ImuMeasurement(t, v, v[:3], v[1:], cov_q=np.eye(3) * var,
                               cov_omega=np.eye(3) * var)
        elif kind == 1:
            m = DvlMeasurement(t, v[:3], np.eye(3) * var)
        elif kind == 2:
            m = DepthMeasurement(t, float(v[0]), var)
        elif kind == 3:
            m = PositionFix(t, v[:3], np.eye(3) * var)
        else:
            before = dict(est.counters['command'])
            ok = est.command(t, rng.choice(values, size=6))
            assert est.counters['command']['accepted' if ok else 'rejected'] == \
                before['accepted' if ok else 'rejected'] + 1
            continue
        sensor = ('imu', 'dvl', 'depth', 'position_fix')[kind]
        before = dict(est.counters[sensor])
        ok = est.update(m)
        assert est.counters[sensor]['accepted' if ok else 'rejected'] == \
            before['accepted' if ok else 'rejected'] + 1
        nav = est.estimate(est.t)
        assert all(np.all(np.isfinite(x))
                   for x in (nav.p, nav.q, nav.nu, nav.cov, nav.disturbance))


# ---------------------------------------------------------------------------- configuration

@pytest.mark.parametrize('config, match', [
    ({'disturbance': 'wind'}, 'disturbance'),
    ({'max_step': 0.0}, 'max_step'),
    ({'max_step': math.nan}, 'max_step'),
    ({'history': -1.0}, 'history'),
    ({'sigma_linear_acceleration': -0.1}, 'sigma_linear_acceleration'),
    ({'sigma_disturbance': [0.1, 0.1]}, 'sigma_disturbance'),
    ({'initial_sigma_disturbance': 0.0}, 'initial_sigma_disturbance'),
    ({'gate_probability': 0.2}, 'gate_probability'),
    ({'gate_max_consecutive': 0}, 'gate_max_consecutive'),
    ({'timeouts': {'sonar': 1.0}}, 'timeouts'),
    ({'timeouts': {'dvl': 0.0}}, 'timeouts'),
    ({'estimate_gyro_bias': 'yes'}, 'estimate_gyro_bias'),
    ({'max_step': 20.0, 'max_gap': 10.0}, 'max_gap'),
    ({'no_such_setting': 1}, 'no_such_setting'),
    ({'model_error': 'mass'}, 'model_error'),
    ({'disturbance': 'force', 'model_error': 'bias'}, 'model_error'),
    ({'sigma_damping_scale': -1.0}, 'sigma_damping_scale'),
    ({'initial_sigma_damping_scale': 0.0}, 'initial_sigma_damping_scale'),
    ({'model_error': 'bias', 'sigma_wrench_bias': [1.0, 2.0]}, 'sigma_wrench_bias'),
    ({'model_error': 'bias', 'initial_sigma_wrench_bias': 0.0}, 'initial_sigma_wrench_bias'),
    ({'current_vertical': 1}, 'current_vertical'),
])
def test_invalid_settings_are_refused_with_the_field_named(config, match):
    with pytest.raises(EstimatorConfigError, match=match):
        ModelAidedEstimator(None, config)


def test_sensor_status_says_which_sensors_are_live():
    est = ModelAidedEstimator(params())
    est.reset(0.0)
    est.update(DvlMeasurement(0.0, [0.0, 0.0, 0.0], np.eye(3) * 1e-4))
    est.update(DepthMeasurement(0.5, 0.0, 1e-4))
    status = est.sensor_status(1.2)
    assert not status['dvl']['live'] and status['dvl']['age'] == pytest.approx(1.2)
    assert status['depth']['live'] and status['depth']['accepted'] == 1
    assert not status['imu']['live'] and status['imu']['age'] is None


@pytest.mark.parametrize('disturbance, resolved', [
    ('current', 'damping_bias'), ('none', 'damping_bias'), ('force', 'damping')])
def test_the_default_model_error_leaves_out_a_second_wrench_bias(disturbance, resolved):
    # 'auto': the damping scale and a wrench bias, but no wrench bias next to a force
    # disturbance (which is one already, and would be refused)
    config = EstimatorConfig(disturbance=disturbance)
    assert config.model_error == resolved
    assert config.n_model_error == (12 if resolved == 'damping_bias' else 6)
