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

"""Unit tests of the simulated navigation sensors (uuv_smc.core.model.sensor_suite)."""

import math

import numpy as np
import pytest

from uuv_smc.core.errors import SensorConfigError
from uuv_smc.core.geometry.rotations import quat_conjugate
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_multiply
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.model.measurements import DepthMeasurement
from uuv_smc.core.model.measurements import DvlMeasurement
from uuv_smc.core.model.measurements import ImuMeasurement
from uuv_smc.core.model.measurements import PositionFix
from uuv_smc.core.model.measurements import WaterTrackMeasurement
from uuv_smc.core.model.plant import Plant
from uuv_smc.core.model.sensor_config import FIELDS
from uuv_smc.core.model.sensor_config import SensorConfig
from uuv_smc.core.model.sensor_config import UNKNOWN_VARIANCE
from uuv_smc.core.model.sensor_suite import SensorSuite
from uuv_smc.core.model.sensor_suite import SensorSuiteError
from uuv_smc.core.model.sensor_suite import specific_force
from uuv_smc.core.model.vehicle_file import load_vehicle

DT_NS = 20_000_000  # 50 Hz steps, as the node's default odom_rate
G = 9.80665
TYPES = {ImuMeasurement: 'imu', DvlMeasurement: 'dvl', DepthMeasurement: 'depth',
         PositionFix: 'position_fix', WaterTrackMeasurement: 'water_track'}
#: Every sensor on (the water track is off by default).
ALL_ON = {'water_track': {'enabled': True}}


def state(depth=5.0, yaw=0.0, nu=(0.0,) * 6):
    x = np.zeros(13)
    x[2] = depth
    x[3:7] = quat_from_euler(0.0, 0.0, yaw)
    x[7:13] = nu
    return x


def run(suite, seconds, x=None, nu_dot=np.zeros(6)):
    """Return ``[(step time, [measurements])]`` of a static state over ``seconds``."""
    x = state() if x is None else x
    steps = []
    for k in range(int(round(seconds / (DT_NS * 1e-9))) + 1):
        t = k * DT_NS * 1e-9
        steps.append((t, suite.measure(t, x, nu_dot)))
    return steps


def of(steps, name):
    return [m for _, ms in steps for m in ms if TYPES[type(m)] == name]


# ---------------------------------------------------------------------------- timing
@pytest.mark.parametrize('name, rate, expected', [
    ('imu', 100.0, 501),        # faster than the 50 Hz steps: one per step
    ('imu', 20.0, 201),
    ('dvl', 8.0, 81),           # k / 8 <= 10 s: k = 0 .. 80
    ('dvl', 3.0, 31),
    ('depth', 20.0, 201),
    ('depth', 50.0, 501),
])
def test_each_sensor_keeps_its_rate(name, rate, expected):
    suite = SensorSuite({name: {'rate': rate}}, seed=1)
    got = of(run(suite, 10.0), name)
    assert len(got) == expected
    # The k-th sample describes the first step at or after k / rate.
    times = np.array([m.t for m in got])
    due = np.arange(expected) / min(rate, 50.0)
    assert np.all(times >= due - 1e-9) and np.all(times < due + DT_NS * 1e-9)


def test_imu_is_last_and_the_order_of_one_step_is_fixed():
    steps = run(SensorSuite(None, seed=2), 5.0)
    order = ['dvl', 'depth', 'position_fix', 'imu']
    for t, ms in steps:
        names = [TYPES[type(m)] for m in ms]
        assert names[-1] == 'imu'
        assert names == sorted(names, key=order.index)
        for m in ms:
            assert m.arrival == t
            if not isinstance(m, PositionFix):
                assert m.t == t   # latency 0: stamped with the step


