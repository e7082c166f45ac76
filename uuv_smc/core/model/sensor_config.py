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
The configuration of the simulated navigation sensors: fields, defaults and validation.

:data:`FIELDS` is the one list of every sensor setting (name, default, range, unit,
meaning): :class:`SensorConfig` validates against it and the ``plant_simulator`` node
declares its ``sensors.<sensor>.<field>`` parameters from it, so the two never disagree.

Defaults and their sources (a figure marked *typical* is not from a datasheet but a
usual value for that class of instrument; datasheet figures are named):

``imu`` -- MEMS IMU/AHRS of the Xsens MTi-1 series class. Datasheet (MTi-1 series):
    gyroscope noise density 0.007 deg/s/sqrt(Hz), in-run bias stability 10 deg/h;
    accelerometer noise density 120 ug/sqrt(Hz), in-run bias stability 0.03 mg. The
    turn-on gyro and accelerometer bias spreads are set to those in-run figures and the
    gyro bias random walk to 2e-6 rad/s/sqrt(s) (it drifts by about the in-run stability
    in 10 min): *typical*. AHRS attitude noise 0.5 deg roll/pitch, 1 deg heading with a
    magnetometer calibrated on the vehicle: *typical*. 100 Hz: the low end of 100-400 Hz.
``dvl`` -- Water Linked DVL A50. Product specification: bottom lock from 0.05 m to 50 m
    altitude, long-term accuracy +- 0.1 cm/s (``bias_sigma`` models it; 0 by default);
    Water Linked's range-mode documentation: 7-8 Hz update in the 7.7-36 m altitude mode
    (8 Hz here), 2-15 Hz over all modes. Per-ping noise 0.01 m/s, loss of bottom
    lock closer than 0.3 m below the surface and beyond 1 rad/s of yaw rate: *typical*.
    The flat seabed at 30 m depth is a scenario choice.
``water_track`` -- the DVL's water-tracking mode, off by default: the velocity through
    the water, from the scatterers of a layer about 1.5-4.5 m below the DVL, valid when
    the seabed is farther than 4.5 m (``min_altitude``), 2 Hz, at most 7.5 m/s (Water
    Linked's DVL A50 documentation, "Water Tracking"; on the A50 it is a mode instead of
    bottom tracking, a Teledyne Pathfinder interleaves water-track pings with the
    bottom-track ones, Pathfinder DVL Guide, "Water Tracking"). Noise 0.02 m/s per axis
    (a water layer scatters less than the seabed): *typical*. The seabed is ``dvl``'s
    ``seabed_depth``.
``depth`` -- Blue Robotics Bar30 (TE MS5837-30BA). Datasheet: 0.2 mbar resolution, i.e.
    2 mm of water depth. Noise 0.01 m (resolution plus the pressure fluctuations of a
    moving vehicle) and 20 Hz: *typical*.
``position_fix`` -- USBL of the Water Linked Underwater GPS / Evologics class: 1 Hz,
    horizontal sigma 0.5 m at tens of metres of range, 1 s late (acoustic travel and
    processing), horizontal only: all *typical*.

