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

"""Tests of uuv_smc.core.evaluation.metrics against closed-form values."""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.evaluation import metrics
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.core.geometry.rotations import quat_multiply

RNG = np.random.default_rng(11)


def _unit_quats(n):
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


@pytest.mark.parametrize('offset', [[0.3, 0.0, 0.0], [0.1, -0.2, 0.5], [0.0, 0.0, -2.0]])
def test_constant_offset_rmse(offset):
    n = 500
    t = np.linspace(0.0, 10.0, n)
    p_d = RNG.normal(size=(n, 3))
    q = _unit_quats(n)
    m = metrics.tracking_metrics(t, p_d + offset, q, p_d, q)
    norm = math.sqrt(sum(x * x for x in offset))
    assert_allclose(m['position_rmse_m'], norm, rtol=1e-12)
    assert_allclose([m['position_rmse_x_m'], m['position_rmse_y_m'], m['position_rmse_z_m']],
                    np.abs(offset), rtol=1e-12, atol=1e-15)
    assert_allclose(m['position_max_m'], norm, rtol=1e-12)
    assert_allclose(m['attitude_rmse_deg'], 0.0, atol=1e-5)
    # IAE of a constant |e| over T is |e| T; ITAE is |e| T^2 / 2 (exact for trapezoids).
    assert_allclose(m['iae_position_ms'], norm * 10.0, rtol=1e-12)
    assert_allclose(m['itae_position_ms2'], norm * 50.0, rtol=1e-12)
    assert m['samples'] == n
    assert_allclose(m['duration_s'], 10.0)


def test_sinusoidal_error_rms_is_amplitude_over_sqrt2():
    t = np.linspace(0.0, 20.0, 20001)[:-1]     # whole periods, endpoint excluded
    amp = 0.7
    p_d = np.zeros((t.size, 3))
    p = p_d.copy()
    p[:, 1] = amp * np.sin(2 * np.pi * 0.5 * t)
    q = np.tile([1.0, 0, 0, 0], (t.size, 1))
    m = metrics.tracking_metrics(t, p, q, p_d, q)
    assert_allclose(m['position_rmse_y_m'], amp / math.sqrt(2), rtol=1e-6)
    assert_allclose(m['position_rmse_x_m'], 0.0, atol=0.0)
    assert_allclose(m['position_max_m'], amp, rtol=1e-6)
    # IAE of |A sin(pi t)| over 20 s: 20 * (2 A / pi).
    assert_allclose(m['iae_position_ms'], 40.0 * amp / math.pi, rtol=1e-4)


@pytest.mark.parametrize('angle', [0.0, 0.01, 0.5, 2.0, math.pi])
def test_attitude_error_is_rotation_angle(angle):
    n = 50
    q_d = _unit_quats(n)
    axes = RNG.normal(size=(n, 3))
    q = np.array([quat_multiply(q_d[i], quat_from_axis_angle(axes[i], angle))
                  for i in range(n)])
    assert_allclose(metrics.attitude_errors(q, q_d), angle, atol=1e-7)
    # q and -q are the same attitude; the error does not depend on the sign.
    assert_allclose(metrics.attitude_errors(-q, q_d), angle, atol=1e-7)
    t = np.arange(n) * 0.1
    m = metrics.tracking_metrics(t, np.zeros((n, 3)), q, np.zeros((n, 3)), q_d)
    assert_allclose(m['attitude_rmse_deg'], math.degrees(angle), atol=1e-5)
    assert_allclose(m['attitude_max_deg'], math.degrees(angle), atol=1e-5)


def test_integral_errors_of_a_ramp():
    t = np.linspace(0.0, 4.0, 4001)
    iae, itae = metrics.integral_errors(t, t.copy())
    assert_allclose(iae, 8.0, rtol=1e-12)             # int_0^4 t dt
    assert_allclose(itae, 64.0 / 3.0, rtol=1e-6)      # int_0^4 t^2 dt
    assert metrics.integral_errors([1.0], [2.0]) == (0.0, 0.0)


@pytest.mark.parametrize('tau_c', [0.5, 2.0])
def test_settling_time_of_first_order_decay(tau_c):
    # Step at t = 0 (reference constant for the whole run); e = e0 exp(-t / tau_c).
    # 2 % band: t_s = tau_c ln(50); the absolute floor is set below 2 % of e0.
    dt = 1e-3
    t = np.arange(0.0, 12.0 * tau_c, dt)
    e0 = 3.0
    p = np.zeros((t.size, 3))
    p[:, 0] = e0 * np.exp(-t / tau_c)
    p_d = np.zeros_like(p)
    out = metrics.settling_time(t, np.abs(p[:, 0]), p_d, band_abs=0.01)
    assert out['settled']
    assert_allclose(out['settling_time_s'], tau_c * math.log(50.0), atol=2 * dt)
    assert_allclose(out['settle_band_m'], 0.02 * e0)
    assert out['reference_rest_s'] == 0.0


def test_settling_time_after_the_last_step():
    # Reference: 0 -> 1 m at t = 2 s -> 3 m at t = 5 s; the vehicle follows with a lag.
    dt = 0.01
    t = np.arange(0.0, 15.0, dt)
    ref = np.where(t < 2.0, 0.0, np.where(t < 5.0, 1.0, 3.0))
    x = np.empty_like(t)
    x[0] = 0.0
    for k in range(1, t.size):           # first-order lag, time constant 1 s (Euler)
        x[k] = x[k - 1] + dt * (ref[k - 1] - x[k - 1])
    p = np.zeros((t.size, 3))
    p[:, 0] = x
    p_d = np.zeros_like(p)
    p_d[:, 0] = ref
    m = metrics.tracking_metrics(t, p, np.tile([1.0, 0, 0, 0], (t.size, 1)), p_d,
                                 np.tile([1.0, 0, 0, 0], (t.size, 1)), band_abs=0.0)
    assert_allclose(m['reference_rest_s'], 5.0, atol=dt)
    e_step = 3.0 - x[np.searchsorted(t, 5.0)]
    # Band 2 % of the error when the last step happens; discrete lag ~ exp(-t).
    assert_allclose(m['settle_band_m'], 0.02 * e_step, rtol=1e-9)
    assert_allclose(m['settling_time_s'], math.log(50.0), atol=0.05)