@pytest.mark.parametrize('latency', [0.5, 1.0, 1.7])
def test_position_fix_describes_an_earlier_time(latency):
    suite = SensorSuite({'position_fix': {'latency': latency}}, seed=3)
    fixes = of(run(suite, 8.0), 'position_fix')
    assert len(fixes) == math.floor(8.0 - latency + 1e-9) + 1
    for fix in fixes:
        late = fix.arrival - fix.t
        assert latency - 1e-9 <= late < latency + DT_NS * 1e-9
    # Pending fixes are counted, not lost.
    st = suite.status()['position_fix']
    assert st.delivered == len(fixes) and st.pending == 9 - len(fixes)


def test_latency_on_the_dvl_delays_delivery_not_the_time_described():
    suite = SensorSuite({'dvl': {'latency': 0.3}}, seed=4)
    for fix in of(run(suite, 3.0), 'dvl'):
        assert 0.3 - 1e-9 <= fix.arrival - fix.t < 0.3 + DT_NS * 1e-9


def test_time_may_not_go_backwards_and_inputs_are_checked():
    suite = SensorSuite(None, seed=0)
    suite.measure(1.0, state(), np.zeros(6))
    with pytest.raises(SensorSuiteError, match='before the previous step'):
        suite.measure(0.5, state(), np.zeros(6))
    bad_x = state()
    bad_x[8] = np.nan
    for args, match in [((2.0, bad_x, np.zeros(6)), 'x:'),
                        ((2.0, state()[:12], np.zeros(6)), 'x:'),
                        ((2.0, state(), np.zeros(5)), 'nu_dot'),
                        ((float('inf'), state(), np.zeros(6)), 't:'),
                        ((2.0, np.zeros(13), np.zeros(6)), 'quaternion')]:
        with pytest.raises(SensorSuiteError, match=match):
            suite.measure(*args)


# ---------------------------------------------------------------------------- seeding
def flat(steps, name):
    out = []
    for m in of(steps, name):
        for v in vars(m).values():
            out.extend(np.ravel(v).tolist())
    return np.array(out)


def test_same_seed_same_measurements_other_seed_others():
    a = run(SensorSuite(ALL_ON, seed=5), 3.0)
    b = run(SensorSuite(ALL_ON, seed=5), 3.0)
    c = run(SensorSuite(ALL_ON, seed=6), 3.0)
    for name in FIELDS:
        np.testing.assert_array_equal(flat(a, name), flat(b, name))
        assert not np.array_equal(flat(a, name), flat(c, name))


def test_reset_replays_and_reset_with_a_seed_changes():
    suite = SensorSuite(None, seed=7)
    first = run(suite, 2.0)
    suite.reset()
    again = run(suite, 2.0)
    suite.reset(8)
    other = run(suite, 2.0)
    np.testing.assert_array_equal(flat(first, 'imu'), flat(again, 'imu'))
    assert not np.array_equal(flat(first, 'imu'), flat(other, 'imu'))
    assert suite.seed == 8


@pytest.mark.parametrize('change', [
    {'position_fix': {'enabled': False}},
    {'dvl': {'enabled': False, 'sigma': 0.5}},
    {'depth': {'rate': 50.0, 'dropout_probability': 0.3}},
    {'dvl': {'dropouts': [[0.5, 1.5]]}, 'depth': {'enabled': False}},
    {'water_track': {'enabled': False}},
])
def test_one_sensor_never_changes_another_sensors_draws(change):
    base = run(SensorSuite(ALL_ON, seed=9), 3.0)
    changed = run(SensorSuite(dict(ALL_ON, **change), seed=9), 3.0)
    for name in FIELDS:
        if name not in change:
            np.testing.assert_array_equal(flat(base, name), flat(changed, name))


def test_a_scheduled_dropout_does_not_shift_the_later_noise():
    base = of(run(SensorSuite(None, seed=10), 4.0), 'dvl')
    gap = of(run(SensorSuite({'dvl': {'dropouts': [1.0, 2.0]}}, seed=10), 4.0), 'dvl')
    kept = [m for m in base if not 1.0 <= m.t < 2.0]
    assert len(gap) == len(kept) and len(gap) < len(base)
    for a, b in zip(kept, gap):
        assert a.t == b.t
        np.testing.assert_array_equal(a.v, b.v)


