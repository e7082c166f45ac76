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
State containers shared by trajectories, controllers and metrics.

All quantities are in the core's conventions: world NED, body FRD, quaternion
``[w, x, y, z]`` rotating body vectors into the world frame.
"""

from dataclasses import dataclass, field

import math

import numpy as np

from uuv_smc.core.geometry.rotations import quat_angle


def _vec(value, n):
    arr = np.asarray(value, dtype=float).reshape(n)
    return arr


@dataclass
class DesiredState:
    """
    A desired motion of the body at one instant, expressed in the world frame.

    Attributes
    ----------
    p : ndarray, shape (3,)
        Desired position of the body origin in the world frame (m).
    q : ndarray, shape (4,)
        Desired attitude, unit quaternion ``[w, x, y, z]`` (body to world).
    v : ndarray, shape (3,)
        Desired linear velocity ``dp/dt`` in the world frame (m/s).
    w : ndarray, shape (3,)
        Desired angular velocity in the world frame (rad/s).
    a : ndarray, shape (3,)
        Desired linear acceleration in the world frame (m/s^2).
    alpha : ndarray, shape (3,)
        Desired angular acceleration in the world frame (rad/s^2).

    """

    p: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    v: np.ndarray = field(default_factory=lambda: np.zeros(3))
    w: np.ndarray = field(default_factory=lambda: np.zeros(3))
    a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    alpha: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        self.p = _vec(self.p, 3)
        self.q = _vec(self.q, 4)
        self.v = _vec(self.v, 3)
        self.w = _vec(self.w, 3)
        self.a = _vec(self.a, 3)
        self.alpha = _vec(self.alpha, 3)

    @classmethod
    def hold(cls, p, q):
        """Return a desired state that holds pose ``(p, q)`` with zero velocity."""
        return cls(p=np.array(p, dtype=float), q=np.array(q, dtype=float))


#: A new reference within these of the one in force continues it (rolling-horizon
#: republication, a replan from the current desired state): the controller keeps its
#: integral states. A larger jump starts a new reference and resets them.
CONTINUITY_POSITION_M = 0.01
CONTINUITY_ANGLE_RAD = math.radians(1.0)


def desired_distance(a, b):
    """
    Return how far apart two desired states are in pose.

    Parameters
    ----------
    a, b : DesiredState
        The two references.

    Returns
    -------
    position : float
        Distance between the desired positions (m).
    angle : float
        Rotation angle between the desired attitudes (rad, in [0, pi]; q and -q are the
        same attitude).

    """
    return float(math.dist(a.p, b.p)), float(quat_angle(a.q, b.q))


def continues(old, new):
    """
    Tell whether reference ``new`` continues ``old`` (both sampled at the same time).

    Parameters
    ----------
    old, new : DesiredState
        The reference in force and the new one, at the last control instant.

    Returns
    -------
    bool
        True if they are within :data:`CONTINUITY_POSITION_M` and
        :data:`CONTINUITY_ANGLE_RAD` of each other.

    """
    position, angle = desired_distance(old, new)
    return position <= CONTINUITY_POSITION_M and angle <= CONTINUITY_ANGLE_RAD


def reference_continues(old, trajectory, t):
    """
    Tell whether switching to ``trajectory`` at time ``t`` keeps the integral states.

    The one integral-reset rule of the controller node and of the offline replay: the
    integral states (the estimate of the current and buoyancy offsets) are kept when the
    new trajectory continues the reference in force (:func:`continues`) at the last
    control instant, and reset otherwise.

    Parameters
    ----------
    old : DesiredState or None
        The reference in force at ``t`` (None: there is none yet).
    trajectory : object
        The new trajectory, anything with ``sample(t) -> DesiredState``.
    t : float or None
        The last control instant (s); None before the first one.

    Returns
    -------
    bool
        True to keep the integral states, False to reset them.

    """
    if old is None or t is None:
        return False
    return continues(old, trajectory.sample(t))
