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
The parameters of the ``state_estimator`` node: their declarations and validation.

:func:`declare_parameters` declares every parameter (in the order of the ``--help``
table) and returns the values; :func:`estimator_config` turns them into the core's
:class:`uuv_smc.core.estimation.EstimatorConfig`, which validates them as a whole (also
for a run-time change, :func:`candidate`).
"""

from uuv_smc.core.control.builder import DEFAULT_VEHICLE
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.estimation import DISTURBANCES
from uuv_smc.core.estimation import EstimatorConfig
from uuv_smc.core.estimation import KINEMATIC
from uuv_smc.core.estimation import MODEL_AIDED
from uuv_smc.core.estimation import MODEL_ERRORS
from uuv_smc.core.estimation import WRENCH_BIAS_WALK
from uuv_smc.nodes import common

MODES = ('realtime', 'lockstep')
PROPAGATIONS = (MODEL_AIDED, KINEMATIC)
TIMEOUT_SENSORS = ('imu', 'dvl', 'water_track', 'depth', 'position_fix', 'command')
#: Parameters that may change at run time (the rest are read-only).
RUNTIME = ('noise.linear_acceleration', 'noise.angular_acceleration',
           'noise.kinematic_linear_acceleration', 'noise.kinematic_angular_acceleration',
           'noise.disturbance', 'noise.gyro_bias', 'noise.damping_scale',
           'noise.wrench_bias', 'gate_probability', 'command_timeout',
           'output_timeout', 'max_stamp_lead') + tuple(f'timeout.{s}' for s in TIMEOUT_SENSORS)

#: Runtime parameters that are arrays (6 values, surge to yaw).
ARRAYS = ('noise.wrench_bias',)


class StateEstimatorError(UuvSmcError):
    """A state_estimator parameter is invalid (the message names the parameter)."""


def declare_parameters(node):
    """
    Declare every parameter of the estimator ``node``; return the values at start.

    Parameters
    ----------
    node : rclpy.node.Node
        The node (or the stand-in of :mod:`uuv_smc.nodes.declarations`).

    Returns
    -------
    dict
        The values by parameter name, and ``frames``.

    Raises
    ------
    StateEstimatorError
        If a choice parameter has an unknown value.

    """
    cfg = {'frames': common.declare_frame_parameters(node)}

    def declare(name, default, description, **kwargs):
        kwargs.setdefault('read_only', name not in RUNTIME)
        cfg[name] = common.declare_numeric(node, name, default,
                                           common.descriptor(description, **kwargs))

    def choice(name, default, choices, description):
        declare(name, default, description,
                additional_constraints='one of: ' + ', '.join(choices))
        if cfg[name] not in choices:
            raise StateEstimatorError(
                f'parameter {name}: {cfg[name]!r} is not one of {", ".join(choices)}')

    choice('mode', 'realtime', MODES,
           'realtime: publish odom at rate on the node clock; lockstep: publish one odom '
           'per imu message (the simulator sends imu last in each step), stamped like it')
    declare('rate', 50.0, 'realtime: odom publishing rate (Hz); default the control rate '
            'of the shipped simulator and controller params', float_range=(1.0, 1000.0))
    choice('propagation', MODEL_AIDED, PROPAGATIONS,
           'model_aided: predict with the vehicle model and cmd_wrench (kinematic while '
           'no recent command); kinematic: constant velocity, no model')
    declare('vehicle_config', DEFAULT_VEHICLE,
            'nominal vehicle model (a name in the package config/ folder or a path)')
    choice('disturbance', 'current', DISTURBANCES,
           'estimated disturbance: current (world current in the relative velocity), force '
           '(body wrench bias) or none')
    declare('current_vertical', False, 'disturbance current: estimate its down component '
            'too (false: a horizontal current, whose down component is held at 0; a vertical '
            'current and a buoyancy error are then not confused)')
    choice('model_error', 'auto', MODEL_ERRORS,
           'model error estimated with the state: damping (a per-DOF scale of the nominal '
           'damping, for a model whose damping is off), bias (a body wrench bias next to the '
           'current: buoyancy, trim), damping_bias (both), none (trust the nominal model); '
           'auto: damping_bias, or damping with disturbance force')
    declare('estimate_gyro_bias', True, 'estimate a slowly varying gyro bias')
    declare('history', 3.0, 'late measurements up to this age (s) are fused by '
            're-propagation; older ones are refused and counted', float_range=(0.1, 60.0))
    declare('max_gap', 10.0, 'a measurement more than this (s) after the last one restarts '
            'the filter (prior covariance) instead of propagating blind',
            float_range=(0.1, 3600.0))
    declare('command_timeout', 1.0, 'a cmd_wrench older than this (s) is no longer known: '
            'kinematic propagation', float_range=(0.01, 3600.0))
    declare('output_timeout', 1.0, 'realtime: no odom is published while no measurement '
            'was fused for this long (s)', float_range=(0.01, 3600.0))
    declare('max_stamp_lead', 0.5, 'measurements stamped more than this (s) ahead of the '
            'node clock are dropped (0: no check); in lockstep run with use_sim_time',
            float_range=(0.0, 3600.0))
    declare('noise.linear_acceleration', 0.1, 'model-aided process noise on the linear '
            'acceleration (m/s^2/sqrt(Hz)): the model error', float_range=(0.0, 100.0))
    declare('noise.angular_acceleration', 0.5, 'model-aided process noise on the angular '
            'acceleration (rad/s^2/sqrt(Hz))', float_range=(0.0, 100.0))
    declare('noise.kinematic_linear_acceleration', 0.3, 'kinematic process noise on the '
            'linear acceleration (m/s^2/sqrt(Hz))', float_range=(0.0, 100.0))
    declare('noise.kinematic_angular_acceleration', 0.3, 'kinematic process noise on the '
            'angular acceleration (rad/s^2/sqrt(Hz))', float_range=(0.0, 100.0))
    declare('noise.disturbance', 0.005, 'random walk of the disturbance ((m/s)/sqrt(s) for '
            'a current, N/sqrt(s) for a force)', float_range=(0.0, 100.0))
    declare('noise.gyro_bias', 1e-4, 'random walk of the gyro bias (rad/s/sqrt(s))',
            float_range=(0.0, 1.0))
    declare('noise.damping_scale', 0.005, 'random walk of the log damping scales of '
            'model_error damping (1/sqrt(s))', float_range=(0.0, 10.0))
    declare('noise.wrench_bias', [float(x) for x in WRENCH_BIAS_WALK], 'random walk of the '
            'wrench bias of model_error bias and damping_bias, surge to yaw (N/sqrt(s), '
            'N m/sqrt(s)); narrow in surge, sway and yaw, where holding still a bias and the '
            'current cannot be told apart', additional_constraints='6 values >= 0')
    declare('gate_probability', 0.9999, 'chi-square gate of every update (1 = no gate)',
            float_range=(0.5, 1.0))
    for sensor, default in (('imu', 0.5), ('dvl', 1.0), ('water_track', 2.0), ('depth', 1.0),
                            ('position_fix', 5.0), ('command', 1.0)):
        declare(f'timeout.{sensor}', default, f'{sensor} is reported live on /diagnostics '
                f'while its newest sample is at most this old (s)', float_range=(0.01, 3600.0))
    declare('imu_frame', '', 'header.frame_id of imu messages; empty = body_frame')
    declare('dvl_frame', '', 'header.frame_id of dvl and water_track messages; empty = '
            'body_frame')
    declare('fallback.orientation_variance', 1e-4, 'imu orientation variance (rad^2) used '
            'when the message gives an all-zero covariance', float_range=(1e-12, 10.0))
    declare('fallback.angular_velocity_variance', 1e-6, 'imu angular velocity variance '
            '((rad/s)^2) for an all-zero covariance', float_range=(1e-12, 10.0))
    declare('fallback.dvl_variance', 1e-4, 'dvl and water_track velocity variance '
            '((m/s)^2) for an all-zero covariance', float_range=(1e-12, 10.0))
    declare('fallback.depth_variance', 1e-4, 'depth variance (m^2) for a zero variance',
            float_range=(1e-12, 100.0))
    declare('fallback.position_variance', 1.0, 'position_fix variance (m^2) for an '
            'all-zero covariance', float_range=(1e-12, 1e6))
    choice('sensor_reliability', 'reliable', common.RELIABILITY_CHOICES,
           'QoS reliability of the sensor subscriptions (best_effort also matches a '
           'sensor-data publisher)')
    return cfg


def estimator_config(cfg):
    """Return the core :class:`EstimatorConfig` of the parameter values ``cfg``."""
    return EstimatorConfig(
        disturbance=cfg['disturbance'], current_vertical=bool(cfg['current_vertical']),
        estimate_gyro_bias=bool(cfg['estimate_gyro_bias']),
        history=cfg['history'], max_gap=cfg['max_gap'],
        command_timeout=cfg['command_timeout'],
        sigma_linear_acceleration=cfg['noise.linear_acceleration'],
        sigma_angular_acceleration=cfg['noise.angular_acceleration'],
        kinematic_linear_acceleration=cfg['noise.kinematic_linear_acceleration'],
        kinematic_angular_acceleration=cfg['noise.kinematic_angular_acceleration'],
        sigma_disturbance=cfg['noise.disturbance'], sigma_gyro_bias=cfg['noise.gyro_bias'],
        model_error=cfg['model_error'], sigma_damping_scale=cfg['noise.damping_scale'],
        sigma_wrench_bias=cfg['noise.wrench_bias'],
        gate_probability=cfg['gate_probability'],
        timeouts={s: cfg[f'timeout.{s}'] for s in TIMEOUT_SENSORS})


def candidate(values, params):
    """
    Return the parameter values with ``params`` applied and the config they give.

    Raises
    ------
    ValueError
        If a value has the wrong type or the configuration is invalid (the message names
        the parameter).

    """
    new = dict(values)
    for param in params:
        if param.name not in RUNTIME:
            continue
        value = param.value
        if param.name in ARRAYS:
            if (isinstance(value, (str, bytes)) or not hasattr(value, '__len__')
                    or len(value) != 6 or any(isinstance(v, bool)
                                              or not isinstance(v, (int, float))
                                              for v in value)):
                raise StateEstimatorError(f'parameter {param.name}: expected 6 numbers, got '
                                          f'{value!r}')
            new[param.name] = [float(v) for v in value]
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise StateEstimatorError(f'parameter {param.name}: expected a number, got '
                                      f'{value!r}')
        new[param.name] = float(value)
    return new, estimator_config(new)