# ---------------------------------------------------------------------------- noise
N_STATS = 3000
# The sample variance of n Gaussian draws has a relative standard error sqrt(2 / n)
# (2.6 % for 3000): 15 % is about 6 standard errors, so the check cannot fail by chance
# but catches a sigma off by a factor sqrt(rate) or a variance reported as a sigma.
RTOL_VAR = 0.15


def stats_suite(**imu):
    cfg = {name: {'rate': 50.0, 'latency': 0.0, 'enabled': True} for name in FIELDS}
    cfg['imu'].update(imu)
    return SensorSuite(cfg, seed=11)


def test_reported_covariance_is_the_noise_drawn():
    suite = stats_suite(gyro_bias_random_walk=0.0)
    x = state(yaw=0.4)
    steps = run(suite, (N_STATS - 1) * DT_NS * 1e-9, x=x)
    names = ('dvl', 'water_track', 'depth', 'position_fix', 'imu')
    dvl, water, depth, fixes, imu = (of(steps, n) for n in names)
    assert min(len(dvl), len(water), len(depth), len(imu)) == N_STATS
    for sensor in (dvl, water):
        v = np.array([m.v for m in sensor])
        np.testing.assert_allclose(np.var(v, axis=0), np.diag(sensor[0].cov), rtol=RTOL_VAR)
    np.testing.assert_allclose(np.var([m.z for m in depth]), depth[0].var, rtol=RTOL_VAR)
    p = np.array([m.p for m in fixes])
    np.testing.assert_allclose(np.var(p[:, :2], axis=0), np.diag(fixes[0].cov)[:2],
                               rtol=RTOL_VAR)
    # Gyro and accelerometer: the constant bias is excluded from the covariance
    # (np.var removes the mean).
    omega = np.array([m.omega for m in imu])
    force = np.array([m.specific_force for m in imu])
    np.testing.assert_allclose(np.var(omega, axis=0), np.diag(imu[0].cov_omega),
                               rtol=RTOL_VAR)
    np.testing.assert_allclose(np.var(force, axis=0), np.diag(imu[0].cov_f), rtol=RTOL_VAR)
    # The per-sample sigma is the datasheet density times sqrt(rate).
    s = suite.config.imu
    np.testing.assert_allclose(np.diag(imu[0].cov_omega),
                               s.gyro_noise_density ** 2 * 50.0, rtol=1e-12)
    # Attitude: the world-frame error rotation vector of q_meas * q^-1.
    errs = []
    for m in imu:
        dq = quat_multiply(m.q, quat_conjugate(x[3:7]))
        dq = dq if dq[0] >= 0 else -dq
        angle = 2.0 * math.atan2(np.linalg.norm(dq[1:]), dq[0])
        errs.append(dq[1:] / max(np.linalg.norm(dq[1:]), 1e-300) * angle)
    np.testing.assert_allclose(np.var(errs, axis=0), np.diag(imu[0].cov_q), rtol=RTOL_VAR)
    np.testing.assert_allclose(np.mean(errs, axis=0), 0.0,
                               atol=6 * math.sqrt(imu[0].cov_q[2, 2] / N_STATS))


def test_gyro_bias_walks_and_the_walk_is_not_in_the_covariance():
    # Noise-free gyro: what remains is the bias, which moves by rw * sqrt(t).
    suite = stats_suite(gyro_noise_density=0.0, gyro_bias_sigma=0.0,
                        gyro_bias_random_walk=1e-3)
    imu = of(run(suite, 100.0), 'imu')
    omega = np.array([m.omega for m in imu])
    np.testing.assert_array_equal(imu[0].cov_omega, 0.0)
    np.testing.assert_array_equal(omega[0], 0.0)
    # Increments over 1 s (50 steps) have the variance rw^2 * 1 s per axis.
    inc = omega[50::50] - omega[:-50:50]
    np.testing.assert_allclose(np.var(inc), 1e-6, rtol=0.3)   # 300 increments: 8 % s.e.


