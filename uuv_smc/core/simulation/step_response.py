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
Large steps of the reference: the vehicle's own time limit and the measured response.

A one-point trajectory far from the vehicle is contract-legal; the vehicle must get
there upright, and about as fast as its thrusters allow (issue 16, docs/theory.md
sec. 7). :func:`thrust_limited_time` is that time for the *plant* (the true vehicle):
the distance over the largest ground speed the plant's thrusters can hold along the
step, in a given current, or the yaw change over the largest yaw rate, whichever is
longer. :func:`step_metrics` measures a :func:`uuv_smc.core.simulation.closed_loop.simulate`
result against it.
"""

import math

import numpy as np

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.core.control import builder
from uuv_smc.core.control.gains import schema_prefix
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_to_euler
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.thrusters import ThrusterAllocator
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.simulation import closed_loop

__all__ = ['max_wrench_along', 'speed_along', 'holds_velocity', 'thrust_limited_time',
           'minimum_time', 'step_metrics', 'linear_range', 'step_case', 'SUBSTEP']


#: RK4 substep of the step runs (s): the study's (metrics within 4.3e-4 of 2.5 ms).
SUBSTEP = 0.01


def max_wrench_along(allocator, direction, bias):
    """
    Return the largest ``F >= 0`` the allocator delivers as ``F direction + bias``.

    Parameters
    ----------
    allocator : ThrusterAllocator
        The plant's thrusters.
    direction : array_like, shape (6,)
        Unit wrench direction (body frame).
    bias : array_like, shape (6,)
        Wrench needed anyway (e.g. the restoring force to hold), N and N m.

    Returns
    -------
    float
        ``F`` (0 if even the bias is out of reach).

    """
    f_dir = allocator.T_pinv @ np.asarray(direction, dtype=float)
    f_0 = allocator.T_pinv @ np.asarray(bias, dtype=float)
    best = math.inf
    for a, b, lo, hi in zip(f_dir, f_0, allocator.f_min, allocator.f_max):
        if a > 1e-12:
            best = min(best, (hi - b) / a)
        elif a < -1e-12:
            best = min(best, (lo - b) / a)
    return max(best, 0.0)


def speed_along(model, allocator, direction, angular=False):
    """
    Return the steady speed along a body direction at which damping takes all the thrust.

    Parameters
    ----------
    model : VehicleModel
        The plant's model.
    allocator : ThrusterAllocator
        The plant's thrusters.
    direction : array_like, shape (3,)
        Unit direction in the body frame (linear, or angular if ``angular``).
    angular : bool
        A rotation rate (rad/s) instead of a linear speed (m/s).

    Returns
    -------
    float
        Speed (m/s or rad/s).

    """
    n = np.zeros(6)
    sl = slice(3, 6) if angular else slice(0, 3)
    n[sl] = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    bias = -model.g(np.array((1.0, 0.0, 0.0, 0.0)))
    f_max = max_wrench_along(allocator, n, -bias)
    lo, hi = 0.0, 1.0
    while float(n @ model.damping_forces(hi * n)) < f_max and hi < 1e3:
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if float(n @ model.damping_forces(mid * n)) < f_max:
            lo = mid
        else:
            hi = mid
    return lo


def holds_velocity(model, allocator, nu):
    """
    Return whether the thrusters hold the steady body velocity ``nu`` at level attitude.

    Flying ``nu`` straight and level (no acceleration) takes the whole wrench
    ``C(nu) nu + D(nu) nu + g``, the moments included: on a vehicle whose added masses
    differ (the RexROV: ``Z_wdot - X_udot`` = 2.9 t), an oblique translation needs the
    Munk moment ``(Z_wdot - X_udot) u w`` in pitch to stay level, and that thrust is not
    available for the translation. Each thruster of the allocation must stay in its range.

    Parameters
    ----------
    model : VehicleModel
        The plant's model.
    allocator : ThrusterAllocator
        The plant's thrusters.
    nu : array_like, shape (6,)
        Water-relative body velocity (m/s, rad/s).

    Returns
    -------
    bool

    """
    nu = np.asarray(nu, dtype=float)
    tau = model.coriolis_forces(nu) + model.damping_forces(nu) \
        + model.g(np.array((1.0, 0.0, 0.0, 0.0)))
    f = allocator.T_pinv @ tau
    return bool(np.all(f <= allocator.f_max) and np.all(f >= allocator.f_min))


def thrust_limited_time(plant_params, p0, p1, yaw0, yaw1, current=(0.0, 0.0, 0.0)):
    """
    Return the time the plant needs at its thrust-limited speed for a step (s).

    The translation is flown along the straight line at the target heading ``yaw1``,
    level; the ground speed is the largest ``v_g`` whose water-relative velocity
    ``v_g n - V_c`` the thrusters can hold with the complete steady wrench, moments
    included (:func:`holds_velocity`; bisection). The yaw change takes ``|yaw1 - yaw0|``
    (wrapped) over the thrust-limited yaw rate. The larger of the two.

    Parameters
    ----------
    plant_params : VehicleParams
        The true vehicle.
    p0, p1 : array_like, shape (3,)
        Start and target positions, world NED (m).
    yaw0, yaw1 : float
        Start and target yaw (rad).
    current : array_like, shape (3,)
        Constant world current (m/s).

    Returns
    -------
    float
        Seconds (0 for no step).

    """
    model = VehicleModel(plant_params)
    alloc = ThrusterAllocator(plant_params.thrusters)
    d_vec = np.asarray(p1, dtype=float) - np.asarray(p0, dtype=float)
    d = float(np.linalg.norm(d_vec))
    dyaw = abs(math.remainder(float(yaw1) - float(yaw0), 2.0 * math.pi))
    t_yaw = dyaw / speed_along(model, alloc, (0.0, 0.0, 1.0), angular=True)
    if d < 1e-9:
        return t_yaw
    n_w = d_vec / d
    Rt = quat_to_rotmat(quat_from_euler(0.0, 0.0, float(yaw1))).T
    v_c = np.asarray(current, dtype=float)

    def feasible(v_g):
        return holds_velocity(model, alloc, np.concatenate((Rt @ (v_g * n_w - v_c),
                                                            np.zeros(3))))

    lo, hi = 0.0, 0.1
    while feasible(hi) and hi < 1e3:
        lo, hi = hi, 2.0 * hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return max(d / lo if lo > 0.0 else math.inf, t_yaw)


def minimum_time(plant_params, distance, direction, yaw1):
    """
    Return the least time in which the plant's thrusters move it ``distance`` from rest (s).

    Full thrust along the step, then full reverse thrust, ending at rest: the time-optimal
    motion along a line (level at the heading ``yaw1``, calm water, the restoring force
    held). Along the body direction ``n`` the effective inertia is ``n^T M n`` (added mass
    included), the damping ``n . D(v n) v n`` (Fossen eq. 6.3) and the thrust ``F_+``,
    ``F_-`` the largest the allocation gives along ``+n`` and ``-n``
    (:func:`max_wrench_along`). Accelerating to ``v`` takes ``t_a(v) = int_0^v m /
    (F_+ - D(u)) du`` over ``x_a(v) = int_0^v m u / (F_+ - D(u)) du``, braking from it
    ``t_b``, ``x_b`` with ``F_- + D(u)``; the switch speed solves ``x_a + x_b = distance``,
    or, past 0.999 of the top speed, the rest is cruised. No controller arrives sooner:
    it bounds what 1.5 x :func:`thrust_limited_time` asks of a short step, which that
    time (distance over top speed) leaves out.

    Parameters
    ----------
    plant_params : VehicleParams
        The true vehicle.
    distance : float
        Step length (m).
    direction : array_like, shape (3,)
        Unit direction, world NED.
    yaw1 : float
        Heading flown (rad).

    Returns
    -------
    float
        Seconds (0 for no step, ``inf`` if the thrusters cannot move it).

    """
    if distance <= 0.0:
        return 0.0
    model = VehicleModel(plant_params)
    alloc = ThrusterAllocator(plant_params.thrusters)
    R = quat_to_rotmat(quat_from_euler(0.0, 0.0, float(yaw1)))
    n_b = R.T @ np.asarray(direction, dtype=float)
    n6 = np.concatenate((n_b / np.linalg.norm(n_b), np.zeros(3)))
    bias = model.g(np.array((1.0, 0.0, 0.0, 0.0)))
    f_p = max_wrench_along(alloc, n6, bias)
    f_m = max_wrench_along(alloc, -n6, bias)
    v_top = speed_along(model, alloc, n6[:3])
    if f_p <= 0.0 or f_m <= 0.0 or v_top <= 0.0:
        return math.inf
    m = float(n6 @ model.M @ n6)
    v = np.linspace(0.0, 0.999 * v_top, 4001)
    drag = np.array([float(n6 @ model.damping_forces(x * n6)) for x in v])

    def cumulative(y):
        return np.concatenate(([0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(v))))

    t_a = cumulative(m / (f_p - drag))
    x_a = cumulative(m * v / (f_p - drag))
    t_b = cumulative(m / (f_m + drag))
    x_b = cumulative(m * v / (f_m + drag))
    x = x_a + x_b
    if distance >= x[-1]:
        return float(t_a[-1] + t_b[-1] + (distance - x[-1]) / v[-1])
    i = int(np.searchsorted(x, distance))
    w = (distance - x[i - 1]) / (x[i] - x[i - 1])
    return float((1.0 - w) * (t_a[i - 1] + t_b[i - 1]) + w * (t_a[i] + t_b[i]))


def step_metrics(result, target, tolerance=0.1, yaw_target=None):
    """
    Return the step-response figures of a closed-loop result.

    Parameters
    ----------
    result : dict
        :func:`uuv_smc.core.simulation.closed_loop.simulate` output.
    target : array_like, shape (3,)
        Target position, world NED (m).
    tolerance : float
        Arrival radius (m).
    yaw_target : float, optional
        Target heading (rad), the run starting at heading 0 and turning the short way.

    Returns
    -------
    dict
        ``max_roll_deg``, ``max_pitch_deg`` (largest ``|roll|``, ``|pitch|`` of the run),
        ``final_error_m``, ``arrival_s`` (first time after which the position error stays
        within ``tolerance``; ``inf`` if it never does), ``saturation_fraction``; with
        ``yaw_target``, ``yaw_overshoot_deg``: how far the heading went past the target
        in the direction of the turn (0 if it never did).

    """
    eul = np.array([quat_to_euler(q) for q in result['q']])
    err = np.linalg.norm(result['p'] - np.asarray(target, dtype=float), axis=1)
    out_idx = np.flatnonzero(err > tolerance)
    if out_idx.size == 0:
        arrival = 0.0
    elif out_idx[-1] + 1 < err.size:
        arrival = float(result['t'][out_idx[-1] + 1])
    else:
        arrival = math.inf
    out = {'max_roll_deg': float(np.degrees(np.max(np.abs(eul[:, 0])))),
           'max_pitch_deg': float(np.degrees(np.max(np.abs(eul[:, 1])))),
           'final_error_m': float(err[-1]), 'arrival_s': arrival,
           'saturation_fraction': float(np.mean(result['saturated']))}
    if yaw_target is not None:
        past = math.copysign(1.0, yaw_target) * (np.unwrap(eul[:, 2]) - yaw_target)
        out['yaw_overshoot_deg'] = float(np.degrees(max(float(np.max(past)), 0.0)))
    return out


def linear_range(controller):
    """
    Return the largest step (m) from rest that leaves the translation bound inactive.

    ``v_max / (2 Lambda)`` (integral surface; ``v_max / Lambda`` plain) for the sliding
    mode laws, ``v_max Kd / Kp`` for the PID, the smallest over surge, sway and heave.
    """
    g = controller.gains
    v = controller.velocity_bound[:3]
    if controller.controller_type == 'pid':
        return float(np.min(v * np.array(g['kd'][:3]) / np.array(g['kp'][:3])))
    lam = np.array(g['lambda'][:3])
    return float(np.min(v / (2.0 * lam if g['surface'] == 'integral' else lam)))


def _run(vehicle, ctype, plant, start, target, dyaw, current, duration, overrides=None):
    params = read_ros_params(resolve_config(f'smc_{vehicle}'))
    params['controller_type'] = ctype
    params.update(overrides or {})
    b = builder.build_controller(params)
    ref = closed_loop.StationKeeping(p=target, q=quat_from_euler(0.0, 0.0, dyaw))
    x0 = np.concatenate((start, (1.0, 0.0, 0.0, 0.0), np.zeros(6)))
    out = closed_loop.simulate(plant, b.vehicle, ctype, None, ref, duration,
                               controller=b.controller, x0=x0, substep=SUBSTEP,
                               current=None if current is None else {'mean': current})
    return step_metrics(out, target, yaw_target=dyaw), b.controller


def step_case(vehicle, ctype, direction, distance, dyaw, current=None, horizon=3.0,
              overrides=None):
    """
    Fly one step with the shipped files of ``vehicle`` and measure it (issue 16).

    The plant is the vehicle of ``config/plant_<vehicle>.yaml``, the controller that of
    ``config/smc_<vehicle>.yaml`` with ``controller_type`` set; start at rest at 60 m
    depth, heading north; the reference is one pose ``distance`` along ``direction``
    (world NED) with the heading turned by ``dyaw``.

    Parameters
    ----------
    vehicle : str
        ``'bluerov2_heavy'`` or ``'rexrov'`` (the suffix of the shipped files).
    ctype : str
        Controller type.
    direction : array_like, shape (3,)
        Unit direction (world NED).
    distance : float
        Step length (m).
    dyaw : float
        Heading change (rad).
    current : array_like, shape (3,), optional
        Constant world current (m/s).
    horizon : float
        The run lasts ``horizon x t_thrust + t_linear + 3 s``.
    overrides : dict, optional
        Controller parameters over the shipped file's (``{'smc.approach_gain': 1.0}``).

    Returns
    -------
    dict
        :func:`step_metrics` of the run plus ``t_thrust`` (:func:`thrust_limited_time`),
        ``t_linear`` (arrival time of the same law for a step of :func:`linear_range`
        along the same direction, in the same current, with the bounded approach off:
        the linear law's own time, whatever the approach's parameters),
        ``allowed_s = 1.5 t_thrust + t_linear`` and ``t_min`` (:func:`minimum_time` to
        within 0.1 m, calm water).

    """
    name = read_ros_params(resolve_config(f'plant_{vehicle}'), 'plant_simulator')
    plant = load_vehicle(name['vehicle_config'])
    direction = np.asarray(direction, dtype=float)
    start = np.array((0.0, 0.0, 60.0))
    t_thrust = thrust_limited_time(plant, start, start + distance * direction, 0.0, dyaw,
                                   np.zeros(3) if current is None else current)
    probe = _run(vehicle, ctype, plant, start, start, 0.0, None, 0.02, overrides)[1]
    r_lin = min(linear_range(probe), distance)
    # the linear law alone (approach_fraction 0: no bound, no braking, no tail), so that
    # the allowance does not move with the approach's own parameters
    plain = dict(overrides or {})
    plain[f'{schema_prefix(ctype)}.approach_fraction'] = 0.0
    lin = _run(vehicle, ctype, plant, start, start + r_lin * direction, 0.0, current, 40.0,
               plain)[0]
    t_lin = lin['arrival_s']
    m = _run(vehicle, ctype, plant, start, start + distance * direction, dyaw, current,
             horizon * t_thrust + t_lin + 3.0, overrides)[0]
    m.update(t_thrust=t_thrust, t_linear=t_lin, allowed_s=1.5 * t_thrust + t_lin,
             t_min=minimum_time(plant, max(distance - 0.1, 0.0), direction, dyaw))
    return m
