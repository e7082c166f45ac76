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
Build a controller from the ``smc_controller`` parameters (the one place that does).

The node, the offline replay (``evaluate_bag --replay``), the closed-loop simulation, the
demo and the tuning script all build their controller, its nominal vehicle and its wrench
limits here, from the flat parameter dict of the node (the names of a
``config/smc_*.yaml`` file: ``vehicle_config``, ``controller_type``, ``smc.*``,
``pid.*``, ``vehicle.*``), so that an offline result is the node's result.
"""

from dataclasses import dataclass

import numpy as np

from uuv_smc.core.control.gains import schema_prefix
from uuv_smc.core.control.laws import CONTROLLER_TYPES
from uuv_smc.core.control.laws import GAIN_SCHEMAS
from uuv_smc.core.control.laws import make_controller
from uuv_smc.core.control.laws import validate_gains
from uuv_smc.core.errors import ControllerConfigError
from uuv_smc.core.errors import ThrusterFailureError
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.model.vehicle_overrides import apply_vehicle_parameters

__all__ = ['ControllerBuild', 'DEFAULT_VEHICLE', 'DEFAULT_CONTROLLER_TYPE',
           'build_controller', 'nominal_vehicle', 'split_parameters', 'wrench_limits',
           'load_controller_config']

#: Defaults of the node's ``vehicle_config`` and ``controller_type`` parameters.
DEFAULT_VEHICLE = 'bluerov2_heavy'
DEFAULT_CONTROLLER_TYPE = 'smc'


@dataclass(frozen=True)
class ControllerBuild:
    """
    A controller built from parameters, with what it was built from.

    Attributes
    ----------
    controller : uuv_smc.core.control.Controller
        The controller, freshly reset.
    controller_type : str
        ``'smc'``, ``'inverse_dynamics'`` or ``'pid'``.
    vehicle : uuv_smc.core.model.vehicle.VehicleParams
        Its nominal vehicle (``vehicle_config`` with the ``vehicle.*`` overrides).
    wrench_limits : ndarray, shape (6,), or None
        The wrench limits of the vehicle's thrusters (None: a vehicle without thrusters).
    allocator : uuv_smc.core.model.thrusters.ThrusterAllocator or None
        The allocator of the vehicle's thrusters (None without thrusters).

    """

    controller: object
    controller_type: str
    vehicle: object
    wrench_limits: object
    allocator: object


def split_parameters(params):
    """
    Sort flat ``smc_controller`` parameters into gains, vehicle values and the rest.

    Parameters
    ----------
    params : dict
        Dotted parameter names to values (:func:`uuv_smc.core.config.read_ros_params`).

    Returns
    -------
    tuple
        ``(gains, vehicle, other)``: ``gains`` maps each schema of
        :data:`~uuv_smc.core.control.GAIN_SCHEMAS` (``'smc'``, ``'pid'``) to a dict of
        its gains, ``vehicle`` the ``vehicle.*`` values without the prefix, ``other``
        every other name.

    """
    gains = {prefix: {} for prefix in GAIN_SCHEMAS}
    vehicle = {}
    other = {}
    for name, value in params.items():
        head, _, tail = name.partition('.')
        if tail and head in gains:
            gains[head][tail] = value
        elif tail and head == 'vehicle':
            vehicle[tail] = value
        else:
            other[name] = value
    return gains, vehicle, other


def wrench_limits(vehicle, disabled=()):
    """
    Return the thruster allocator and wrench limits of a vehicle.

    Parameters
    ----------
    vehicle : uuv_smc.core.model.vehicle.VehicleParams
        The vehicle.
    disabled : sequence of int
        Failed thrusters (``thrusters.disabled``): the allocator leaves them out and the
        limits are those of the rest (:func:`uuv_smc.core.model.thrusters.allocator_without`).

    Returns
    -------
    tuple
        ``(allocator, limits)``: a :class:`~uuv_smc.core.model.thrusters.ThrusterAllocator`
        and its ``wrench_limits`` (6,) as floats, or ``(None, None)`` for a vehicle
        without thrusters.

    Raises
    ------
    uuv_smc.core.errors.ThrusterFailureError
        If ``disabled`` names an invalid index, is given for a vehicle without
        thrusters, or leaves a DOF uncontrollable.

    """
    disabled = list(disabled or ())
    if not getattr(vehicle, 'thrusters', None):
        if disabled:
            raise ThrusterFailureError(
                f'thrusters.disabled: vehicle {vehicle.name!r} has no thrusters')
        return None, None
    from uuv_smc.core.model.thrusters import allocator_without
    allocator = allocator_without(vehicle.thrusters, disabled)
    return allocator, np.asarray(allocator.wrench_limits, dtype=float)


def nominal_vehicle(params):
    """
    Return the nominal vehicle named by the parameters, with its ``vehicle.*`` overrides.

    Parameters
    ----------
    params : dict
        Flat ``smc_controller`` parameters; ``vehicle_config`` defaults to
        :data:`DEFAULT_VEHICLE`.

    Returns
    -------
    uuv_smc.core.model.vehicle.VehicleParams

    Raises
    ------
    uuv_smc.core.errors.VehicleConfigError
        An invalid vehicle file or ``vehicle.*`` value, or a geometry override.

    """
    vehicle = load_vehicle(params.get('vehicle_config', DEFAULT_VEHICLE))
    return apply_vehicle_parameters(vehicle, split_parameters(params)[1])


def build_controller(params, controller_type=None):
    """
    Build the controller, its nominal vehicle and its wrench limits, as the node does.

    Parameters
    ----------
    params : dict
        Flat ``smc_controller`` parameters (names as declared by the node):
        ``vehicle_config``, ``controller_type`` (default
        :data:`DEFAULT_CONTROLLER_TYPE`), the gains ``smc.*`` (also used by
        ``inverse_dynamics``) or ``pid.*`` (missing ones take the defaults) and the
        ``vehicle.*`` overrides of the nominal model (:func:`nominal_vehicle`) and the
        failed thrusters ``thrusters.disabled`` (:func:`wrench_limits`). Other names are
        ignored.
    controller_type : str, optional
        Overrides ``params['controller_type']`` (as ``-p controller_type:=pid``).

    Returns
    -------
    ControllerBuild

    Raises
    ------
    ControllerConfigError
        Unknown controller type or an invalid gain (the message names it).
    uuv_smc.core.errors.VehicleConfigError
        An invalid vehicle file or ``vehicle.*`` value.
    uuv_smc.core.errors.ThrusterFailureError
        Invalid ``thrusters.disabled``.

    """
    ctype = str(controller_type or params.get('controller_type', DEFAULT_CONTROLLER_TYPE))
    if ctype not in CONTROLLER_TYPES:
        raise ControllerConfigError(
            f'parameter controller_type: {ctype!r} is not one of {", ".join(CONTROLLER_TYPES)}')
    gains = split_parameters(params)[0][schema_prefix(ctype)]
    vehicle = nominal_vehicle(params)
    allocator, limits = wrench_limits(vehicle, params.get('thrusters.disabled') or ())
    controller = make_controller(ctype, vehicle, gains, limits, allocator)
    return ControllerBuild(controller, ctype, vehicle, limits, allocator)


def load_controller_config(name_or_path):
    """
    Read a controller parameters file (``config/smc_*.yaml``, ROS params format).

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A file path or a name in the package's ``config/`` folder
        (``'smc_bluerov2_heavy'``).

    Returns
    -------
    dict
        ``vehicle_config`` (str), ``controller_type`` (str) and the validated gains
        ``smc`` and ``pid`` (complete dicts; ``inverse_dynamics`` uses ``smc``) of
        the ``/**`` (or single node) section's ``ros__parameters``.

    Raises
    ------
    ControllerConfigError
        If the file has no ``ros__parameters`` or holds an invalid gain.

    """
    from uuv_smc.core.config import read_ros_params
    from uuv_smc.core.config import resolve_config
    path = resolve_config(name_or_path)
    try:
        flat = read_ros_params(path)
    except UuvSmcError as exc:
        raise ControllerConfigError(str(exc)) from None
    gains, _, other = split_parameters(flat)
    ctype = other.get('controller_type', DEFAULT_CONTROLLER_TYPE)
    if ctype not in CONTROLLER_TYPES:
        raise ControllerConfigError(
            f'controller_type: {ctype!r} is not one of {CONTROLLER_TYPES}')
    try:
        out = {'vehicle_config': str(other.get('vehicle_config', '')),
               'controller_type': ctype,
               'smc': validate_gains('smc', gains['smc']),
               'pid': validate_gains('pid', gains['pid'])}
    except ControllerConfigError as exc:
        raise ControllerConfigError(f'{path}: {exc}') from None
    return out
