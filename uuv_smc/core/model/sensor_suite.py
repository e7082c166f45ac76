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
Seeded navigation sensors at their own rates: IMU/AHRS, DVL, pressure depth, USBL fix.

:class:`SensorSuite` turns the simulated state at each simulation step into the
measurements of :mod:`uuv_smc.core.model.measurements` (NED/FRD) that are due then::

    suite = SensorSuite({'dvl': {'dropouts': [[30.0, 35.0]]}}, seed=3)
    for each step t:   measurements = suite.measure(t, plant.x, plant.derivative()[7:13],
                                           plant.current_velocity)

Semantics (the contract of the ``plant_simulator`` sensor topics):

* Sample ``k`` of a sensor of rate ``f`` is due at ``k / f``; it is taken at the first
  step ``t >= k / f`` and describes that step's state (``t``). A sensor faster than the
  step rate gives one sample per step.
* A sample is delivered (returned, its ``arrival`` set) at the first step at or after
  ``t + latency``: with ``latency`` 0 at once, stamped ``t``; a ``position_fix`` (1 s
  by default) describes an earlier time than the step that returns it.
* One step's measurements come in the order ``dvl``, ``water_track``, ``depth``,
  ``position_fix``, ``imu``: the IMU sample is always last. ``water_track`` (the DVL's
  velocity through the water, ``v - R^T V_c``) is off unless enabled.
* Lost samples (``dropouts`` windows, random ``dropout_probability``, and the DVL's
  bottom lock: altitude above the seabed outside ``[min_altitude, max_altitude]``, depth
  below ``min_depth``, ``|r| > max_yaw_rate``; the water track: altitude below its
  ``min_altitude``, speed through the water beyond ``max_speed``) are not returned;
  :meth:`SensorSuite.status` says why. The noise of a lost sample is drawn all the same,
  so an outage does not shift the later draws.
* Each sensor has its own generators, keyed by the seed and the sensor's name: enabling
  or configuring one sensor never changes another's draws. Same seed, same inputs:
  bit-for-bit the same measurements.
* Covariances are honest: those of the white noise drawn (for the IMU attitude: of the
  world-frame error rotation vector ``delta`` in ``q_meas = exp(delta) * q``). The
  turn-on biases, the gyro bias random walk and the DVL scale error are not in them.
* The IMU sits at the body origin (no lever arm); its specific force is
  :func:`specific_force`.
