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
Reference trajectories: patterns and waypoint plans, smooth and within limits.

Every trajectory is a deterministic function of absolute time ``t`` (s) that returns a
:class:`~uuv_smc.core.geometry.state.DesiredState` in the world NED frame.

Method
------
*Translation* is a chain of quintic polynomial segments in time. Segment ``k`` joins the
boundary states ``(p, v, a)`` of its two knots exactly (the quintic Hermite interpolant,
Biagiotti & Melchiorri 2008, sec. 2.1.6), so position, velocity and acceleration are
continuous (C2) at every knot by construction. Waypoints are knots: the path passes
*through* every waypoint (tolerance 0 up to rounding), with the knot velocity along the
bisector of the incoming and outgoing directions, its magnitude reduced with the turning
angle, and zero knot acceleration. The last knot is at rest.

*Time scaling*: the duration of every segment is the smallest one (searched on a
geometric grid, refined by bisection, vectorised over all segments) for which the speed
``|v|``, the acceleration ``|a|``, the angular rate ``|w|`` and the angular acceleration
``|alpha|`` stay below :data:`PLANNING_MARGIN` times the limits on a grid of the segment,
then verified on a six times finer grid (97 points per segment). Paths never backtrack
inside a segment (the progress along the chord stays above its end values). A segment
that cannot meet the limits with its knot speeds has the speeds of its knots halved
(down to zero, rest-to-rest, which is always feasible) -- so the plan is time-optimal
only within this segment structure (100 random waypoints: 0.80 of the rest-to-rest
time).

*Attitude* is ``q = Qz(psi) * A_k * exp(sigma(s) r_k)``: a yaw ``psi(t)`` (quintic with
yaw, yaw rate and yaw acceleration at the knots, so it wraps through +-180 deg without a
jump: ``psi`` is unwrapped, only ``Qz(psi)`` is output) times a roll/pitch ("tilt") part
that turns about a fixed axis with the quintic smoothstep ``sigma`` (rest-to-rest at the
knots). The angular velocity is ``w = psi_dot e_z + Rz(psi) u_k sigma_dot`` with
``u_k = R(A_k) r_k`` and the angular acceleration its exact derivative. Yaw modes:
``fixed`` (a constant yaw), ``tangent`` (the heading of the knot velocity, interpolated
between knots; exact heading of the velocity on the analytic pattern part), ``waypoint``
(per-waypoint yaw, or the full 3D attitude when orientations are given).

*Endless patterns* (circle, helix, figure_eight) are analytic curves ``c(theta)`` run at a
constant phase rate chosen from the limits; a lead-in quintic joins the start state to
an entry point ahead on the curve with the curve's own velocity, acceleration, yaw, yaw
rate and yaw acceleration (a smooth ramp-in, no jump onto the curve).

*Replanning* (:meth:`Trajectory.replan`) starts the new plan from ``self.sample(t_now)``:
position, velocity, acceleration, attitude, yaw rate and yaw acceleration are continuous.
A roll/pitch rate of the old plan at ``t_now`` is not carried over (it is zero at every
knot; only replanning inside a roll/pitch rotation of a full-attitude plan jumps it).
If the new plan's first segment cannot meet the limits from the current state, it begins
by braking to rest (free end point; translation and yaw each with their own shortest
braking quintic) before the first waypoint. Only a start state that itself sits at a
limit while accelerating beyond it can make the braking exceed a limit (it then takes
the least violating duration).

Limits are Euclidean norms of world-frame vectors (:class:`Limits`).

Modules
-------
``quintic``
    :class:`Limits`, the quintic segment and the feasibility search of its duration.
``patterns``
    Pattern geometry: circle/helix, figure eight, lawnmower points, the endless tail.
``attitude``
    The yaw/tilt split ``q = Qz(psi) * A`` of the planner's attitudes.
``braking``
    Braking to rest from a moving start (replanning at speed).
``waypoints``
    The planners: through waypoints, and the lead-in onto a pattern.
``reference``
    The plan, :class:`Trajectory` (sampling, replanning).
``plan``
    The entry point :func:`plan_trajectory`.
``params``
    Validation of the pattern parameters and the start state.
``excitation``
    The identification run (``pattern: excitation``): windowed multi-sines per DOF,
    :class:`~uuv_smc.core.trajectory.excitation.ExcitationTrajectory`.
``sampled``
    Time-stamped trajectory points and their interpolation,
    :class:`~uuv_smc.core.trajectory.sampled.SampledTrajectory`.
``polyline``
    An untimed path as a reference (the nearest point of the polyline),
    :class:`~uuv_smc.core.trajectory.polyline.PolylineReference`.

The room may import ``errors``, ``config``, ``geometry``, ``smoothing`` and ``model``;
never ``control``, ``evaluation``, ``identification`` or ``simulation``.
"""

from uuv_smc.core.trajectory.excitation import ExcitationTrajectory
from uuv_smc.core.trajectory.plan import PATTERNS
from uuv_smc.core.trajectory.plan import plan_trajectory
from uuv_smc.core.trajectory.plan import YAW_MODES
from uuv_smc.core.trajectory.quintic import Limits
from uuv_smc.core.trajectory.quintic import PLANNING_MARGIN
from uuv_smc.core.trajectory.quintic import quintic_normalised
from uuv_smc.core.trajectory.reference import Trajectory

__all__ = ['Limits', 'PATTERNS', 'YAW_MODES', 'Trajectory', 'plan_trajectory',
           'ExcitationTrajectory',
           'PLANNING_MARGIN', 'quintic_normalised']
