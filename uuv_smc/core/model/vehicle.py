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
Validated vehicle parameters: the rigid body, the hydrodynamic derivatives, the thrusters.

All values are stored in the core's body frame FRD with the origin {b} at the vehicle
reference point (the CG for the bundled vehicles), in SI units; a vehicle file (see
``config/*.yaml``) is read into :class:`VehicleParams` by
:mod:`uuv_smc.core.model.vehicle_file` (which converts FLU data), and the flat
``vehicle.*`` parameters are in :mod:`uuv_smc.core.model.vehicle_overrides`.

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

__all__ = ['Thruster', 'VehicleParams', 'rigid_body_mass_matrix']

SYMMETRY_RTOL = 1e-3
DIRECTION_TOL = 1e-3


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