def test_horizontal_only_fix_marks_depth_unknown():
    fix = of(run(SensorSuite({'position_fix': {'latency': 0.0}}, seed=12), 0.0),
             'position_fix')[0]
    assert fix.p[2] == 0.0 and fix.cov[2, 2] == UNKNOWN_VARIANCE
    full = of(run(SensorSuite({'position_fix': {'latency': 0.0, 'horizontal_only': False}},
                              seed=12), 0.0), 'position_fix')[0]
    assert full.cov[2, 2] == 1.0 and full.p[2] != 0.0


# ---------------------------------------------------------------------------- physics
@pytest.mark.parametrize('roll, pitch', [(0.0, 0.0), (0.3, 0.0), (0.0, -0.5), (0.2, 0.4)])
def test_specific_force_at_rest_is_minus_gravity_in_the_body(roll, pitch):
    q = quat_from_euler(roll, pitch, 1.0)
    f = specific_force(q, np.zeros(6), np.zeros(6), G)
    np.testing.assert_allclose(f, quat_to_rotmat(q).T @ [0.0, 0.0, -G], atol=1e-12)
    if roll == pitch == 0.0:
        np.testing.assert_allclose(f, [0.0, 0.0, -G], atol=1e-12)


def test_specific_force_in_a_turn_is_centripetal():
    # Forward at 1 m/s turning right at 0.5 rad/s: the centre is to starboard (+y, FRD).
    f = specific_force(quat_from_euler(0.0, 0.0, 0.0), [1.0, 0, 0, 0, 0, 0.5], np.zeros(6),
                       G)
    np.testing.assert_allclose(f, [0.0, 0.5, -G], atol=1e-12)


def test_imu_at_rest_measures_minus_g_down():
    suite = SensorSuite({'imu': dict.fromkeys((
        'roll_pitch_sigma', 'yaw_sigma', 'gyro_noise_density', 'gyro_bias_sigma',
        'gyro_bias_random_walk', 'accel_noise_density', 'accel_bias_sigma'), 0.0)}, seed=0)
    imu = of(run(suite, 0.1), 'imu')[-1]
    np.testing.assert_allclose(imu.specific_force, [0.0, 0.0, -G], atol=1e-12)
    np.testing.assert_allclose(imu.omega, 0.0, atol=0.0)
    np.testing.assert_allclose(imu.q, [1.0, 0.0, 0.0, 0.0], atol=1e-15)


def test_specific_force_matches_the_plant_by_finite_differences():
    # The world acceleration of the origin from the plant's own trajectory, central
    # differences over 1 ms, rotated into the body, minus gravity.
    plant = Plant(load_vehicle('bluerov2_heavy'), ideal_actuators=True,
                  x0=np.r_[0, 0, 3.0, quat_from_euler(0.1, -0.05, 0.3),
                           0.4, 0.1, -0.05, 0.05, 0.02, 0.3])
    tau = [20.0, -5.0, 8.0, 1.0, -2.0, 3.0]
    plant.step(0.5, tau=tau)

    def world_velocity():
        return quat_to_rotmat(plant.q) @ plant.nu[:3]

    h = 1e-3
    x_mid = plant.x
    nu_dot = plant.derivative(tau)[7:13]
    v0 = world_velocity()
    plant.step(h, tau=tau)
    v1 = world_velocity()
    plant.step(h, tau=tau)
    v2 = world_velocity()
    # Central difference at the middle state (after the first h step).
    a_world = (v2 - v0) / (2 * h)
    plant_mid = Plant(load_vehicle('bluerov2_heavy'), ideal_actuators=True, x0=x_mid)
    plant_mid.step(h, tau=tau)
    x_c = plant_mid.x
    nu_dot_c = plant_mid.derivative(tau)[7:13]
    expected = quat_to_rotmat(x_c[3:7]).T @ (a_world - [0.0, 0.0, G])
    f = specific_force(x_c[3:7], x_c[7:13], nu_dot_c, G)
    np.testing.assert_allclose(f, expected, atol=1e-4)   # O(h^2) difference error
    assert np.linalg.norm(nu_dot) > 0.1 and np.linalg.norm(v1) > 0.1  # it really moves


