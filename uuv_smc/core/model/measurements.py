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
Sensor measurements as the navigation sensors deliver them (NED/FRD, SI units).

The one interface between the simulated sensors (:mod:`uuv_smc.core.model`, the
``plant_simulator`` node's ``sensors.*``), the ROS messages (``imu``, ``dvl``, ``depth``,
``position_fix`` and the optional ``water_track``) and the state estimator
(:mod:`uuv_smc.core.estimation`). Every measurement carries ``t``, the time it
describes (s): the message stamp. A late measurement (a USBL fix) arrives after ``t``;
``arrival`` says when (``t`` if on time).

Frames: world NED, body FRD, as in the rest of the core; the conversion to REP-103
ENU/FLU happens at the ROS boundary. Covariances are the sensor's honest ones: the
noise the simulator draws, or what a real instrument's driver reports.
"""

from dataclasses import dataclass
from dataclasses import field

import numpy as np

__all__ = ['ImuMeasurement', 'DvlMeasurement', 'WaterTrackMeasurement', 'DepthMeasurement',
           'PositionFix', 'MEASUREMENT_TYPES']


def _arr(x, shape):
    a = np.array(x, dtype=float)
    if a.shape != shape:
        raise ValueError(f'expected shape {shape}, got {a.shape}')
    return a


@dataclass
class ImuMeasurement:
    """
    An IMU/AHRS sample: attitude, angular rate and specific force (body FRD).

    Attributes
    ----------
    t : float
        Time described (s).
    q : ndarray, shape (4,)
        Attitude ``[w, x, y, z]`` body to NED (the AHRS solution).
    omega : ndarray, shape (3,)
        Angular velocity of the body, body frame (rad/s), bias included.
    specific_force : ndarray, shape (3,)
        ``f = R^T (a - g_n)`` with ``g_n = [0, 0, g]``, body frame (m/s^2): what an
        accelerometer measures (at rest and level: ``[0, 0, -g]``).
    cov_q, cov_omega, cov_f : ndarray, shape (3, 3)
        Covariances: of the attitude error rotation vector (rad^2), of ``omega``
        ((rad/s)^2) and of ``specific_force`` ((m/s^2)^2).
    arrival : float or None
        When it was delivered (s); ``None``: at ``t``.

    """

    t: float
    q: np.ndarray
    omega: np.ndarray
    specific_force: np.ndarray
    cov_q: np.ndarray = field(default_factory=lambda: np.eye(3) * 1e-4)
    cov_omega: np.ndarray = field(default_factory=lambda: np.eye(3) * 1e-6)
    cov_f: np.ndarray = field(default_factory=lambda: np.eye(3) * 1e-3)
    arrival: float = None


@dataclass
class DvlMeasurement:
    """
    A DVL bottom-track velocity: body-frame linear velocity over ground (m/s).

    Attributes
    ----------
    t : float
        Time described (s).
    v : ndarray, shape (3,)
        Body linear velocity relative to the ground (m/s), body FRD.
    cov : ndarray, shape (3, 3)
        Its covariance ((m/s)^2).
    arrival : float or None
        When it was delivered (s); ``None``: at ``t``.

    """

    t: float
    v: np.ndarray
    cov: np.ndarray
    arrival: float = None


@dataclass
class WaterTrackMeasurement:
    """
    A DVL water-track velocity: body-frame linear velocity relative to the water (m/s).

    A DVL in water-tracking mode ranges on the scatterers of a water layer a few metres
    below it instead of the seabed: it measures ``v_r = v - R^T V_c``, the velocity through
    the water (Fossen 2021 eq. 10.1, the current ``V_c`` taken uniform over the layer).
    The fields are those of :class:`DvlMeasurement` (``t``, ``v`` body FRD, ``cov``,
    ``arrival``), with ``v`` through the water instead of over ground; a separate type, so
    that nothing fuses it as a bottom-track sample.
    """

    t: float
    v: np.ndarray
    cov: np.ndarray
    arrival: float = None


@dataclass
class DepthMeasurement:
    """
    A pressure depth: the NED ``z`` of the body origin (m, positive down).

    Attributes
    ----------
    t : float
        Time described (s).
    z : float
        Depth (m).
    var : float
        Its variance (m^2).
    arrival : float or None
        When it was delivered (s); ``None``: at ``t``.

    """

    t: float
    z: float
    var: float
    arrival: float = None


@dataclass
class PositionFix:
    """
    An acoustic (USBL-like) position fix of the body origin, world NED (m).

    Attributes
    ----------
    t : float
        Time the fix describes (s): earlier than its arrival.
    p : ndarray, shape (3,)
        Position (m); a horizontal-only fix has a huge ``cov[2, 2]``.
    cov : ndarray, shape (3, 3)
        Its covariance (m^2).
    arrival : float or None
        When it was delivered (s); ``None``: at ``t``.

    """

    t: float
    p: np.ndarray
    cov: np.ndarray
    arrival: float = None


#: The sensor names (topics ``imu``, ``dvl``, ``depth``, ``position_fix`` of the contract,
#: and the optional ``water_track``) and their measurement types.
MEASUREMENT_TYPES = {'imu': ImuMeasurement, 'dvl': DvlMeasurement,
                     'water_track': WaterTrackMeasurement, 'depth': DepthMeasurement,
                     'position_fix': PositionFix}
