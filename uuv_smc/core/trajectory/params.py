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
Validation of the planner's inputs: pattern parameters and the start state.

Every check raises :class:`~uuv_smc.core.errors.TrajectoryError` naming the parameter.
"""

import math

import numpy as np

from uuv_smc.core.errors import TrajectoryError
from uuv_smc.core.geometry.rotations import quat_normalize
from uuv_smc.core.geometry.state import DesiredState


def param_float(params, name, default=None, positive=False, nonneg=False):
    """
    Return pattern parameter ``name`` as a finite float.

    Parameters
    ----------
    params : dict
        Pattern parameters.
    name : str
        Parameter name.
    default : float, optional
        Value when ``name`` is missing; ``None`` makes the parameter required.
    positive, nonneg : bool
        Require ``> 0`` or ``>= 0``.

    Returns
    -------
    float
        The value.

    Raises
    ------
    TrajectoryError
        Missing, not a number, not finite, or out of range; the message names ``name``.

    """
    value = params.get(name, default)
    if value is None:
        raise TrajectoryError(f'missing pattern parameter {name!r}')
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise TrajectoryError(f'parameter {name!r} must be a number, got {value!r}')
    if not math.isfinite(value):
        raise TrajectoryError(f'parameter {name!r} must be finite, got {value}')
    if positive and value <= 0.0:
        raise TrajectoryError(f'parameter {name!r} must be > 0, got {value}')
    if nonneg and value < 0.0:
        raise TrajectoryError(f'parameter {name!r} must be >= 0, got {value}')
    return value


def param_array(params, name, shape, default=None):
    """
    Return pattern parameter ``name`` as a finite float array of ``shape``.

    Parameters
    ----------
    params : dict
        Pattern parameters.
    name : str
        Parameter name.
    shape : tuple of int
        Wanted shape; a leading ``-1`` accepts any multiple of the remaining size.
    default : array_like, optional
        Value when ``name`` is missing.

    Returns
    -------
    ndarray or None
        The array (reshaped), ``None`` when missing without default.

    Raises
    ------
    TrajectoryError
        Not numeric, wrong number of values or not finite; the message names ``name``.

    """
    value = params.get(name, default)
    if value is None:
        return None
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f'parameter {name!r} must be numeric, got {value!r}')
    if shape[0] == -1:
        if arr.size == 0 or arr.size % int(np.prod(shape[1:])):
            raise TrajectoryError(
                f'parameter {name!r} must hold a multiple of {int(np.prod(shape[1:]))} '
                f'values, got {arr.size}')
        arr = arr.reshape((-1,) + tuple(shape[1:]))
    elif arr.size != int(np.prod(shape)):
        raise TrajectoryError(f'parameter {name!r} must have {int(np.prod(shape))} values, '
                              f'got {arr.size}')
    else:
        arr = arr.reshape(shape)
    if not np.all(np.isfinite(arr)):
        raise TrajectoryError(f'parameter {name!r} must be finite')
    return arr


def check_start(start):
    """
    Return the start state validated, with its quaternion normalised.

    Parameters
    ----------
    start : DesiredState
        The state the plan starts from.

    Returns
    -------
    DesiredState
        A copy with unit ``q``.

    Raises
    ------
    TrajectoryError
        Not a DesiredState, a non-finite field or a zero quaternion.

    """
    if not isinstance(start, DesiredState):
        raise TrajectoryError(f'start must be a DesiredState, got {type(start)}')
    for name in ('p', 'q', 'v', 'w', 'a', 'alpha'):
        if not np.all(np.isfinite(getattr(start, name))):
            raise TrajectoryError(f'start.{name} must be finite')
    try:
        q = quat_normalize(start.q)
    except ValueError as exc:
        raise TrajectoryError(f'start.q: {exc}')
    return DesiredState(p=start.p, q=q, v=start.v, w=start.w, a=start.a, alpha=start.alpha)


def unit_quaternion(q, name):
    """
    Return the quaternion ``q`` normalised.

    Parameters
    ----------
    q : array_like, shape (4,)
        A quaternion parameter.
    name : str
        Its name, for the error message.

    Returns
    -------
    ndarray, shape (4,)
        ``q / |q|``.

    Raises
    ------
    TrajectoryError
        ``|q| < 1e-6``.

    """
    n = float(np.linalg.norm(q))
    if n < 1e-6:
        raise TrajectoryError(f'{name} must be a non-zero quaternion')
    return np.asarray(q, dtype=float) / n