# ---------------------------------------------------------------------------- dropouts
def test_scheduled_window_stops_the_dvl_only():
    suite = SensorSuite({'dvl': {'dropouts': [[2.0, 3.0]]}}, seed=13)
    seen = []
    x = state()
    for k in range(int(4.0 / 0.02) + 1):
        t = k * 0.02
        suite.measure(t, x, np.zeros(6))
        seen.append((t, suite.status()['dvl'].in_dropout, suite.live['dvl'],
                     suite.status()['dvl'].reason))
    again = SensorSuite({'dvl': {'dropouts': [[2.0, 3.0]]}}, seed=13)
    dvl_t = [m.t for m in of(run(again, 4.0), 'dvl')]
    assert dvl_t and not any(2.0 <= t < 3.0 for t in dvl_t)
    assert any(t >= 3.0 for t in dvl_t) and any(t < 2.0 for t in dvl_t)
    for t, dropped, live, reason in seen:
        inside = 2.0 <= t + 1e-9 < 3.0
        assert dropped == inside and live == (not inside)
        assert reason == ('scheduled' if inside else '')
    assert suite.live['imu'] and suite.live['depth']


@pytest.mark.parametrize('x, reason', [
    (state(depth=0.1), 'surface'),
    (state(depth=29.99), 'altitude'),                    # 1 cm above the seabed at 30 m
    (state(depth=5.0), None),
    (state(depth=5.0, nu=(0.5, 0, 0, 0, 0, 1.2)), 'turn'),
    (state(depth=5.0, nu=(0.5, 0, 0, 0, 0, -1.2)), 'turn'),
])
def test_dvl_loses_bottom_lock(x, reason):
    suite = SensorSuite(None, seed=14)
    steps = run(suite, 2.0, x=x)
    st = suite.status()['dvl']
    if reason is None:
        assert len(of(steps, 'dvl')) == 17 and not st.in_dropout
    else:
        assert of(steps, 'dvl') == [] and st.reason == reason and st.dropped == 17
        assert not suite.live['dvl'] and len(of(steps, 'imu')) == 101


def test_dvl_beyond_max_altitude():
    suite = SensorSuite({'dvl': {'seabed_depth': 200.0}}, seed=15)
    assert of(run(suite, 1.0, x=state(depth=100.0)), 'dvl') == []
    assert suite.status()['dvl'].reason == 'altitude'


def test_random_dropouts_lose_the_configured_fraction():
    suite = SensorSuite({'depth': {'rate': 50.0, 'dropout_probability': 0.3}}, seed=16)
    n = len(of(run(suite, 40.0), 'depth'))
    # 2001 samples, binomial(0.3): mean 600 lost, sd 20.5; 5 sd either side.
    assert 1400.5 - 5 * 20.5 < n < 1400.5 + 5 * 20.5
    assert suite.status()['depth'].dropped == 2001 - n


def test_disabled_sensors_report_disabled():
    suite = SensorSuite({'position_fix': {'enabled': False}}, seed=0)
    assert suite.enabled == ('dvl', 'depth', 'imu')
    assert of(run(suite, 3.0), 'position_fix') == []
    st = suite.status()
    assert not st['position_fix'].enabled and not suite.live['position_fix']
    assert st['imu'].last_sample == pytest.approx(3.0)


# ---------------------------------------------------------------------------- config
def test_config_round_trips_and_accepts_flat_keys():
    cfg = SensorConfig({'dvl.dropouts': [10, 15, 20, 21.5], 'imu': {'rate': 200}})
    assert cfg.dvl.dropouts == ((10.0, 15.0), (20.0, 21.5)) and cfg.imu.rate == 200.0
    again = SensorConfig(cfg.as_dict())
    assert again.as_dict() == cfg.as_dict()