Noise models: white Gaussian per sample; the IMU's per-sample sigmas are the noise
densities times ``sqrt(rate)``. Biases (turn-on, random walk, DVL scale) are not white:
they are left out of the reported covariance, which is that of the white noise drawn.
"""

import math

from uuv_smc.core.errors import SensorConfigError

__all__ = ['SENSORS', 'FIELDS', 'GRAVITY_FIELD', 'SensorConfig', 'SensorSettings', 'Field',
           'UNKNOWN_VARIANCE']

#: The sensors, in the order their measurements of one step are returned (``imu`` last).
SENSORS = ('dvl', 'water_track', 'depth', 'position_fix', 'imu')

#: Variance reported for a component a sensor does not measure (``depth`` x, y, the
#: orientation of ``depth`` and ``position_fix``, the z of a horizontal-only fix).
UNKNOWN_VARIANCE = 1e6

_DEG = math.pi / 180.0
_G0 = 9.80665


class Field:
    """
    One sensor setting: name, default, kind, inclusive range, unit and meaning.

    Parameters
    ----------
    name : str
        Key inside the sensor's section (``rate``).
    default : object
        Default value.
    kind : str
        ``'bool'``, ``'float'`` or ``'windows'`` (a list of ``[t0, t1]`` time windows).
    lo, hi : float, optional
        Inclusive bounds of a float (``None``: unbounded on that side).
    text : str
        Meaning with the unit, for error messages and parameter descriptions.
    lo_open : bool
        The lower bound is exclusive (a rate must be > 0).

    """

    __slots__ = ('name', 'default', 'kind', 'lo', 'hi', 'text', 'lo_open')

    def __init__(self, name, default, kind, text, lo=None, hi=None, lo_open=False):
        self.name = name
        self.default = default
        self.kind = kind
        self.lo = lo
        self.hi = hi
        self.text = text
        self.lo_open = lo_open


def _common(rate, latency, rate_text, enabled=True):
    return [
        Field('enabled', enabled, 'bool', 'simulate this sensor'),
        Field('rate', rate, 'float', f'sample rate (Hz); {rate_text}; at most one sample '
              'per simulation step', lo=0.0, hi=10000.0, lo_open=True),
        Field('latency', latency, 'float', 'delay between the time a sample describes '
              '(its stamp) and its delivery (s)', lo=0.0, hi=60.0),
        Field('dropout_probability', 0.0, 'float', 'probability that a sample is lost '
              '(independent per sample)', lo=0.0, hi=0.99),
        Field('dropouts', [], 'windows', 'scheduled outages: no sample describing a time '
              't with t0 <= t < t1 (s of plant time), as [[t0, t1], ...] or flat '
              '[t0, t1, t0, t1, ...]'),
    ]


#: Every setting per sensor, plus the top-level ``gravity``.
FIELDS = {
    'imu': _common(100.0, 0.0, 'Xsens MTi-1 / VectorNav VN-100 class: 100-400 Hz') + [
        Field('roll_pitch_sigma', 0.5 * _DEG, 'float', 'AHRS attitude noise about the '
              'world north and east axes (rad; typical 0.5 deg)', lo=0.0, hi=1.0),
        Field('yaw_sigma', 1.0 * _DEG, 'float', 'AHRS heading noise about world down '
              '(rad; typical 1 deg)', lo=0.0, hi=1.0),
        Field('gyro_noise_density', 0.007 * _DEG, 'float', 'gyroscope white noise '
              'density (rad/s/sqrt(Hz); MTi-1 datasheet 0.007 deg/s/sqrt(Hz))',
              lo=0.0, hi=1.0),
        Field('gyro_bias_sigma', 10.0 * _DEG / 3600.0, 'float', 'spread of the turn-on '
              'gyro bias per axis (rad/s; MTi-1 in-run bias stability 10 deg/h)',
              lo=0.0, hi=1.0),
        Field('gyro_bias_random_walk', 2e-6, 'float', 'gyro bias random walk '
              '(rad/s/sqrt(s); typical)', lo=0.0, hi=1.0),
        Field('accel_noise_density', 120e-6 * _G0, 'float', 'accelerometer white noise '
              'density (m/s^2/sqrt(Hz); MTi-1 datasheet 120 ug/sqrt(Hz))', lo=0.0, hi=10.0),
        Field('accel_bias_sigma', 0.03e-3 * _G0, 'float', 'spread of the constant '
              'accelerometer bias per axis (m/s^2; MTi-1 in-run bias stability 0.03 mg)',
              lo=0.0, hi=10.0),
    ],
    'dvl': _common(8.0, 0.0, 'Water Linked DVL A50: 2-15 Hz by altitude') + [
        Field('sigma', 0.01, 'float', 'white velocity noise per body axis (m/s; typical)',
              lo=0.0, hi=10.0),
        Field('bias_sigma', 0.0, 'float', 'spread of a constant velocity bias per axis '
              '(m/s; A50 long-term accuracy 0.001)', lo=0.0, hi=10.0),
        Field('scale_sigma', 0.0, 'float', 'spread of a constant scale factor error '
              '(relative)', lo=0.0, hi=0.5),
        Field('seabed_depth', 30.0, 'float', 'depth of the flat seabed (m, positive '
              'down); altitude = seabed_depth - depth', lo=0.0, hi=12000.0),
        Field('min_altitude', 0.05, 'float', 'no bottom lock closer to the seabed (m; '
              'A50 datasheet 0.05)', lo=0.0, hi=1000.0),
        Field('max_altitude', 50.0, 'float', 'no bottom lock farther from the seabed '
              '(m; A50 datasheet 50)', lo=0.0, hi=12000.0, lo_open=True),
        Field('min_depth', 0.3, 'float', 'no bottom lock closer to the surface (m; '
              'typical)', lo=0.0, hi=1000.0),
        Field('max_yaw_rate', 1.0, 'float', 'no bottom lock in turns faster than this '
              '|yaw rate| (rad/s; typical)', lo=0.0, hi=100.0, lo_open=True),
    ],
    'water_track': _common(2.0, 0.0, 'Water Linked DVL A50 water tracking: 2 Hz',
                           enabled=False) + [
        Field('sigma', 0.02, 'float', 'white noise of the velocity through the water per '
              'body axis (m/s; typical)', lo=0.0, hi=10.0),
        Field('min_altitude', 4.5, 'float', 'no water track closer to the seabed (m; the '
              "layer 1.5-4.5 m below the DVL, Water Linked's documentation); the seabed "
              'is dvl.seabed_depth', lo=0.0, hi=12000.0),
        Field('max_speed', 7.5, 'float', 'no water track beyond this speed through the '
              "water (m/s; Water Linked's documentation 7.5)", lo=0.0, hi=100.0,
              lo_open=True),
    ],
    'depth': _common(20.0, 0.0, 'Blue Robotics Bar30 (MS5837-30BA): 10-50 Hz') + [
        Field('sigma', 0.01, 'float', 'white depth noise (m; typical, datasheet '
              'resolution 2 mm)', lo=0.0, hi=100.0),
        Field('bias_sigma', 0.0, 'float', 'spread of a constant depth offset (m; '
              'surface pressure calibration)', lo=0.0, hi=100.0),
    ],
    'position_fix': _common(1.0, 1.0, 'USBL (Water Linked Underwater GPS / Evologics '
                                      'class): 0.5-1 Hz, 0.5-2 s late') + [
        Field('sigma_horizontal', 0.5, 'float', 'white noise of north and east (m; '
              'typical)', lo=0.0, hi=1000.0),
        Field('sigma_vertical', 1.0, 'float', 'white noise of the depth (m; typical), '
              'used when horizontal_only is false', lo=0.0, hi=1000.0),
        Field('horizontal_only', True, 'bool', 'report north and east only: depth 0 '
              'with the unknown variance 1e6'),
    ],
}
GRAVITY_FIELD = Field('gravity', _G0, 'float', 'gravity in the specific force (m/s^2; '
                      "the vehicle file's g in plant_simulator)", lo=0.1, hi=100.0)


def _float(value, where, field):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SensorConfigError(f'{where}: expected a number, got {value!r}')
    x = float(value)
    if not math.isfinite(x):
        raise SensorConfigError(f'{where}: must be finite, got {value!r}')
    lo, hi = field.lo, field.hi
    if lo is not None and (x < lo or (field.lo_open and x == lo)):
        rel = '>' if field.lo_open else '>='
        raise SensorConfigError(f'{where}: must be {rel} {lo:g}, got {x:g} ({field.text})')
    if hi is not None and x > hi:
        raise SensorConfigError(f'{where}: must be <= {hi:g}, got {x:g} ({field.text})')
    return x


def _bool(value, where):
    if isinstance(value, bool):
        return value
    raise SensorConfigError(f'{where}: expected true or false, got {value!r}')


def _windows(value, where):
    if value is None:
        return ()
    if isinstance(value, (str, bytes)) or not hasattr(value, '__iter__'):
        raise SensorConfigError(f'{where}: expected a list of [t0, t1] windows, got '
                                f'{value!r}')
    items = list(value.tolist() if hasattr(value, 'tolist') else value)
    if items and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        if len(items) % 2:
            raise SensorConfigError(f'{where}: a flat list needs pairs t0, t1, got '
                                    f'{len(items)} values')
        items = [items[i:i + 2] for i in range(0, len(items), 2)]
    windows = []
    for item in items:
        try:
            t0, t1 = item
        except (TypeError, ValueError):
            raise SensorConfigError(f'{where}: {item!r} is not a [t0, t1] window') from None
        pair = []
        for v in (t0, t1):
            if isinstance(v, bool) or not isinstance(v, (int, float)) \
                    or not math.isfinite(float(v)):
                raise SensorConfigError(f'{where}: window {item!r} needs finite times')
            pair.append(float(v))
        if not 0.0 <= pair[0] < pair[1]:
            raise SensorConfigError(f'{where}: window {item!r} needs 0 <= t0 < t1')
        windows.append(tuple(pair))
    return tuple(sorted(windows))


class SensorSettings:
    """
    The validated settings of one sensor, as attributes named like :data:`FIELDS`.

    ``dropouts`` is a sorted tuple of ``(t0, t1)``.
    """

    def __init__(self, name, values):
        self.name = name
        for key, value in values.items():
            setattr(self, key, value)
        self._keys = tuple(values)

    def as_dict(self):
        """Return the settings as a plain dict (windows as lists)."""
        out = {k: getattr(self, k) for k in self._keys}
        out['dropouts'] = [list(w) for w in out['dropouts']]
        return out

    def __repr__(self):
        return f'SensorSettings({self.name!r}, {self.as_dict()!r})'


class SensorConfig:
    """
    Validated sensor configuration: the defaults of :data:`FIELDS` updated by a dict.

    Parameters
    ----------
    config : dict, optional
        ``{'imu': {'rate': 200.0, ...}, 'dvl': {...}, 'gravity': 9.81}``; flat dotted
        keys (``'dvl.dropouts'``) are accepted too. Missing fields keep their default.

    Attributes
    ----------
    imu, dvl, water_track, depth, position_fix : SensorSettings
        The settings per sensor.
    gravity : float
        Gravity (m/s^2) in the specific force.

    Raises
    ------
    SensorConfigError
        For an unknown sensor or field, a wrong type, a value out of its range (negative
        sigma, zero rate, ...), a malformed dropout window, or a DVL with
        ``min_altitude >= max_altitude``; the message names the field.

    """

    def __init__(self, config=None):
        if config is None:
            config = {}
        if not isinstance(config, dict):
            raise SensorConfigError(f'sensor config: expected a dict, got {config!r}')
        nested = {}
        for key, value in config.items():
            if not isinstance(key, str):
                raise SensorConfigError(f'sensor config: key {key!r} is not a string')
            if '.' in key:
                head, _, tail = key.partition('.')
                nested.setdefault(head, {})[tail] = value
            elif isinstance(value, dict):
                nested.setdefault(key, {}).update(value)
            else:
                nested[key] = value
        unknown = sorted(set(nested) - set(FIELDS) - {'gravity'})
        if unknown:
            raise SensorConfigError(
                f'sensor config: unknown sensor {unknown[0]!r} (known: '
                f'{", ".join(FIELDS)}, gravity)')
        self.gravity = _float(nested.get('gravity', GRAVITY_FIELD.default), 'gravity',
                              GRAVITY_FIELD)
        for sensor, fields in FIELDS.items():
            given = nested.get(sensor, {})
            if not isinstance(given, dict):
                raise SensorConfigError(f'{sensor}: expected a mapping, got {given!r}')
            names = {f.name for f in fields}
            bad = sorted(set(given) - names)
            if bad:
                raise SensorConfigError(f'{sensor}.{bad[0]}: unknown field (known: '
                                        f'{", ".join(sorted(names))})')
            values = {}
            for field in fields:
                where = f'{sensor}.{field.name}'
                value = given.get(field.name, field.default)
                if field.kind == 'bool':
                    values[field.name] = _bool(value, where)
                elif field.kind == 'windows':
                    values[field.name] = _windows(value, where)
                else:
                    values[field.name] = _float(value, where, field)
            setattr(self, sensor, SensorSettings(sensor, values))
        if self.dvl.min_altitude >= self.dvl.max_altitude:
            raise SensorConfigError(
                f'dvl.min_altitude: {self.dvl.min_altitude:g} m must be below '
                f'dvl.max_altitude {self.dvl.max_altitude:g} m')

    def settings(self, sensor):
        """Return the :class:`SensorSettings` of ``sensor``."""
        if sensor not in FIELDS:
            raise SensorConfigError(f'unknown sensor {sensor!r}')
        return getattr(self, sensor)

    def as_dict(self):
        """Return the whole configuration as a nested plain dict (round-trips)."""
        out = {s: getattr(self, s).as_dict() for s in FIELDS}
        out['gravity'] = self.gravity
        return out
