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
ROS-free closed loop at the sensor level: plant, sensors, estimator, controller.

The order of operations per control period ``k`` (time ``t = k / rate``) is the one of
the lockstep node loop with ``plant_simulator`` (sensors on), ``state_estimator`` and
``smc_controller``:

1. the sensors sample the true state: ``SensorSuite.measure(t, x, nu_dot, current)`` with
   ``nu_dot`` from ``Plant.derivative()`` (the wrench of the last step) and the current
   at the vehicle (for the water track);
2. every measurement delivered now goes to ``estimator.update`` (the IMU last);
3. ``estimator.estimate(t)`` is the odometry the controller sees;
4. ``Controller.update`` answers it; the wrench goes to ``estimator.command(t, tau)``
   and is held over ``Plant.step(1 / rate)``.

The result has the keys of :func:`~uuv_smc.core.simulation.closed_loop.simulate` (true
states, controller outputs, reference), so :func:`~uuv_smc.core.simulation.closed_loop.
metrics` applies unchanged and the runs compare with white-noise odometry; plus the
estimates (``p_hat``, ``q_hat``, ``nu_hat``, ``disturbance``) and the simulated current
(``current``), which :func:`navigation_metrics` compares with the truth.
"""

import math

import numpy as np

from uuv_smc.core.errors import ControllerConfigError
from uuv_smc.core.evaluation import metrics as _metrics
from uuv_smc.core.model.sensor_suite import SensorSuite
from uuv_smc.core.simulation.closed_loop import _build_current
from uuv_smc.core.simulation.closed_loop import _build_plant
from uuv_smc.core.simulation.closed_loop import loop_setup
from uuv_smc.core.simulation.closed_loop import LoopRecord

__all__ = ['simulate_sensed', 'navigation_metrics', 'position_error_growth',
           'make_estimator', 'ESTIMATORS', 'LOOP_ESTIMATOR_CONFIG']

#: Names of :func:`make_estimator`: the model-aided filter on the controller's nominal
#: vehicle, and the same filter without a model (constant velocity).
ESTIMATORS = ('model', 'kinematic')

#: The estimator settings of the closed loop when none are given: the filter's defaults
#: with the chi-square gate off. The sensor suite draws no outliers, and on a
#: mis-modelled nominal (the BlueROV2's [WU] model against the simulated vehicle, in the
#: 0.3 m/s current on the helix) the default gate (0.9999) refuses hundreds of IMU and DVL
#: samples and the filter diverges (position estimate RMSE 4.0 m instead of 0.11 m;
#: docs/benchmarks.md, section 7).
LOOP_ESTIMATOR_CONFIG = {'gate_probability': 1.0}


def make_estimator(kind, nominal_params, config=None):
    """
    Return a fresh estimator of ``kind`` (:data:`ESTIMATORS`).

    Parameters
    ----------
    kind : str
        ``'model'``: :class:`~uuv_smc.core.estimation.ModelAidedEstimator` on
        ``nominal_params`` with the commanded wrench; ``'kinematic'``: the same filter
        without a vehicle model (it ignores the command).
    nominal_params : VehicleParams
        The nominal vehicle (the controller's).
    config : EstimatorConfig or dict, optional
        The filter's settings (default: :data:`LOOP_ESTIMATOR_CONFIG`).

    Raises
    ------
    ControllerConfigError
        An unknown ``kind``.

    """
    from uuv_smc.core.estimation import ModelAidedEstimator
    if kind not in ESTIMATORS:
        raise ControllerConfigError(
            f'estimator: {kind!r} is not one of {", ".join(ESTIMATORS)}')
    if config is None:
        config = dict(LOOP_ESTIMATOR_CONFIG)
    return ModelAidedEstimator(nominal_params if kind == 'model' else None, config)


def simulate_sensed(plant_params, nominal_params, controller_type, gains, reference,
                    duration, control_rate=50.0, current=None, sensors=None, seed=0,
                    estimator='model', estimator_config=None, x0=None,
                    ideal_actuators=False, wrench_limits='auto', controller=None,
                    substep=None):
    """
    Run one closed loop on simulated sensors and an estimator; return the time histories.

    The arguments shared with :func:`uuv_smc.core.simulation.closed_loop.simulate` mean
    the same there.

    Parameters
    ----------
    plant_params : VehicleParams
        The simulated ("true") vehicle.
    nominal_params : VehicleParams
        The controller's nominal model (and a named estimator's).
    controller_type : str
        ``'smc'``, ``'inverse_dynamics'`` or ``'pid'`` (unused with ``controller``).
    gains : dict or None
        Controller gains (unused with ``controller``).
    reference : object
        Anything with ``sample(t) -> DesiredState``.
    duration : float
        Simulated time (s).
    control_rate : float
        Control and estimate rate (Hz); the plant is stepped by ``1 / control_rate``.
    current : dict, optional
        World-frame current, as in ``simulate``.
    x0 : array_like, shape (13,), optional
        Initial plant state (default: the reference at ``t = 0``).
    ideal_actuators : bool
        Apply the wrench directly (no thruster allocation or lag).
    wrench_limits : 'auto', None or array_like
        Controller wrench bound, as in ``simulate``.
    controller : Controller, optional
        Use this controller instead of building one.
    substep : float, optional
        The plant's RK4 substep (s).
    sensors : SensorConfig or dict, optional
        The sensor suite's configuration (:class:`~uuv_smc.core.model.sensor_suite.
        SensorSuite`; None: the datasheet defaults, all four sensors). Each sensor gives
        at most one sample per control period.
    seed : int
        Seed of the sensors (``seed``) and of the current (``seed + 1``, as in
        ``simulate``: the same seed gives the same sea).
    estimator : str or object
        A name of :data:`ESTIMATORS` (built on ``nominal_params``), or any object with
        ``reset(t, p, q, nu)``, ``update(measurement)``, ``estimate(t)`` (returning
        something with ``p``, ``q``, ``nu`` and optionally ``disturbance``) and
        optionally ``command(t, tau)``; it is reset at ``t = 0`` on the initial state
        with its prior covariance (the position is then corrected by the first fixes).
    estimator_config : EstimatorConfig or dict, optional
        Settings of a named estimator (default :data:`LOOP_ESTIMATOR_CONFIG`).

    Returns
    -------
    dict
        The keys of ``simulate``, plus ``p_hat`` (N, 3), ``q_hat`` (N, 4), ``nu_hat``
        (N, 6) the estimates given to the controller, ``disturbance`` (N, m) the
        estimated disturbance (m = 0 when there is none), ``current`` (N, 3) the
        simulated current (world NED, m/s) and ``measurements`` (N,) the number of
        measurements delivered per step.

    Raises
    ------
    ControllerConfigError
        A non-positive duration or rate, or an unknown estimator name.
    uuv_smc.core.errors.SensorConfigError
        An invalid sensor configuration.

    """
    dt, n, controller, x0 = loop_setup(nominal_params, controller_type, gains, reference,
                                       duration, control_rate, x0, ideal_actuators,
                                       wrench_limits, controller)
    if isinstance(estimator, str):
        estimator = make_estimator(estimator, nominal_params, estimator_config)
    for name in ('reset', 'update', 'estimate'):
        if not callable(getattr(estimator, name, None)):
            raise ControllerConfigError(f'estimator: has no {name}() method')
    command = getattr(estimator, 'command', None)
    plant = _build_plant(plant_params, _build_current(current, seed + 1), ideal_actuators,
                         x0, substep)
    suite = SensorSuite(sensors, seed=seed)
    estimator.reset(0.0, x0[0:3], x0[3:7], x0[7:13])
    record = LoopRecord(n, dt, (('p_hat', 3), ('q_hat', 4), ('nu_hat', 6), ('current', 3)))
    out = record.arrays
    out['measurements'] = np.zeros(n, dtype=int)
    disturbance = None
    for k in range(n):
        t = k * dt
        x = plant.x
        nu_dot = plant.derivative()[7:13]
        delivered = suite.measure(t, x, nu_dot, plant.current_velocity)
        for m in delivered:
            estimator.update(m)
        nav = estimator.estimate(t)
        desired = reference.sample(t)
        res = controller.update(t, nav.p, nav.q, nav.nu, desired, dt)
        if command is not None:
            command(t, res.tau)
        out['current'][k] = plant.current_velocity
        plant.step(dt, tau=res.tau)
        record.record(k, x[0:3], x[3:7], x[7:13], res, desired)
        out['p_hat'][k] = nav.p
        out['q_hat'][k] = nav.q
        out['nu_hat'][k] = nav.nu
        d = np.asarray(getattr(nav, 'disturbance', np.zeros(0)), dtype=float).reshape(-1)
        if disturbance is None:
            disturbance = np.zeros((n, d.size))
        if d.size == disturbance.shape[1]:
            disturbance[k] = d
        out['measurements'][k] = len(delivered)
    out['disturbance'] = disturbance if disturbance is not None else np.zeros((n, 0))
    return out


def navigation_metrics(result, settle_time=0.0, converged_time=None):
    """
    Return the estimation errors of a :func:`simulate_sensed` result after ``settle_time``.

    Parameters
    ----------
    result : dict
        A :func:`simulate_sensed` result.
    settle_time : float
        Errors are taken from this time on (s).
    converged_time : float, optional
        The disturbance error is taken from this time on (default ``settle_time``).

    Returns
    -------
    dict
        ``position_est_rmse_m`` (norm of ``p_hat - p``), ``velocity_est_rmse_mps`` (norm of
        the body linear velocity error), ``angular_velocity_est_rmse_rps``,
        ``attitude_est_rmse_deg``; ``disturbance_error_mps`` (RMS norm of the current
        error) and ``disturbance_relative_error`` (the mean estimated current's error
        relative to the mean simulated current's norm), both ``nan`` without a current
        estimate or a current.

    """
    t = result['t']
    mask = t >= settle_time
    ep = np.linalg.norm(result['p_hat'][mask] - result['p'][mask], axis=1)
    dnu = result['nu_hat'][mask] - result['nu'][mask]
    ev = np.linalg.norm(dnu[:, :3], axis=1)
    ew = np.linalg.norm(dnu[:, 3:], axis=1)
    ang = np.degrees(_metrics.attitude_errors(result['q'][mask], result['q_hat'][mask]))
    out = {'position_est_rmse_m': float(np.sqrt(np.mean(ep ** 2))),
           'velocity_est_rmse_mps': float(np.sqrt(np.mean(ev ** 2))),
           'angular_velocity_est_rmse_rps': float(np.sqrt(np.mean(ew ** 2))),
           'attitude_est_rmse_deg': float(np.sqrt(np.mean(ang ** 2))),
           'disturbance_error_mps': math.nan, 'disturbance_relative_error': math.nan}
    d = result.get('disturbance')
    if d is not None and d.ndim == 2 and d.shape[1] == 3:
        cmask = t >= (settle_time if converged_time is None else converged_time)
        err = d[cmask] - result['current'][cmask]
        out['disturbance_error_mps'] = float(np.sqrt(np.mean(np.sum(err ** 2, axis=1))))
        mean_c = np.mean(result['current'][cmask], axis=0)
        norm_c = float(np.linalg.norm(mean_c))
        if norm_c > 0.0:
            out['disturbance_relative_error'] = float(
                np.linalg.norm(np.mean(d[cmask], axis=0) - mean_c) / norm_c)
    return out


def position_error_growth(result, t0, t1):
    """
    Return how much the position estimate's error grows over ``[t0, t1]`` (m).

    The largest ``|p_hat - p|`` from ``t0`` to ``t1`` (a dropout window) minus its value at
    ``t0``: the dead-reckoning drift while a sensor is out.

    Raises
    ------
    ControllerConfigError
        If the window is empty or outside the run.

    """
    t = result['t']
    mask = (t >= t0) & (t <= t1)
    if not np.any(mask) or not t0 < t1:
        raise ControllerConfigError(f'window [{t0:g}, {t1:g}] s holds no step of the run')
    ep = np.linalg.norm(result['p_hat'][mask] - result['p'][mask], axis=1)
    return float(np.max(ep) - ep[0])