@pytest.mark.parametrize('config, match', [
    ({'imu': {'rate': 0.0}}, 'imu.rate: must be > 0'),
    ({'dvl': {'rate': -8.0}}, 'dvl.rate'),
    ({'depth': {'rate': float('nan')}}, 'depth.rate: must be finite'),
    ({'depth': {'rate': float('inf')}}, 'depth.rate'),
    ({'imu': {'rate': 'fast'}}, 'imu.rate: expected a number'),
    ({'imu': {'rate': True}}, 'imu.rate: expected a number'),
    ({'dvl': {'sigma': -0.01}}, 'dvl.sigma: must be >= 0'),
    ({'imu': {'gyro_noise_density': -1e-4}}, 'imu.gyro_noise_density'),
    ({'position_fix': {'sigma_horizontal': -1.0}}, 'position_fix.sigma_horizontal'),
    ({'position_fix': {'latency': -0.5}}, 'position_fix.latency'),
    ({'depth': {'dropout_probability': 1.0}}, 'depth.dropout_probability'),
    ({'dvl': {'dropouts': [[3.0, 2.0]]}}, 't0 < t1'),
    ({'dvl': {'dropouts': [1.0]}}, 'pairs'),
    ({'dvl': {'dropouts': [[1.0, 'a']]}}, 'finite times'),
    ({'dvl': {'dropouts': 'soon'}}, 'list of'),
    ({'dvl': {'dropouts': [[-1.0, 2.0]]}}, '0 <= t0'),
    ({'dvl': {'min_altitude': 60.0}}, 'dvl.min_altitude'),
    ({'dvl': {'enabled': 'yes'}}, 'dvl.enabled: expected true or false'),
    ({'sonar': {}}, "unknown sensor 'sonar'"),
    ({'imu': {'rates': 100.0}}, 'imu.rates: unknown field'),
    ({'imu': 5}, 'imu: expected a mapping'),
    ({'gravity': 0.0}, 'gravity'),
    ([1, 2], 'expected a dict'),
])
def test_bad_config_is_refused_with_the_field_named(config, match):
    with pytest.raises(SensorConfigError, match=match):
        SensorSuite(config, seed=0)


def test_fuzzed_config_is_accepted_or_refused_cleanly():
    # Random values of random types in every field: a SensorConfigError (a ValueError)
    # or a valid config, never another exception.
    rng = np.random.default_rng(17)
    pool = [0.0, -1.0, 1e-3, 5.0, 1e9, float('nan'), float('-inf'), True, 'x', None,
            [], [1.0, 2.0], [[0.0, 1.0]], {'a': 1}]
    refused = 0
    for _ in range(400):
        sensor = list(FIELDS)[rng.integers(len(FIELDS))]
        fields = FIELDS[sensor]
        cfg = {sensor: {fields[rng.integers(len(fields))].name: pool[rng.integers(len(pool))]
                        for _ in range(3)}}
        try:
            suite = SensorSuite(cfg, seed=0)
        except SensorConfigError:
            refused += 1
            continue
        for m in suite.measure(0.0, state(), np.zeros(6)):
            assert all(np.all(np.isfinite(v)) for v in vars(m).values() if v is not None)
    assert 50 < refused < 400   # both branches were exercised


def test_shipped_sensor_file_matches_the_defaults():
    # config/sensors_bluerov2.yaml restates the defaults with their sources: it must
    # stay a valid configuration and agree with the code (5 significant digits).
    from pathlib import Path

    import yaml
    path = Path(__file__).resolve().parent.parent / 'config' / 'sensors_bluerov2.yaml'
    params = yaml.safe_load(path.read_text())['/**/plant_simulator']['ros__parameters']
    sensors = dict(params['sensors'])
    assert sensors.pop('enabled') is True
    shipped = SensorConfig(sensors).as_dict()
    defaults = SensorConfig().as_dict()
    assert set(sensors) == set(FIELDS)
    for name in FIELDS:
        for key, value in defaults[name].items():
            if isinstance(value, float):
                assert shipped[name][key] == pytest.approx(value, rel=1e-4), (name, key)
            else:
                assert shipped[name][key] == value, (name, key)