def test_settling_time_undefined_cases():
    t = np.linspace(0.0, 10.0, 1001)
    ramp = np.zeros((t.size, 3))
    ramp[:, 0] = t                        # the reference never rests
    out = metrics.settling_time(t, np.full(t.size, 0.5), ramp)
    assert math.isnan(out['settling_time_s']) and not out['settled']
    # Rests, but the error stays outside the band: not settled.
    out = metrics.settling_time(t, np.full(t.size, 0.5), np.zeros((t.size, 3)))
    assert math.isnan(out['settling_time_s']) and not out['settled']
    assert_allclose(out['settle_band_m'], 0.05)


def test_chattering_of_switching_and_smooth_commands():
    n = 101
    tau = np.zeros((n, 6))
    tau[:, 2] = 5.0 * (-1.0) ** np.arange(n)              # bang-bang on Z
    c = metrics.chattering_index(tau)
    assert_allclose(c['chattering'], 10.0 * (n - 1), rtol=1e-12)
    assert_allclose(c['chattering_mean'], 10.0, rtol=1e-12)
    assert_allclose(c['chattering_force_N'], 10.0 * (n - 1), rtol=1e-12)
    assert c['chattering_torque_Nm'] == 0.0
    # A smooth monotonic command: the sum is its total variation.
    smooth = np.zeros((n, 6))
    smooth[:, 5] = np.linspace(0.0, 3.0, n)
    c = metrics.chattering_index(smooth)
    assert_allclose(c['chattering'], 3.0, rtol=1e-12)
    assert_allclose(c['chattering_torque_Nm'], 3.0, rtol=1e-12)


@pytest.mark.parametrize('given', [True, False])
def test_saturation_of_a_clipped_sine(given):
    # |A sin(w t)| >= L for a fraction 1 - (2 / pi) asin(L / A) of the time.
    amp, lim = 10.0, 6.0
    t = np.linspace(0.0, 40.0, 400001)
    tau = np.zeros((t.size, 6))
    tau[:, 0] = np.clip(amp * np.sin(2 * np.pi * 0.25 * t), -lim, lim)
    limits = [lim, 1.0, 1.0, 1.0, 1.0, 1.0] if given else None
    s = metrics.saturation(t, tau, limits)
    expected = 1.0 - 2.0 / math.pi * math.asin(lim / amp)
    assert_allclose(s['saturation_fraction'], expected, atol=2e-3)
    assert_allclose(s['saturation_time_s'], 40.0 * expected, atol=0.1)
    assert s['saturation_limits_source'] == ('given' if given else 'detected')
    assert_allclose(s['saturation_limits'][0], lim)
    if not given:
        assert s['saturation_limits'][1:] == [None] * 5


def test_no_saturation_detected_on_a_smooth_command():
    t = np.linspace(0.0, 10.0, 1001)
    tau = np.zeros((t.size, 6))
    tau[:, 1] = np.sin(t)                 # its peak is reached once, not a plateau
    s = metrics.saturation(t, tau)
    assert s['saturation_time_s'] == 0.0
    assert s['saturation_limits'] == [None] * 6


def test_wrench_effort():
    t = np.linspace(0.0, 5.0, 501)
    tau = np.zeros((t.size, 6))
    tau[:, :3] = [3.0, 4.0, 0.0]          # |F| = 5 N
    tau[:, 4] = -2.0
    m = metrics.wrench_metrics(t, tau)
    assert_allclose(m['effort_force_Ns'], 25.0, rtol=1e-12)
    assert_allclose(m['effort_torque_Nms'], 10.0, rtol=1e-12)
    assert_allclose(m['force_rms_N'], 5.0, rtol=1e-12)
    assert_allclose(m['torque_rms_Nm'], 2.0, rtol=1e-12)
    assert m['chattering'] == 0.0
    assert m['commands'] == t.size


@pytest.mark.parametrize('bad, match', [
    ({'p': np.zeros((5, 2))}, 'p must have shape'),
    ({'p_d': np.zeros((4, 3))}, 'p_d has shape'),
    ({'t': np.arange(4.0)}, 't has 4 samples'),
    ({'t': np.arange(5.0)[::-1]}, 'non-decreasing'),
    ({'q': np.zeros((5, 4))}, 'zero quaternions'),
    ({'p': np.full((5, 3), np.nan)}, 'non-finite'),
])
def test_validation(bad, match):
    args = {'t': np.arange(5.0), 'p': np.zeros((5, 3)), 'q': np.tile([1.0, 0, 0, 0], (5, 1)),
            'p_d': np.zeros((5, 3)), 'q_d': np.tile([1.0, 0, 0, 0], (5, 1))}
    args.update(bad)
    with pytest.raises(UuvSmcError, match=match):
        metrics.tracking_metrics(**args)


def test_wrench_validation():
    with pytest.raises(UuvSmcError, match='tau must have shape'):
        metrics.wrench_metrics(np.arange(3.0), np.zeros((3, 3)))
    with pytest.raises(UuvSmcError, match='wrench limits'):
        metrics.saturation(np.arange(3.0), np.zeros((3, 6)), [1.0, 2.0])
