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
The vehicle file loader: a vehicle description dictionary or YAML file to VehicleParams.

A vehicle file (see ``config/*.yaml``) gives the rigid-body data, the hydrodynamic
derivatives and the thruster layout of one vehicle in SI units, in the core's body frame
FRD; a file may declare ``body_frame: flu`` when its numbers are written in
Forward-Left-Up (as the published RexROV data is) and they are converted on load with
``T = diag(1, -1, -1, 1, -1, -1)``. A single field may state its own frame,
``added_mass: {frame: frd, value: [...]}``, when its source applies it in another frame
than the rest of the file (uuv_simulator's RexROV added mass is such a field). The values
are validated by :class:`~uuv_smc.core.model.vehicle.VehicleParams`.
"""

import numpy as np
from uuv_smc.core.errors import VehicleConfigError
from uuv_smc.core.model.vehicle import _matrix
from uuv_smc.core.model.vehicle import _vector
from uuv_smc.core.model.vehicle import Thruster
from uuv_smc.core.model.vehicle import VehicleParams
import yaml

__all__ = ['vehicle_from_dict', 'load_vehicle', 'BODY_FRAMES']

BODY_FRAMES = ('frd', 'flu')
_FLU_TO_FRD3 = np.array([1.0, -1.0, -1.0])
_FLU_TO_FRD6 = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
_TOP_KEYS = {'name', 'body_frame', 'mass', 'volume', 'rho', 'gravity', 'r_g', 'r_b',
             'inertia', 'added_mass', 'linear_damping', 'quadratic_damping', 'thrusters',
             'thruster_defaults', 'description'}
_REQUIRED = ('mass', 'volume', 'rho', 'gravity', 'r_g', 'r_b', 'inertia', 'added_mass',
             'linear_damping', 'quadratic_damping')
_THRUSTER_KEYS = {'position', 'direction', 'min_thrust', 'max_thrust', 'time_constant',
                  'name'}


def vehicle_from_dict(d, source='<dict>'):
    """
    Build validated :class:`VehicleParams` from a vehicle description dictionary.

    Parameters
    ----------
    d : dict
        Keys: ``name``, ``body_frame`` (``frd`` default or ``flu``: the frame of every
        vector and matrix that does not state its own as ``{frame: ..., value: ...}``),
        ``mass``,
        ``volume``, ``rho``, ``gravity``, ``r_g``, ``r_b``, ``inertia`` (3 numbers or 3x3),
        ``added_mass`` and ``linear_damping`` (6 numbers or 6x6), ``quadratic_damping``
        (6 numbers), ``thrusters`` (list of dicts with ``position``, ``direction``,
        ``min_thrust``, ``max_thrust``, ``time_constant``) and optional
        ``thruster_defaults`` (values used when a thruster entry omits them).
    source : str
        Name used in error messages (the file path).

    Returns
    -------
    VehicleParams
        Parameters in body FRD.

    Raises
    ------
    VehicleConfigError
        If a field is missing, unknown or invalid; the message names it.

    """
    where = f'{source}: '
    if not isinstance(d, dict):
        raise VehicleConfigError(where + f'expected a mapping, got {type(d).__name__}')
    unknown = sorted(set(d) - _TOP_KEYS)
    if unknown:
        raise VehicleConfigError(where + f'unknown field(s) {unknown}')
    missing = [k for k in _REQUIRED if k not in d]
    if missing:
        raise VehicleConfigError(where + f'missing field(s) {missing}')
    frame = d.get('body_frame', 'frd')
    if frame not in BODY_FRAMES:
        raise VehicleConfigError(where + f'body_frame: must be one of {BODY_FRAMES}, '
                                 f'got {frame!r}')
    try:
        r_g, flu = _framed(d, 'r_g', frame)
        r_g = _vector(r_g, 3, 'r_g') * (_FLU_TO_FRD3 if flu else 1.0)
        r_b, flu = _framed(d, 'r_b', frame)
        r_b = _vector(r_b, 3, 'r_b') * (_FLU_TO_FRD3 if flu else 1.0)
        inertia, flu = _framed(d, 'inertia', frame)
        inertia = _to_frd(_matrix(inertia, 3, 'inertia'), _FLU_TO_FRD3, flu)
        added, flu = _framed(d, 'added_mass', frame)
        added = _to_frd(_matrix(added, 6, 'added_mass'), _FLU_TO_FRD6, flu)
        lin, flu = _framed(d, 'linear_damping', frame)
        lin = _to_frd(_matrix(lin, 6, 'linear_damping'), _FLU_TO_FRD6, flu)
        quad, _ = _framed(d, 'quadratic_damping', frame)  # diagonal: the same in both
        thrusters = _thrusters_from_list(d.get('thrusters', []),
                                         d.get('thruster_defaults', {}) or {},
                                         frame == 'flu')
    except VehicleConfigError as exc:
        raise VehicleConfigError(where + str(exc)) from None
    return VehicleParams(
        name=str(d.get('name', '')), mass=d['mass'], volume=d['volume'], rho=d['rho'],
        gravity=d['gravity'], r_g=r_g, r_b=r_b, inertia=inertia, added_mass=added,
        linear_damping=lin, quadratic_damping=quad,
        thrusters=thrusters, source=str(source))


def _framed(d, key, default_frame):
    """
    Return ``(value, is_flu)`` of field ``key``, given plainly or as ``{frame, value}``.

    A field written as a mapping ``{frame: frd|flu, value: ...}`` states its own frame
    (the RexROV's added mass is given in FRD, as uuv_simulator applies it, while its
    geometry is FLU); a plain value is in the file's ``body_frame``.
    """
    value = d[key]
    frame = default_frame
    if isinstance(value, dict):
        unknown = sorted(set(value) - {'frame', 'value'})
        if unknown or 'value' not in value:
            raise VehicleConfigError(
                f'{key}: a mapping must have the keys frame and value, got {sorted(value)}')
        frame = value.get('frame', default_frame)
        if frame not in BODY_FRAMES:
            raise VehicleConfigError(f'{key}.frame: must be one of {BODY_FRAMES}, '
                                     f'got {frame!r}')
        value = value['value']
    return value, frame == 'flu'


def _to_frd(matrix, flip, flu):
    """Return ``T A T`` (FLU to FRD, ``T = diag(flip)``) if ``flu``, else ``A``."""
    return flip[:, None] * matrix * flip[None, :] if flu else matrix


def _thrusters_from_list(items, defaults, flu):
    if not isinstance(items, (list, tuple)):
        raise VehicleConfigError(f'thrusters: expected a list, got {type(items).__name__}')
    if not isinstance(defaults, dict):
        raise VehicleConfigError('thruster_defaults: expected a mapping')
    bad = sorted(set(defaults) - (_THRUSTER_KEYS - {'position', 'direction', 'name'}))
    if bad:
        raise VehicleConfigError(f'thruster_defaults: unknown field(s) {bad}')
    out = []
    for i, item in enumerate(items):
        label = f'thrusters[{i}]'
        if not isinstance(item, dict):
            raise VehicleConfigError(f'{label}: expected a mapping')
        entry = dict(defaults)
        entry.update(item)
        unknown = sorted(set(entry) - _THRUSTER_KEYS)
        if unknown:
            raise VehicleConfigError(f'{label}: unknown field(s) {unknown}')
        missing = [k for k in ('position', 'direction', 'min_thrust', 'max_thrust')
                   if k not in entry]
        if missing:
            raise VehicleConfigError(f'{label}: missing field(s) {missing}')
        try:
            pos = _vector(entry['position'], 3, 'position')
            direction = _vector(entry['direction'], 3, 'direction')
            if flu:
                pos, direction = pos * _FLU_TO_FRD3, direction * _FLU_TO_FRD3
            out.append(Thruster(position=pos, direction=direction,
                                min_thrust=entry['min_thrust'],
                                max_thrust=entry['max_thrust'],
                                time_constant=entry.get('time_constant', 0.0),
                                name=entry.get('name', f'thruster_{i}')))
        except VehicleConfigError as exc:
            raise VehicleConfigError(f'{label}.{exc}') from None
    return tuple(out)


def load_vehicle(name_or_path):
    """
    Load and validate a vehicle YAML file.

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A file path or the name of a file in the package's ``config/`` folder
        (``'bluerov2_heavy'``), resolved by :func:`uuv_smc.core.config.resolve_config`.

    Returns
    -------
    VehicleParams
        The validated parameters (body FRD).

    Raises
    ------
    VehicleConfigError
        If the file cannot be parsed or a field is invalid (the message names the file
        and the field).
    uuv_smc.core.config.ConfigNotFoundError
        If no such file exists.

    """
    from uuv_smc.core.config import resolve_config
    path = resolve_config(name_or_path)
    try:
        with open(path, 'r', encoding='utf-8') as f:
            data = yaml.safe_load(f)
    except yaml.YAMLError as exc:
        raise VehicleConfigError(f'{path}: not valid YAML: {exc}') from None
    if isinstance(data, dict) and 'name' not in data:
        data = dict(data, name=path.stem)
    return vehicle_from_dict(data, source=str(path))
