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
The parameters of the ``plant_simulator`` node: their declarations and validation.

:func:`declare_parameters` declares every parameter of the node but the frames (in the
order of its ``--help`` table, :mod:`uuv_smc.nodes.declarations`) and returns the
validated values; the other functions turn them into the plant's initial state, the
odometry covariance and the thruster failure to inject.
"""

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry import rotations
from uuv_smc.core.model.plant import DEFAULT_SUBSTEP
from uuv_smc.core.model.thrusters import disabled_indices
from uuv_smc.nodes import common

MODES = ('realtime', 'lockstep')
INPUTS = ('wrench', 'thrusters')


class PlantSimulatorError(UuvSmcError):
    """A plant_simulator parameter is invalid (the message names the parameter)."""


def declare_parameters(node):
    """
    Declare every plant parameter of ``node`` (but the frames); return the values.

    Parameters
    ----------
    node : rclpy.node.Node
        The node (or the stand-in of :mod:`uuv_smc.nodes.declarations`).

    Returns
    -------
    dict
        The validated values by parameter name (vectors as numpy arrays,
        ``lockstep.wait_for_subscribers`` as resolved topic: count).

    Raises
    ------
    PlantSimulatorError
        If a parameter is invalid (the message names it).

    """
    def declare(name, default, description, **kwargs):
        cfg[name] = common.declare_numeric(node, name, default, common.descriptor(
            description, **dict({'read_only': True}, **kwargs)))

    cfg = {}
    declare('vehicle_config', 'bluerov2_heavy',
            'vehicle YAML: a name in the package config/ folder or a path')
    declare('initial.position', [0.0, 0.0, 0.0],
            'initial position of the body origin in world_frame (m)')
    declare('initial.orientation', [0.0, 0.0, 0.0],
            'initial attitude of the body in world_frame: 3 values = roll, pitch, yaw '
            '(rad, ZYX), 4 values = quaternion x, y, z, w')
    declare('initial.velocity', [0.0] * 6,
            'initial body twist u, v, w (m/s), p, q, r (rad/s) in body_frame')
    declare('odom_rate', 50.0, 'odometry rate = control period in lockstep (Hz)',
            float_range=(1.0, 2000.0))
    declare('substep', float(DEFAULT_SUBSTEP),
            'RK4 integration substep (s); the default comes from the accuracy study of '
            'the core (bench/)', float_range=(1e-5, 0.1))
    declare('mode', 'realtime',
            'realtime (node clock) or lockstep (publishes /clock, waits for the '
            'cmd_wrench answering each odometry)',
            additional_constraints='one of: ' + ', '.join(MODES))
    declare('lockstep_timeout', 1.0,
            'lockstep: wall seconds to wait for the answer before continuing with the '
            'last input', float_range=(0.001, 3600.0), read_only=False)
    declare('lockstep.wait_for_subscribers', ['odom:1'],
            'lockstep: before the first step, wait until each listed topic has at least '
            'count subscriptions of other nodes (entries topic:count, count 1 if '
            'omitted; relative names resolve in the node namespace). List the bag '
            "recorder's topics too (e.g. odom:2, cmd_wrench:1) so that a recorded run "
            'is complete from its first step',
            additional_constraints='list of topic or topic:count, count >= 1')
    declare('ideal_actuators', False,
            'true: the commanded wrench acts directly; false: through allocation, '
            'thruster saturation and lag')
    declare('input', 'wrench',
            'wrench (subscribe cmd_wrench) or thrusters (subscribe thruster_cmd, one '
            'force per thruster in N)',
            additional_constraints='one of: ' + ', '.join(INPUTS))
    declare('max_input', 1e4,
            'commands are saturated to +- this per component (N, N m; per thruster with '
            'input thrusters), with a warning: a larger wrench overruns the integrator '
            '(1e5 N of coupled torque and force makes the BlueROV2 state non-finite)',
            float_range=(1e-3, 1e9))
    declare('current.mean', [0.0, 0.0, 0.0],
            'mean ocean current velocity in world_frame (m/s)')
    declare('current.sigma', [0.0, 0.0, 0.0],
            'stationary standard deviation of the Gauss-Markov current per world axis '
            '(m/s)')
    declare('current.time_constant', 60.0, 'Gauss-Markov current correlation time (s)',
            float_range=(1e-3, 1e6))
    declare('noise.position_sigma', 0.0, 'odometry position noise standard deviation (m)',
            float_range=(0.0, 10.0))
    declare('noise.orientation_sigma', 0.0,
            'odometry attitude noise standard deviation (rad)', float_range=(0.0, 1.0))
    declare('noise.linear_velocity_sigma', 0.0,
            'odometry linear velocity noise standard deviation (m/s)',
            float_range=(0.0, 10.0))
    declare('noise.angular_velocity_sigma', 0.0,
            'odometry angular velocity noise standard deviation (rad/s)',
            float_range=(0.0, 10.0))
    declare('seed', 0, 'random seed of the current and the odometry noise',
            int_range=(0, 2**31 - 1))
    declare('cmd_timeout', 1.0,
            'a command older than this (s; node clock in realtime, simulated time in '
            'lockstep) counts as zero input, and a cmd_wrench stamped older is ignored '
            'on arrival (stale); 0 = hold the last command forever',
            float_range=(0.0, 3600.0), read_only=False)
    declare('thruster_failure.time', -1.0,
            'plant time (s since the simulation started) at which the thrusters of '
            'thruster_failure.indices fail (deliver zero thrust); negative = never',
            float_range=(-1.0, 1e9))
    cfg['thruster_failure.indices'] = node.declare_parameter(
        'thruster_failure.indices', None, common.descriptor(
            'thrusters that fail at thruster_failure.time (indices into the vehicle '
            "file's thruster list, 0-based; integer array, optional)", read_only=True,
            dynamic_typing=True)).value
    declare('publish_ground_truth', False,
            'also publish the noise-free state on ~/ground_truth (nav_msgs/Odometry, same '
            'stamp and frames as odom)')

    for name, n in (('initial.position', 3), ('initial.velocity', 6),
                    ('current.mean', 3), ('current.sigma', 3)):
        cfg[name] = vector(name, cfg[name], (n,))
    cfg['initial.orientation'] = vector(
        'initial.orientation', cfg['initial.orientation'], (3, 4))
    if cfg['mode'] not in MODES:
        raise PlantSimulatorError(
            f'parameter mode: {cfg["mode"]!r} is not one of {", ".join(MODES)}')
    if cfg['input'] not in INPUTS:
        raise PlantSimulatorError(
            f'parameter input: {cfg["input"]!r} is not one of {", ".join(INPUTS)}')
    if cfg['substep'] > 1.0 / cfg['odom_rate'] + 1e-12:
        raise PlantSimulatorError(
            f'parameter substep: {cfg["substep"]:g} s is longer than the odometry '
            f'period {1.0 / cfg["odom_rate"]:g} s')
    cfg['lockstep.wait_for_subscribers'] = subscriber_waits(
        node, cfg['lockstep.wait_for_subscribers'])
    return cfg


def subscriber_waits(node, entries):
    """Return ``lockstep.wait_for_subscribers`` entries as resolved topic: count."""
    waits = {}
    for entry in entries:
        topic, _, count = entry.strip().rpartition(':') if ':' in entry else (
            entry.strip(), '', '1')
        try:
            count = int(count)
        except ValueError:
            count = 0
        if not topic or count < 1:
            raise PlantSimulatorError(
                f'parameter lockstep.wait_for_subscribers: {entry!r} is not topic or '
                f'topic:count with a count >= 1')
        waits[node.resolve_topic_name(topic)] = count
    return waits


def vector(name, value, sizes):
    """Return the parameter ``name`` as a finite vector of one of ``sizes`` values."""
    arr = np.asarray(list(value), dtype=float)
    if arr.ndim != 1 or arr.size not in sizes:
        raise PlantSimulatorError(
            f'parameter {name}: expected {" or ".join(map(str, sizes))} values, '
            f'got {arr.size}')
    if not np.all(np.isfinite(arr)):
        raise PlantSimulatorError(f'parameter {name}: values must be finite')
    return arr


def initial_state(cfg, conv):
    """Return the initial plant state (13,) of ``cfg`` in the frame convention ``conv``."""
    att = cfg['initial.orientation']
    if att.size == 3:
        q_conv = rotations.quat_from_euler(att[0], att[1], att[2])
    else:
        if np.linalg.norm(att) < 1e-9:
            raise PlantSimulatorError('parameter initial.orientation: zero quaternion')
        q_conv = np.array([att[3], att[0], att[1], att[2]])
        q_conv = q_conv / np.linalg.norm(q_conv)
    x0 = np.empty(13)
    x0[0:3] = frames.world_position_to_ned(cfg['initial.position'], conv)
    x0[3:7] = frames.quat_to_ned_frd(q_conv, conv)
    x0[7:13] = frames.twist_to_frd(cfg['initial.velocity'], conv)
    return x0


def odometry_covariance(cfg):
    """Return the pose and twist covariances (36 values each) of the ``noise.*`` sigmas."""
    var = [cfg[f'noise.{k}_sigma'] ** 2 for k in ('position', 'orientation',
                                                  'linear_velocity', 'angular_velocity')]
    return tuple(np.diag(np.repeat(v, 3)).ravel() for v in (var[:2], var[2:]))


def thruster_failure(cfg, ideal_actuators, n_thrusters):
    """Return ``(time, indices)`` of the failure to inject, or None."""
    indices = cfg['thruster_failure.indices']
    if indices is None or cfg['thruster_failure.time'] < 0.0:
        return None
    if isinstance(indices, int) and not isinstance(indices, bool):
        indices = [indices]
    if not isinstance(indices, (list, tuple)) and not hasattr(indices, 'tolist'):
        raise PlantSimulatorError(
            f'parameter thruster_failure.indices: expected thruster indices, got '
            f'{indices!r}')
    if ideal_actuators:
        raise PlantSimulatorError(
            'parameter thruster_failure.indices: needs ideal_actuators false (no '
            'thrusters are simulated with ideal actuators)')
    try:
        indices = disabled_indices(list(indices), n_thrusters)
    except ValueError as exc:
        raise PlantSimulatorError(f'parameter {exc}') from None
    return cfg['thruster_failure.time'], indices
