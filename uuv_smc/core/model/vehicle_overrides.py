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
The flat ``vehicle.*`` parameters of a vehicle: read from it, and applied to it as overrides.

These are the ``vehicle.*`` ROS parameters of ``smc_controller`` and of its parameter
files (the nominal model the controller uses); :func:`apply_vehicle_parameters` returns
a new :class:`~uuv_smc.core.model.vehicle.VehicleParams`, validated again.
"""

import numpy as np
from uuv_smc.core.errors import VehicleConfigError

__all__ = ['VEHICLE_PARAMETERS', 'vehicle_parameters', 'apply_vehicle_parameters',
           'vehicle_changes']

#: The ``vehicle.*`` parameters of ``smc_controller`` (and of its parameter files):
#: field name -> (description, read_only). Matrices are given row-major, or as their
#: diagonal when the matrix is diagonal; the geometry ``r_g``, ``r_b`` is read-only.
VEHICLE_PARAMETERS = {
    'mass': ('rigid-body mass m (kg)', False),
    'volume': ('displaced volume (m^3)', False),
    'rho': ('water density (kg/m^3)', False),
    'gravity': ('gravitational acceleration (m/s^2)', False),
    'inertia': ('inertia tensor about the CG, body FRD (kg m^2): 3 values (diagonal) or '
                '9 (row-major)', False),
    'added_mass': ('added mass M_A (kg, kg m, kg m^2): 6 values (diagonal) or 36 '
                   '(row-major)', False),
    'linear_damping': ('linear damping magnitudes D_l: 6 values (diagonal) or 36 '
                       '(row-major)', False),
    'quadratic_damping': ('quadratic damping magnitudes D_q diagonal (6 values)', False),
    'r_g': ('centre of gravity in the body FRD frame (m); geometry, read-only', True),
    'r_b': ('centre of buoyancy in the body FRD frame (m); geometry, read-only', True),
}
_SCALAR_FIELDS = ('mass', 'volume', 'rho', 'gravity')
_MATRIX_FIELDS = {'inertia': 3, 'added_mass': 6, 'linear_damping': 6}
_GEOMETRY_FIELDS = tuple(k for k, (_, read_only) in VEHICLE_PARAMETERS.items() if read_only)


def _matrix_param(matrix):
    """Return a matrix as its diagonal if it is diagonal, else row-major, as floats."""
    m = np.asarray(matrix, dtype=float)
    if np.count_nonzero(m - np.diag(np.diag(m))) == 0:
        return [float(v) for v in np.diag(m)]
    return [float(v) for v in m.ravel()]


def vehicle_parameters(vehicle):
    """
    Return the :data:`VEHICLE_PARAMETERS` values of a vehicle, as parameter values.

    Parameters
    ----------
    vehicle : VehicleParams
        The vehicle.

    Returns
    -------
    dict
        Field name to float or list of floats (matrices as their diagonal when diagonal,
        else row-major); the inverse of :func:`vehicle_changes`.

    """
    values = {name: float(getattr(vehicle, name)) for name in _SCALAR_FIELDS}
    values.update({name: _matrix_param(getattr(vehicle, name)) for name in _MATRIX_FIELDS})
    for name in ('quadratic_damping',) + _GEOMETRY_FIELDS:
        values[name] = [float(v) for v in np.asarray(getattr(vehicle, name))]
    return {name: values[name] for name in VEHICLE_PARAMETERS}


def apply_vehicle_parameters(vehicle, values, prefix='vehicle.'):
    """
    Return ``vehicle`` with the ``vehicle.*`` parameter values applied.

    Parameters
    ----------
    vehicle : VehicleParams
        The vehicle of the file (``vehicle_config``).
    values : dict
        Field name (without ``prefix``) to value; names not in
        :data:`VEHICLE_PARAMETERS` are ignored.
    prefix : str
        Prefix of the names in error messages.

    Returns
    -------
    VehicleParams
        ``vehicle`` itself when nothing changes, else a validated copy.

    Raises
    ------
    VehicleConfigError
        A value of the wrong size or type, or a geometry value (``r_g``, ``r_b``) that
        differs from the file's (geometry cannot be overridden).

    """
    for name in _GEOMETRY_FIELDS:
        if name not in values:
            continue
        try:
            value = np.asarray(values[name], dtype=float)
        except (TypeError, ValueError):
            value = None
        if value is None or value.shape != (3,) or \
                not np.allclose(value, getattr(vehicle, name)):
            raise VehicleConfigError(
                f'parameter {prefix}{name} is geometry of the vehicle file and '
                f'cannot be overridden; edit the vehicle file instead')
    changes = vehicle_changes(values, prefix)
    return vehicle.replace(**changes) if changes else vehicle


def vehicle_changes(values, prefix='vehicle.'):
    """
    Convert flat parameter values into :meth:`VehicleParams.replace` arguments.

    The form of the ``vehicle.*`` parameters of ``smc_controller`` (and of its parameter
    files): scalars ``mass``, ``volume``, ``rho``, ``gravity``; ``inertia`` as 3
    (diagonal) or 9 (row-major) values, ``added_mass`` and ``linear_damping`` as 6 or 36,
    ``quadratic_damping`` as 6. Other names are ignored.

    Parameters
    ----------
    values : dict
        Field name (without ``prefix``) to value.
    prefix : str
        Prefix of the names in error messages.

    Returns
    -------
    dict
        Keyword arguments for :meth:`VehicleParams.replace` (which validates them).

    Raises
    ------
    VehicleConfigError
        A value of the wrong size or type; the message names the parameter.

    """
    changes = {}
    for name, value in values.items():
        try:
            if name in _SCALAR_FIELDS:
                changes[name] = float(value)
                continue
            arr = np.asarray(list(np.ravel(value)), dtype=float)
        except (TypeError, ValueError):
            raise VehicleConfigError(f'{prefix}{name}: expected numbers, got {value!r}')
        if name in _MATRIX_FIELDS:
            n = _MATRIX_FIELDS[name]
            if arr.size == n:
                changes[name] = np.diag(arr)
            elif arr.size == n * n:
                changes[name] = arr.reshape(n, n)
            else:
                raise VehicleConfigError(
                    f'{prefix}{name}: expected {n} (diagonal) or {n * n} (row-major) '
                    f'values, got {arr.size}')
        elif name == 'quadratic_damping':
            if arr.size != 6:
                raise VehicleConfigError(f'{prefix}{name}: expected 6 values, got {arr.size}')
            changes[name] = arr
    return changes