"""

from dataclasses import dataclass
import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations import quat_multiply
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.model.measurements import DepthMeasurement
from uuv_smc.core.model.measurements import DvlMeasurement
from uuv_smc.core.model.measurements import ImuMeasurement
from uuv_smc.core.model.measurements import PositionFix
from uuv_smc.core.model.measurements import WaterTrackMeasurement
from uuv_smc.core.model.sensor_config import SensorConfig
from uuv_smc.core.model.sensor_config import SENSORS
from uuv_smc.core.model.sensor_config import UNKNOWN_VARIANCE

__all__ = ['SensorSuite', 'SensorStatus', 'SensorSuiteError', 'specific_force']

# Tolerance (in samples, and in seconds) of the due and arrival tests: step times come
# from integer nanoseconds, so k / f and t + latency are met within rounding.
_EPS = 1e-6
# Stable generator keys per sensor name (not the order of SENSORS, not enabled-ness).
_KEYS = {'imu': 1, 'dvl': 2, 'depth': 3, 'position_fix': 4, 'water_track': 5}


class SensorSuiteError(UuvSmcError):
    """A sensor-suite call got invalid input (state shape, non-finite value, time order)."""


@dataclass
class SensorStatus:
    """
    What one simulated sensor is doing (for ``/diagnostics``).

    Attributes
    ----------
    name : str
        ``imu``, ``dvl``, ``water_track``, ``depth`` or ``position_fix``.
    enabled : bool
        Simulated at all.
    rate : float
        Configured rate (Hz).
    last_sample : float or None
        ``t`` (time described) of the last measurement delivered; None before the first.
    in_dropout : bool
        True while samples are lost (a scheduled window, lost bottom lock, or the last
        due sample lost at random).
    reason : str
        ``''``, ``'scheduled'``, ``'random'``, or for the DVL ``'altitude'``, ``'surface'``,
        ``'turn'``, for the water track ``'altitude'``, ``'speed'``.
    delivered, dropped, pending : int
        Measurements returned so far, samples lost so far, samples taken but not
        delivered yet (latency).

    """

    name: str
    enabled: bool
    rate: float
    last_sample: float = None
    in_dropout: bool = False
    reason: str = ''
    delivered: int = 0
    dropped: int = 0
    pending: int = 0

    @property
    def live(self):
        """Return True if the sensor is enabled and not in a dropout."""
        return self.enabled and not self.in_dropout


def specific_force(q, nu, nu_dot, gravity):
    """
    Return what an accelerometer at the body origin measures, body FRD (m/s^2).

    ``f = R^T (a_n - g_n)`` with ``g_n = [0, 0, g]`` (NED) and the world acceleration of
    the origin ``a_n = d/dt (R v) = R (v_dot + omega x v)``, so
    ``f = v_dot + omega x v - R^T g_n``: ``[0, 0, -g]`` at rest and level.

    Parameters
    ----------
    q : array_like, shape (4,)
        Unit quaternion ``[w, x, y, z]`` body to NED.
    nu : array_like, shape (6,)
        Body velocity ``[u, v, w, p, q, r]``.
    nu_dot : array_like, shape (6,)
        Its time derivative (the plant's ``derivative()[7:13]``).
    gravity : float
        g (m/s^2).

    Returns
    -------
    ndarray, shape (3,)
        The specific force.

    """
    w, x, y, z = (float(v) for v in q)
    u, v, wz, p, q_, r = (float(a) for a in nu)
    g = float(gravity)
    # R^T [0, 0, g] = g * (third row of R), written out (Fossen eq. 2.72).
    return np.array([
        float(nu_dot[0]) + q_ * wz - r * v - g * 2.0 * (x * z - w * y),
        float(nu_dot[1]) + r * u - p * wz - g * 2.0 * (y * z + w * x),
        float(nu_dot[2]) + p * v - q_ * u - g * (1.0 - 2.0 * (x * x + y * y)),
    ])


def _exp_quat(delta):
    """Return the unit quaternion of the rotation vector ``delta`` (3,)."""
    angle = float(np.linalg.norm(delta))
    if angle < 1e-15:
        return np.array([1.0, 0.0, 0.0, 0.0])
    s = math.sin(0.5 * angle) / angle
    return np.array([math.cos(0.5 * angle), delta[0] * s, delta[1] * s, delta[2] * s])


class _Sensor:
    """Timing, dropouts, latency queue and status shared by the sensors."""

    name = ''

    def __init__(self, config):
        self.s = config.settings(self.name)
        self.gravity = config.gravity
        self.rate = self.s.rate

    def reset(self, seed):
        key = _KEYS[self.name]
        self.noise_rng = np.random.default_rng(np.random.SeedSequence(seed,
                                                                      spawn_key=(key, 0)))
        self.event_rng = np.random.default_rng(np.random.SeedSequence(seed,
                                                                      spawn_key=(key, 1)))
        self.k_next = 0
        self.queue = []
        self.status = SensorStatus(self.name, True, self.rate)
        self.random_loss = False
        self.last_t = None
        self.reset_state()

    def reset_state(self):
        """Draw the per-run errors (biases) of the sensor; none by default."""

    def lock_lost(self, t, x, v_c):
        """Return why the sensor cannot measure in state ``x`` ('' if it can)."""
        return ''

    def scheduled(self, t):
        return any(t0 - 1e-9 <= t < t1 - 1e-9 for t0, t1 in self.s.dropouts)

    def step(self, t, x, nu_dot, v_c, out):
        condition = 'scheduled' if self.scheduled(t) else self.lock_lost(t, x, v_c)
        if t * self.rate >= self.k_next - _EPS:
            self.k_next = math.floor(t * self.rate + _EPS) + 1
            meas = self.sample(t, x, nu_dot, v_c)
            self.last_t = t
            p_loss = self.s.dropout_probability
            self.random_loss = bool(p_loss > 0.0 and self.event_rng.random() < p_loss)
            if condition or self.random_loss:
                self.status.dropped += 1
            else:
                self.queue.append(meas)
        status = self.status
        status.reason = condition or ('random' if self.random_loss else '')
        status.in_dropout = bool(status.reason)
        latency = self.s.latency
        while self.queue and self.queue[0].t + latency <= t + _EPS:
            meas = self.queue.pop(0)
            meas.arrival = t
            out.append(meas)
            status.delivered += 1
            status.last_sample = meas.t
        status.pending = len(self.queue)


class _Imu(_Sensor):
    name = 'imu'

    def reset_state(self):
        s = self.s
        self.sigma_gyro = s.gyro_noise_density * math.sqrt(self.rate)
        self.sigma_accel = s.accel_noise_density * math.sqrt(self.rate)
        n = self.noise_rng.standard_normal(6)
        self.gyro_bias = s.gyro_bias_sigma * n[:3]
        self.accel_bias = s.accel_bias_sigma * n[3:]
        self.cov_q = np.diag([s.roll_pitch_sigma ** 2, s.roll_pitch_sigma ** 2,
                              s.yaw_sigma ** 2])
        self.cov_omega = np.eye(3) * self.sigma_gyro ** 2
        self.cov_f = np.eye(3) * self.sigma_accel ** 2

    def sample(self, t, x, nu_dot, v_c):
        s = self.s
        n = self.noise_rng.standard_normal(12)
        dt = 0.0 if self.last_t is None else t - self.last_t
        self.gyro_bias = self.gyro_bias + s.gyro_bias_random_walk * math.sqrt(dt) * n[9:12]
        q = x[3:7]
        delta = np.array([s.roll_pitch_sigma * n[0], s.roll_pitch_sigma * n[1],
                          s.yaw_sigma * n[2]])
        q_meas = quat_multiply(_exp_quat(delta), q)
        if q_meas[0] < 0.0:
            q_meas = -q_meas
        omega = x[10:13] + self.gyro_bias + self.sigma_gyro * n[3:6]
        force = (specific_force(q, x[7:13], nu_dot, self.gravity) + self.accel_bias
                 + self.sigma_accel * n[6:9])
        return ImuMeasurement(t=t, q=q_meas, omega=omega, specific_force=force,
                              cov_q=self.cov_q.copy(), cov_omega=self.cov_omega.copy(),
                              cov_f=self.cov_f.copy())


class _Dvl(_Sensor):
    name = 'dvl'

    def reset_state(self):
        n = self.noise_rng.standard_normal(4)
        self.scale = 1.0 + self.s.scale_sigma * n[0]
        self.bias = self.s.bias_sigma * n[1:4]
        self.cov = np.eye(3) * self.s.sigma ** 2

    def lock_lost(self, t, x, v_c):
        s = self.s
        depth = float(x[2])
        altitude = s.seabed_depth - depth
        if depth < s.min_depth:
            return 'surface'
        if not s.min_altitude <= altitude <= s.max_altitude:
            return 'altitude'
        if abs(float(x[12])) > s.max_yaw_rate:
            return 'turn'
        return ''

    def sample(self, t, x, nu_dot, v_c):
        n = self.noise_rng.standard_normal(3)
        v = self.scale * x[7:10] + self.bias + self.s.sigma * n
        return DvlMeasurement(t=t, v=v, cov=self.cov.copy())


class _WaterTrack(_Sensor):
    name = 'water_track'

    def __init__(self, config):
        super().__init__(config)
        self.seabed_depth = config.dvl.seabed_depth     # the scenario's seabed

    def reset_state(self):
        self.cov = np.eye(3) * self.s.sigma ** 2

    @staticmethod
    def _through_water(x, v_c):
        return x[7:10] - quat_to_rotmat(x[3:7]).T @ v_c

    def lock_lost(self, t, x, v_c):
        if self.seabed_depth - float(x[2]) < self.s.min_altitude:
            return 'altitude'
        if float(np.linalg.norm(self._through_water(x, v_c))) > self.s.max_speed:
            return 'speed'
        return ''

    def sample(self, t, x, nu_dot, v_c):
        n = self.noise_rng.standard_normal(3)
        v = self._through_water(x, v_c) + self.s.sigma * n
        return WaterTrackMeasurement(t=t, v=v, cov=self.cov.copy())


class _Depth(_Sensor):
    name = 'depth'

    def reset_state(self):
        self.bias = self.s.bias_sigma * float(self.noise_rng.standard_normal())

    def sample(self, t, x, nu_dot, v_c):
        z = float(x[2]) + self.bias + self.s.sigma * float(self.noise_rng.standard_normal())
        return DepthMeasurement(t=t, z=z, var=self.s.sigma ** 2)


class _PositionFix(_Sensor):
    name = 'position_fix'

    def reset_state(self):
        s = self.s
        var_z = UNKNOWN_VARIANCE if s.horizontal_only else s.sigma_vertical ** 2
        self.cov = np.diag([s.sigma_horizontal ** 2, s.sigma_horizontal ** 2, var_z])

    def sample(self, t, x, nu_dot, v_c):
        s = self.s
        n = self.noise_rng.standard_normal(3)
        p = x[0:3] + np.array([s.sigma_horizontal * n[0], s.sigma_horizontal * n[1],
                               s.sigma_vertical * n[2]])
        if s.horizontal_only:
            p[2] = 0.0
        return PositionFix(t=t, p=p, cov=self.cov.copy())


_CLASSES = {'imu': _Imu, 'dvl': _Dvl, 'depth': _Depth, 'position_fix': _PositionFix,
            'water_track': _WaterTrack}


class SensorSuite:
    """
    The enabled sensors of a :class:`~uuv_smc.core.model.sensor_config.SensorConfig`.

    Parameters
    ----------
    config : SensorConfig or dict or None
        The configuration (a dict is validated by :class:`SensorConfig`; None: every
        default: the four sensors of the contract on, ``water_track`` off).
    seed : int or None
        Seed of every generator (None: fresh entropy, not reproducible).

    Raises
    ------
    uuv_smc.core.errors.SensorConfigError
        If ``config`` is invalid.

    """

    def __init__(self, config=None, seed=None):
        self.config = config if isinstance(config, SensorConfig) else SensorConfig(config)
        self._sensors = [_CLASSES[name](self.config) for name in SENSORS
                         if self.config.settings(name).enabled]
        self.reset(seed)

    @property
    def seed(self):
        """Return the seed in force."""
        return self._seed

    @property
    def enabled(self):
        """Return the names of the simulated sensors, in the order of one step's output."""
        return tuple(s.name for s in self._sensors)

    def reset(self, seed=None):
        """
        Restart every sensor: no sample taken yet, biases drawn anew, generators re-seeded.

        Parameters
        ----------
        seed : int or None
            The new seed; None keeps the seed in force (so ``reset()`` replays a run).

        """
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise SensorSuiteError(f'seed: expected a non-negative integer, got {seed!r}')
            seed = int(seed)
        elif hasattr(self, '_seed'):
            seed = self._seed
        self._seed = seed
        self._t = None
        for sensor in self._sensors:
            sensor.reset(seed)

    def measure(self, t, x, nu_dot, current=None):
        """
        Take the samples due at step time ``t``; return the measurements delivered now.

        Parameters
        ----------
        t : float
            Step time (s), not before the previous call's.
        x : array_like, shape (13,)
            True plant state ``[p (NED), q (body to NED, [w, x, y, z]), nu (body FRD)]``.
        nu_dot : array_like, shape (6,)
            True body acceleration (``Plant.derivative()[7:13]``).
        current : array_like, shape (3,), optional
            The current at the vehicle, world NED (m/s; ``Plant.current_velocity``): what
            the water track measures against. Default: still water.

        Returns
        -------
        list
            :class:`ImuMeasurement`, :class:`DvlMeasurement`,
            :class:`WaterTrackMeasurement`, :class:`DepthMeasurement`,
            :class:`PositionFix`, in the order ``dvl, water_track, depth, position_fix,
            imu`` (the IMU sample last); each with ``arrival = t``.

        Raises
        ------
        SensorSuiteError
            Non-finite or misshapen input, a zero quaternion, or ``t`` before the
            previous call's.

        """
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise SensorSuiteError(f't: expected a number, got {t!r}') from None
        if not math.isfinite(t):
            raise SensorSuiteError(f't: must be finite, got {t!r}')
        if self._t is not None and t < self._t - 1e-12:
            raise SensorSuiteError(f't: {t:.9g} s is before the previous step '
                                   f'{self._t:.9g} s')
        x = np.array(x, dtype=float).reshape(-1)
        nu_dot = np.array(nu_dot, dtype=float).reshape(-1)
        if x.shape != (13,) or not np.all(np.isfinite(x)):
            raise SensorSuiteError(f'x: expected 13 finite values [p, q, nu], got shape '
                                   f'{x.shape}')
        if nu_dot.shape != (6,) or not np.all(np.isfinite(nu_dot)):
            raise SensorSuiteError(f'nu_dot: expected 6 finite values, got shape '
                                   f'{nu_dot.shape}')
        v_c = np.zeros(3) if current is None else np.array(current, dtype=float).reshape(-1)
        if v_c.shape != (3,) or not np.all(np.isfinite(v_c)):
            raise SensorSuiteError(f'current: expected 3 finite values, got shape '
                                   f'{v_c.shape}')
        norm = float(np.linalg.norm(x[3:7]))
        if norm < 1e-9:
            raise SensorSuiteError('x: the quaternion x[3:7] is zero')
        x[3:7] /= norm
        self._t = t
        out = []
        for sensor in self._sensors:
            sensor.step(t, x, nu_dot, v_c, out)
        return out

    def status(self):
        """Return ``{name: SensorStatus}`` of every sensor (disabled ones included)."""
        by_name = {s.name: s.status for s in self._sensors}
        return {name: by_name.get(name, SensorStatus(name, False,
                                                     self.config.settings(name).rate))
                for name in SENSORS}

    @property
    def live(self):
        """Return ``{name: bool}``: enabled and not in a dropout, per sensor."""
        return {name: st.live for name, st in self.status().items()}
