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
The parameters of the ``smc_controller`` node: their declarations and validation.

:func:`declare_parameters` declares every parameter of the node (in the order of its
``--help`` table, :mod:`uuv_smc.nodes.declarations`) and returns the values read at
start; :func:`candidate` validates a run-time change as a whole by building the
configuration it would produce (a trial controller), which the node then applies.
"""

import numpy as np

from uuv_smc.core.control.builder import DEFAULT_CONTROLLER_TYPE
from uuv_smc.core.control.builder import DEFAULT_VEHICLE
from uuv_smc.core.control.builder import split_parameters
from uuv_smc.core.control.builder import wrench_limits
from uuv_smc.core.control.gains import schema_prefix  # noqa: F401 - re-exported
from uuv_smc.core.control.laws import CONTROLLER_TYPES
from uuv_smc.core.control.laws import GAIN_SCHEMAS
from uuv_smc.core.control.laws import make_controller
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.frames import TWIST_FRAMES
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.model.vehicle_overrides import apply_vehicle_parameters
from uuv_smc.core.model.vehicle_overrides import VEHICLE_PARAMETERS
from uuv_smc.core.model.vehicle_overrides import vehicle_parameters
from uuv_smc.nodes import common
from uuv_smc.nodes import conversions

#: Shortest accepted ``odom_timeout`` (s); below it the watchdog timer alone loads a core.
MIN_ODOM_TIMEOUT = 0.01
WRENCH_OUTPUTS = ('stamped', 'plain')


class SmcControllerError(UuvSmcError):
    """A smc_controller parameter is invalid (the message names the parameter)."""


def declare_parameters(node):
    """
    Declare every parameter of the controller ``node``; return the values at start.

    Parameters
    ----------
    node : rclpy.node.Node
        The node (or the stand-in of :mod:`uuv_smc.nodes.declarations`).

    Returns
    -------
    dict
        The values by name (``frames``, ``controller_type``, ``odom_timeout`` ...),
        ``gains`` (per schema prefix) and ``flat``, the configuration
        :func:`uuv_smc.core.control.builder.build_controller` takes.

    Raises
    ------
    SmcControllerError
        If a parameter is invalid (the message names it).

    """
    cfg = {'frames': common.declare_frame_parameters(node)}
    vehicle_config = node.declare_parameter(
        'vehicle_config', DEFAULT_VEHICLE, common.descriptor(
            'nominal vehicle model: a name in the package config/ folder or a path',
            read_only=True)).value
    controller_type = node.declare_parameter(
        'controller_type', DEFAULT_CONTROLLER_TYPE, common.descriptor(
            'control law: smc (sliding mode), inverse_dynamics (same law without '
            'the robust term), pid (body-frame PID baseline)', read_only=True,
            additional_constraints='one of: ' + ', '.join(CONTROLLER_TYPES))).value
    if controller_type not in CONTROLLER_TYPES:
        raise SmcControllerError(
            f'parameter controller_type: {controller_type!r} is not one of '
            f'{", ".join(CONTROLLER_TYPES)}')
    cfg['controller_type'] = controller_type
    cfg['odom_timeout'] = common.declare_numeric(
        node, 'odom_timeout', 0.5, common.descriptor(
            'odometry older than this (node clock, s) -> zero wrench',
            float_range=(MIN_ODOM_TIMEOUT, 3600.0)))
    cfg['zero_wrench_rate'] = common.declare_numeric(
        node, 'zero_wrench_rate', 10.0, common.descriptor(
            'rate of the zero wrench published while odometry is missing (Hz)',
            float_range=(0.1, 1000.0), read_only=True))
    cfg['max_lead_ns'] = int(conversions.NS_PER_S * common.declare_numeric(
        node, 'max_stamp_lead', 0.5, common.descriptor(
            'odometry stamped more than this ahead of the node clock (s) is dropped, so '
            'one future stamp cannot make the following valid messages stale',
            float_range=(0.0, 3600.0), read_only=True)))
    cfg['max_trajectory_points'] = common.declare_numeric(
        node, 'max_trajectory_points', 20000, common.descriptor(
            'a trajectory with more points is refused before it is deserialized',
            int_range=(2, 10_000_000), read_only=True))
    cfg['desired_pose_decimation'] = common.declare_numeric(
        node, 'desired_pose_decimation', 1, common.descriptor(
            'publish ~/desired_pose (the pose tracked, stamped like the odometry it '
            'answers) for every n-th answer; 1 = every answer',
            int_range=(1, 1_000_000), read_only=True))
    cfg['start_enabled'] = node.declare_parameter(
        'start_enabled', True, common.descriptor(
            'start armed (true) or disarmed (false, zero wrench until ~/enable)',
            read_only=True)).value
    cfg['thruster_allocation'] = node.declare_parameter(
        'thruster_allocation', False, common.descriptor(
            'also publish thruster_cmd (one force per thruster, N)',
            read_only=True)).value
    cfg['odom_reliability'] = node.declare_parameter(
        'odom_reliability', 'best_effort', common.descriptor(
            'QoS reliability of the odometry subscription: best_effort connects to '
            'both reliable and best-effort (sensor-data) publishers',
            read_only=True, additional_constraints='one of: reliable, best_effort')).value
    cfg['odom_twist_frame'] = declare_choice(
        node, 'odom_twist_frame', 'child', TWIST_FRAMES,
        'frame of the odometry twist: child (child_frame_id, as nav_msgs/Odometry '
        'specifies) or world (header.frame_id, as the pose_gt of uuv_simulator and '
        'Plankton)')
    cfg['wrench_output'] = declare_choice(
        node, 'wrench_output', 'stamped', WRENCH_OUTPUTS,
        'message of cmd_wrench: stamped (geometry_msgs/WrenchStamped, stamp of the '
        'odometry it answers) or plain (geometry_msgs/Wrench, as vortex-auv and '
        'several thruster managers take)')

    # The file's values are the defaults of the vehicle.* parameters.
    for name, value in vehicle_parameters(load_vehicle(vehicle_config)).items():
        desc, read_only = VEHICLE_PARAMETERS[name]
        common.declare_numeric(node, 'vehicle.' + name, value,
                               common.descriptor(desc, read_only=read_only))
    cfg['gains'] = {prefix: declare_gains(node, prefix) for prefix in GAIN_SCHEMAS}
    flat = {'vehicle_config': vehicle_config, 'controller_type': controller_type}
    flat.update({'vehicle.' + n: node.get_parameter('vehicle.' + n).value
                 for n in VEHICLE_PARAMETERS})
    flat.update({f'{prefix}.{n}': v for prefix, gains in cfg['gains'].items()
                 for n, v in gains.items()})
    flat['thrusters.disabled'] = declare_disabled(node)
    cfg['flat'] = flat
    return cfg


def declare_disabled(node):
    """Declare ``thrusters.disabled``; return the indices at start (list of int)."""
    value = node.declare_parameter('thrusters.disabled', None, common.descriptor(
        "failed thrusters (indices into the vehicle file's thruster list, 0-based): the "
        'wrench is allocated over the others and saturated to their limits; refused '
        'when the rest cannot control every DOF (integer array, optional)',
        dynamic_typing=True)).value
    return disabled_list(value)


def disabled_list(value):
    """Return a ``thrusters.disabled`` value as a list; raise SmcControllerError if not one."""
    if value is None:
        return []
    if isinstance(value, int) and not isinstance(value, bool):
        return [value]
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        return list(value)
    raise SmcControllerError(
        f'parameter thrusters.disabled: expected thruster indices, got {value!r}')


def declare_choice(node, name, default, choices, description):
    """Declare a read-only string parameter of ``choices``; return its checked value."""
    value = node.declare_parameter(name, default, common.descriptor(
        description, read_only=True,
        additional_constraints='one of: ' + ', '.join(choices))).value
    if value not in choices:
        raise SmcControllerError(
            f'parameter {name}: {value!r} is not one of {", ".join(choices)}')
    return value


def declare_gains(node, prefix):
    """Declare the gains of the schema ``prefix`` (``smc.*``, ``pid.*``); return them."""
    gains = {}
    for name, spec in GAIN_SCHEMAS[prefix].items():
        kwargs = {}
        constraints = ''
        if spec.kind == 'float':
            lo = -np.inf if spec.min is None else spec.min
            hi = np.inf if spec.max is None else spec.max
            kwargs['float_range'] = (lo, hi)
            default = float(spec.default)
        elif spec.kind == 'float6':
            constraints = '6 values [X, Y, Z, K, M, N]'
            if spec.min is not None or spec.max is not None:
                constraints += f', each in [{spec.min}, {spec.max}]'
            default = [float(v) for v in spec.default]
        elif spec.kind == 'bool':
            default = bool(spec.default)
        else:
            default = str(spec.default)
            if spec.choices:
                constraints = 'one of: ' + ', '.join(spec.choices)
        value = common.declare_numeric(
            node, f'{prefix}.{name}', default, common.descriptor(
                spec.description, additional_constraints=constraints, **kwargs))
        gains[name] = list(value) if spec.kind == 'float6' else value
    return gains


def split_updates(params):
    """Sort parameter updates into gains per schema, vehicle values and others."""
    values = {}
    for param in params:
        value = param.value
        if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
            value = list(value)
        values[param.name] = value
    return split_parameters(values)


def candidate(node, params):
    """
    Build the configuration ``params`` would give the controller ``node``.

    Returns
    -------
    tuple
        ``(gains per schema, new nominal vehicle or None, odom_timeout, allocation)``,
        ``allocation`` being ``(allocator, wrench limits)`` or None (unchanged).

    Raises
    ------
    ValueError
        If the change is invalid (the message names the parameter).

    """
    gains, vehicle_values, other = split_updates(params)
    for prefix, changes in gains.items():
        for name, value in changes.items():
            spec = GAIN_SCHEMAS[prefix][name]
            if spec.kind == 'float' and isinstance(value, int) \
                    and not isinstance(value, bool):
                changes[name] = float(value)
    new_gains = {prefix: dict(node._gains[prefix], **gains[prefix])
                 for prefix in GAIN_SCHEMAS}
    vehicle = node._vehicle
    if vehicle_values:
        vehicle = apply_vehicle_parameters(vehicle, vehicle_values)
    allocation = None
    limits = node._limits
    if 'thrusters.disabled' in other:
        if node._allocator is None:
            raise SmcControllerError(
                f'parameter thrusters.disabled: vehicle {node._vehicle.name!r} has no '
                f'thrusters')
        allocation = wrench_limits(vehicle, disabled_list(other['thrusters.disabled']))
        limits = allocation[1]
    odom_timeout = node._odom_timeout
    if 'odom_timeout' in other:
        odom_timeout = other['odom_timeout']
        if not isinstance(odom_timeout, float) or not odom_timeout >= MIN_ODOM_TIMEOUT:
            raise SmcControllerError(
                f'odom_timeout must be a number of seconds >= {MIN_ODOM_TIMEOUT:g}')
    # A trial controller validates every gain and the nominal model together.
    controller_type = node._controller_type
    make_controller(controller_type, vehicle, new_gains[schema_prefix(controller_type)],
                    limits)
    for prefix in GAIN_SCHEMAS:
        if prefix != schema_prefix(controller_type) and gains[prefix]:
            make_controller(prefix, vehicle, new_gains[prefix], limits)
    return new_gains, (vehicle if vehicle_values else None), odom_timeout, allocation
