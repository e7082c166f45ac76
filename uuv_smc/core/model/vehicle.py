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
Validated vehicle parameters and the vehicle YAML loader.

A vehicle file (see ``config/*.yaml``) gives the rigid-body data, the hydrodynamic
derivatives and the thruster layout of one vehicle in SI units. All values are stored in
the core's body frame FRD with the origin {b} at the vehicle reference point (the CG for
the bundled vehicles); a file may declare ``body_frame: flu`` when its numbers are
written in Forward-Left-Up (as the published RexROV data is) and they are converted on
load with ``T = diag(1, -1, -1, 1, -1, -1)``. A single field may state its own frame,
``added_mass: {frame: frd, value: [...]}``, when its source applies it in another frame
than the rest of the file (uuv_simulator's RexROV added mass is such a field).

Rigid-body mass matrix, Fossen 2021 eq. 3.44 with the inertia ``I_g`` given about the CG::

    M_RB = [[m I3,      -m S(r_g)],
            [m S(r_g),  I_g - m S(r_g)^2]]

Damping coefficients are positive magnitudes (``D_lin = -diag(X_u, Y_v, ...)`` in
Fossen's sign convention), and the added mass ``M_A`` is likewise positive
(``M_A = -diag(X_udot, ...)``).
"""

from dataclasses import dataclass, field, replace as dc_replace
from functools import cached_property
import math

import numpy as np
from uuv_smc.core.errors import VehicleConfigError
from uuv_smc.core.geometry.rotations import skew
import yaml

__all__ = ['Thruster', 'VehicleParams', 'vehicle_from_dict', 'load_vehicle',
           'rigid_body_mass_matrix', 'vehicle_changes', 'vehicle_parameters',
           'apply_vehicle_parameters', 'VEHICLE_PARAMETERS', 'BODY_FRAMES']

BODY_FRAMES = ('frd', 'flu')
SYMMETRY_RTOL = 1e-3
DIRECTION_TOL = 1e-3
_FLU_TO_FRD3 = np.array([1.0, -1.0, -1.0])
_FLU_TO_FRD6 = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def _readonly(arr):
    arr.setflags(write=False)
    return arr


def _vector(value, n, what):
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise VehicleConfigError(f'{what}: expected {n} numbers, got {value!r}') from exc
    if arr.shape != (n,):
        raise VehicleConfigError(f'{what}: expected {n} numbers, got shape {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise VehicleConfigError(f'{what}: values must be finite, got {arr.tolist()}')
    return arr


def _scalar(value, what):
    if isinstance(value, bool):
        raise VehicleConfigError(f'{what}: expected a number, got {value!r}')
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise VehicleConfigError(f'{what}: expected a number, got {value!r}') from exc
    if not math.isfinite(x):
        raise VehicleConfigError(f'{what}: must be finite, got {x}')
    return x


def _matrix(value, n, what, allow_diagonal=True):
    """Return an (n, n) float matrix from n numbers (diagonal) or an n x n nested list."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise VehicleConfigError(
            f'{what}: expected {n} numbers or an {n}x{n} matrix, got {value!r}') from exc
    if allow_diagonal and arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise VehicleConfigError(
            f'{what}: expected {n} numbers (diagonal) or an {n}x{n} matrix, '
            f'got shape {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise VehicleConfigError(f'{what}: values must be finite')
    return arr


def _symmetrise(arr, what):
    """Return ``(A + A^T)/2``; reject an asymmetry above SYMMETRY_RTOL relative."""
    scale = max(float(np.max(np.abs(arr))), 1e-300)
    asym = float(np.max(np.abs(arr - arr.T)))
    if asym > SYMMETRY_RTOL * scale:
        raise VehicleConfigError(
            f'{what}: matrix must be symmetric (max |A - A^T| = {asym:.6g} exceeds '
            f'{SYMMETRY_RTOL:g} x max |A| = {SYMMETRY_RTOL * scale:.6g})')
    return 0.5 * (arr + arr.T)


def _require_positive_definite(arr, what):
    try:
        np.linalg.cholesky(arr)
    except np.linalg.LinAlgError:
        eig = np.linalg.eigvalsh(arr)
        raise VehicleConfigError(
            f'{what}: matrix must be positive definite (smallest eigenvalue '
            f'{eig.min():.6g})') from None


def rigid_body_mass_matrix(mass, inertia_cg, r_g):
    """
    Return the rigid-body mass matrix about the body origin (Fossen 2021 eq. 3.44).

    Parameters
    ----------
    mass : float
        Vehicle mass m (kg).
    inertia_cg : array_like, shape (3, 3)
        Inertia dyadic about the centre of gravity, body axes (kg m^2).
    r_g : array_like, shape (3,)
        CG position relative to the body origin (m).

    Returns
    -------
    ndarray, shape (6, 6)
        ``[[m I, -m S(r_g)], [m S(r_g), I_g - m S(r_g)^2]]`` (parallel-axis theorem in the
        lower-right block, eq. 3.35).

    """
    S = skew(np.asarray(r_g, dtype=float))
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[:3, 3:] = -mass * S
    M[3:, :3] = mass * S
    M[3:, 3:] = np.asarray(inertia_cg, dtype=float) - mass * S @ S
    return M


@dataclass(frozen=True, eq=False)
class Thruster:
    """
    One fixed thruster.

    Attributes
    ----------
    position : ndarray, shape (3,)
        Point of action relative to the body origin, body FRD (m).
    direction : ndarray, shape (3,)
        Unit direction of positive thrust, body FRD (normalised on construction when
        within 1e-3 of unit length).
    min_thrust : float
        Largest reverse thrust (N, ``<= 0``).
    max_thrust : float
        Largest forward thrust (N, ``> 0``).
    time_constant : float
        First-order lag time constant (s, ``>= 0``; 0 means instantaneous).
    name : str
        Optional label.

    """

    position: np.ndarray
    direction: np.ndarray
    min_thrust: float
    max_thrust: float
    time_constant: float = 0.0
    name: str = ''

    def __post_init__(self):
        pos = _vector(self.position, 3, 'position')
        d = _vector(self.direction, 3, 'direction')
        n = float(np.linalg.norm(d))
        if abs(n - 1.0) > DIRECTION_TOL:
            raise VehicleConfigError(
                f'direction: must be a unit vector (|d| = {n:.6g}, tolerance '
                f'{DIRECTION_TOL:g})')
        lo = _scalar(self.min_thrust, 'min_thrust')
        hi = _scalar(self.max_thrust, 'max_thrust')
        if lo > 0.0:
            raise VehicleConfigError(f'min_thrust: must be <= 0, got {lo}')
        if hi <= 0.0:
            raise VehicleConfigError(f'max_thrust: must be > 0, got {hi}')
        tc = _scalar(self.time_constant, 'time_constant')
        if tc < 0.0:
            raise VehicleConfigError(f'time_constant: must be >= 0, got {tc}')
        object.__setattr__(self, 'position', _readonly(pos))
        object.__setattr__(self, 'direction', _readonly(d / n))
        object.__setattr__(self, 'min_thrust', lo)
        object.__setattr__(self, 'max_thrust', hi)
        object.__setattr__(self, 'time_constant', tc)
        object.__setattr__(self, 'name', str(self.name))

    @property
    def moment_arm(self):
        """Return ``r x d``, the moment per newton of thrust (m)."""
        return np.cross(self.position, self.direction)


@dataclass(frozen=True, eq=False)
class VehicleParams:
    """
    Validated parameters of one vehicle, body FRD, SI units.

    Construction validates every field and raises :class:`VehicleConfigError` naming it:
    positive mass, volume, rho and gravity; symmetric positive-definite inertia and
    ``M = M_RB + M_A`` (an asymmetry up to 1e-3 relative, as in published data rounded
    to a few digits, is symmetrised); positive semi-definite linear damping,
    non-negative quadratic damping; a full-rank (6) allocation matrix when thrusters are
    given (an empty thruster list describes a vehicle flown with ideal actuators only).

    Attributes
    ----------
    name : str
        Vehicle name.
    mass : float
        m (kg).
    volume : float
        Displaced volume nabla (m^3).
    rho : float
        Water density (kg/m^3).
    gravity : float
        g (m/s^2).
    r_g, r_b : ndarray, shape (3,)
        Centres of gravity and buoyancy relative to the body origin (m).
    inertia : ndarray, shape (3, 3)
        Inertia about the CG (kg m^2); 3 numbers give a diagonal.
    added_mass : ndarray, shape (6, 6)
        ``M_A`` (positive); 6 numbers give a diagonal.
    linear_damping : ndarray, shape (6, 6)
        ``D_lin`` (positive); 6 numbers give a diagonal.
    quadratic_damping : ndarray, shape (6,)
        ``d_q`` with ``D_quad(nu) = diag(d_q * |nu|)``.
    thrusters : tuple of Thruster
        Thruster layout (order = the order of thruster commands).
    source : str
        Where the data came from (file path), used in error messages.

    """

    name: str
    mass: float
    volume: float
    rho: float
    gravity: float
    r_g: np.ndarray
    r_b: np.ndarray
    inertia: np.ndarray
    added_mass: np.ndarray
    linear_damping: np.ndarray
    quadratic_damping: np.ndarray
    thrusters: tuple = ()
    source: str = field(default='<params>', compare=False, repr=False)

    def __post_init__(self):
        where = f'{self.source}: ' if self.source else ''

        def fail(msg):
            raise VehicleConfigError(where + msg)

        def setv(name, value):
            object.__setattr__(self, name, value)

        try:
            for key in ('mass', 'volume', 'rho', 'gravity'):
                x = _scalar(getattr(self, key), key)
                if x <= 0.0:
                    fail(f'{key}: must be positive, got {x}')
                setv(key, x)
            setv('r_g', _readonly(_vector(self.r_g, 3, 'r_g')))
            setv('r_b', _readonly(_vector(self.r_b, 3, 'r_b')))
            inertia = _symmetrise(_matrix(self.inertia, 3, 'inertia'), 'inertia')
            _require_positive_definite(inertia, 'inertia')
            setv('inertia', _readonly(inertia))
            added = _symmetrise(_matrix(self.added_mass, 6, 'added_mass'), 'added_mass')
            setv('added_mass', _readonly(added))
            lin = _matrix(self.linear_damping, 6, 'linear_damping')
            eig = np.linalg.eigvalsh(0.5 * (lin + lin.T))
            if eig.min() < -1e-9 * max(1.0, float(np.abs(lin).max())):
                fail('linear_damping: must be positive semi-definite (damping magnitudes '
                     f'are positive), smallest eigenvalue of the symmetric part {eig.min():.6g}')
            setv('linear_damping', _readonly(lin))
            quad = _vector(self.quadratic_damping, 6, 'quadratic_damping')
            if np.any(quad < 0.0):
                fail(f'quadratic_damping: must be >= 0 (magnitudes), got {quad.tolist()}')
            setv('quadratic_damping', _readonly(quad))
            M = rigid_body_mass_matrix(self.mass, inertia, self.r_g) + added
            M = 0.5 * (M + M.T)
            _require_positive_definite(M, 'M = M_RB + added_mass')
            thrusters = tuple(self.thrusters)
            for i, t in enumerate(thrusters):
                if not isinstance(t, Thruster):
                    fail(f'thrusters[{i}]: expected a Thruster, got {type(t).__name__}')
            setv('thrusters', thrusters)
            if thrusters:
                B = _allocation(thrusters)
                rank = int(np.linalg.matrix_rank(B))
                if rank < 6:
                    fail(f'thrusters: allocation matrix has rank {rank} < 6, the '
                         f'{len(thrusters)} thrusters cannot produce every body wrench')
            setv('name', str(self.name))
        except VehicleConfigError as exc:
            msg = str(exc)
            if where and not msg.startswith(where):
                msg = where + msg
            raise VehicleConfigError(msg) from None

    # Derived quantities -----------------------------------------------------------
    @property
    def weight(self):
        """Return W = m g (N)."""
        return self.mass * self.gravity

    @property
    def buoyancy(self):
        """Return B = rho g nabla (N)."""
        return self.rho * self.gravity * self.volume

    @cached_property
    def M_RB(self):
        """Return the rigid-body mass matrix, Fossen eq. 3.44 (read-only (6, 6))."""
        return _readonly(rigid_body_mass_matrix(self.mass, self.inertia, self.r_g))

    @property
    def M_A(self):
        """Return the added-mass matrix (read-only (6, 6), symmetric)."""
        return self.added_mass

    @cached_property
    def M(self):
        """Return ``M = M_RB + M_A`` (read-only (6, 6), symmetric positive definite)."""
        M = self.M_RB + self.added_mass
        return _readonly(0.5 * (M + M.T))

    @cached_property
    def M_inv(self):
        """Return ``M^-1`` (read-only (6, 6), computed once)."""
        Minv = np.linalg.inv(self.M)
        return _readonly(0.5 * (Minv + Minv.T))

    @cached_property
    def allocation_matrix(self):
        """Return T (6, n) with columns ``[d_i; r_i x d_i]`` (read-only)."""
        return _readonly(_allocation(self.thrusters))

    @property
    def thrust_limits(self):
        """Return ``(min_thrust (n,), max_thrust (n,))`` arrays (N)."""
        from uuv_smc.core.model.thrusters import thrust_limits
        return thrust_limits(self.thrusters)

    def replace(self, **changes):
        """
        Return a copy with some fields changed, re-validated.

        Parameters
        ----------
        **changes
            Field names and new values (``mass=12.0``, ``r_b=[0, 0, -0.02]``).

        Returns
        -------
        VehicleParams
            The new, validated parameters.

        Raises
        ------
        VehicleConfigError
            If a value is invalid or a name is not a field.

        """
        names = set(self.__dataclass_fields__)
        unknown = sorted(set(changes) - names)
        if unknown:
            raise VehicleConfigError(f'replace: unknown field(s) {unknown}')
        return dc_replace(self, **changes)


def _allocation(thrusters):
    B = np.zeros((6, len(thrusters)))
    for i, t in enumerate(thrusters):
        B[:3, i] = t.direction
        B[3:, i] = np.cross(t.position, t.direction)
    return B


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
