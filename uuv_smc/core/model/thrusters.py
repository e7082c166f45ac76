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
Thruster allocation, saturation and first-order thrust dynamics.

The allocation matrix ``T`` (Fossen 2021, §11.2) maps thrusts ``f`` (n,) to the body
wrench ``tau = T @ f``; its column i is ``[d_i; r_i x d_i]`` for a thruster at ``r_i``
pushing along the unit vector ``d_i``. The allocator inverts it with the Moore-Penrose
pseudo-inverse (minimum-norm thrusts) and, when a thrust would exceed its limit, scales
the whole thrust vector down so that the delivered wrench keeps the commanded direction.

Thruster failures: :func:`check_controllable` tells whether the thrusters left after
removing some can still produce every commanded DOF (with the reason when not), and
:func:`allocator_without` gives the allocator (and hence the wrench limits) that
allocates over the rest only (Fossen 2021, §11.2.2: the pseudo-inverse of the allocation
matrix with the failed columns removed).
"""

import math

import numpy as np

from uuv_smc.core.errors import ThrusterFailureError
from uuv_smc.core.errors import VehicleConfigError

__all__ = ['allocation_matrix', 'allocator_without', 'check_controllable',
           'disabled_indices', 'ThrusterAllocator', 'ThrusterBank']

#: Names of the six body DOFs (wrench components), in order.
DOF_NAMES = ('X', 'Y', 'Z', 'K', 'M', 'N')


def _as_thrusters(thrusters):
    if hasattr(thrusters, 'thrusters') and not isinstance(thrusters, (list, tuple)):
        thrusters = thrusters.thrusters  # a VehicleParams
    thrusters = tuple(thrusters)
    if not thrusters:
        raise VehicleConfigError('thrusters: at least one thruster is required')
    return thrusters


def thrust_limits(thrusters):
    """
    Return the per-thruster force limits.

    Parameters
    ----------
    thrusters : sequence of Thruster
        The thrusters, in the vehicle's order.

    Returns
    -------
    tuple of ndarray
        ``(min_thrust (n,), max_thrust (n,))`` (N).

    """
    return (np.array([t.min_thrust for t in thrusters], dtype=float),
            np.array([t.max_thrust for t in thrusters], dtype=float))


def allocation_matrix(thrusters):
    """
    Return the thruster allocation matrix.

    Parameters
    ----------
    thrusters : sequence of uuv_smc.core.model.vehicle.Thruster or VehicleParams
        Thruster layout in body FRD.

    Returns
    -------
    ndarray, shape (6, n)
        Columns ``[d_i; r_i x d_i]``.

    """
    thrusters = _as_thrusters(thrusters)
    B = np.zeros((6, len(thrusters)))
    for i, t in enumerate(thrusters):
        d = np.asarray(t.direction, dtype=float)
        r = np.asarray(t.position, dtype=float)
        B[:3, i] = d
        B[3:, i] = np.cross(r, d)
    return B


class ThrusterAllocator:
    """
    Pseudo-inverse thrust allocation with direction-preserving saturation.

    Parameters
    ----------
    thrusters : sequence of Thruster or VehicleParams
        Thruster layout; the allocation matrix must have rank 6.
    disabled : sequence of int, optional
        Indices of failed thrusters: they get zero thrust and the others deliver the
        wrench (their columns are removed before the pseudo-inverse). The allocator
        still returns one thrust per thruster, in the vehicle's order. The remaining
        thrusters must control every DOF (:func:`check_controllable`).

    Attributes
    ----------
    T : ndarray, shape (6, n)
        Allocation matrix.
    T_pinv : ndarray, shape (n, 6)
        Moore-Penrose pseudo-inverse (computed once).
    f_min, f_max : ndarray, shape (n,)
        Thrust limits (N); zero for disabled thrusters.
    disabled : tuple of int
        The disabled thrusters (sorted).

    """

    def __init__(self, thrusters, disabled=()):
        thrusters = _as_thrusters(thrusters)
        self.thrusters = thrusters
        self.T = allocation_matrix(thrusters)
        rank = int(np.linalg.matrix_rank(self.T))
        if rank < 6:
            raise VehicleConfigError(
                f'thrusters: allocation matrix has rank {rank} < 6')
        self.disabled = disabled_indices(disabled, len(thrusters))
        self.f_min, self.f_max = thrust_limits(thrusters)
        if self.disabled:
            check_controllable(thrusters, self.disabled)
            T = self.T.copy()
            T[:, list(self.disabled)] = 0.0  # pinv of a zero column is a zero row
            self.f_min[list(self.disabled)] = 0.0
            self.f_max[list(self.disabled)] = 0.0
            self.T_pinv = np.linalg.pinv(T)
            self.T_pinv[list(self.disabled), :] = 0.0  # exactly, not round-off
        else:
            self.T_pinv = np.linalg.pinv(self.T)
        self._f_min = self.f_min.tolist()
        self._f_max = self.f_max.tolist()
        self._limits = None

    @property
    def n(self):
        """Return the number of thrusters."""
        return len(self.thrusters)

    def scale_factor(self, thrust):
        """
        Return the largest ``s`` in ``(0, 1]`` such that ``s * thrust`` is within limits.

        Parameters
        ----------
        thrust : array_like, shape (n,)
            Unconstrained thrusts (N).

        Returns
        -------
        float
            1.0 when every thrust is already within its limits.

        """
        s = 1.0
        for f, lo, hi in zip(thrust, self._f_min, self._f_max):
            if f > hi:
                s = min(s, hi / f)
            elif f < lo:
                s = min(s, lo / f)
        return s

    def allocate(self, tau):
        """
        Return thrusts delivering ``tau``, scaled down uniformly if a limit is exceeded.

        Parameters
        ----------
        tau : array_like, shape (6,)
            Commanded body wrench ``[X, Y, Z, K, M, N]`` (N, N m), FRD.

        Returns
        -------
        ndarray, shape (n,)
            Thrusts within ``[min_thrust, max_thrust]``. Inside the limits
            ``T @ f == tau``; outside, ``T @ f = s * tau`` with the largest feasible
            ``s < 1`` (same direction, smaller magnitude).

        """
        f = self.T_pinv @ np.asarray(tau, dtype=float)
        s = self.scale_factor(f)
        if s < 1.0:
            f *= s
            np.clip(f, self.f_min, self.f_max, out=f)  # round-off only
        return f

    def feasible_wrench(self, tau, first=(3, 4)):
        """
        Return a wrench the thrusters deliver exactly: ``tau``, or ``tau`` cut by priority.

        Inside the limits ``tau`` itself is returned. Outside, the components ``first``
        (default roll and pitch, ``K`` and ``M``: the attitude must never be given up
        for speed) are granted first, scaled down only if they alone are out of reach;
        the rest of the wrench is then scaled by the largest ``alpha`` in ``[0, 1]`` the
        remaining thrust allows (docs/theory.md sec. 7). Sending this wrench means the
        vehicle's own direction-preserving allocation never shrinks the attitude moments.

        Parameters
        ----------
        tau : ndarray, shape (6,)
            Commanded body wrench (N, N m), finite.
        first : tuple of int
            The wrench components served first.

        Returns
        -------
        tau : ndarray, shape (6,)
            The deliverable wrench.
        cut : bool
            True if ``tau`` was out of reach.

        """
        f = self.T_pinv @ tau
        if self.scale_factor(f) >= 1.0:
            return tau, False
        t1 = np.zeros(6)
        idx = list(first)
        t1[idx] = tau[idx]
        f1 = self.T_pinv @ t1
        s1 = self.scale_factor(f1)
        t2 = tau - t1
        f2 = f - f1
        t1 *= s1
        f1 *= s1
        alpha = 1.0
        for a, b, lo, hi in zip(f2.tolist(), f1.tolist(), self._f_min, self._f_max):
            if a > 1e-12:
                alpha = min(alpha, (hi - b) / a)
            elif a < -1e-12:
                alpha = min(alpha, (lo - b) / a)
        return t1 + max(alpha, 0.0) * t2, True

    def wrench(self, thrust):
        """Return the body wrench ``T @ thrust`` (6,) of thrusts (n,)."""
        return self.T @ np.asarray(thrust, dtype=float)

    @property
    def wrench_limits(self):
        """
        Return the per-axis wrench magnitude reachable along each axis alone, (6,).

        For axis j the allocator's thrusts for ``a * e_j`` are ``a * T_pinv[:, j]``; the
        value is the largest ``a`` for which both ``+a e_j`` and ``-a e_j`` stay within
        every thruster's limits (the smaller of the two directions, since reverse
        thrust is weaker). Units N for the forces, N m for the moments.
        """
        if self._limits is None:
            out = np.empty(6)
            for j in range(6):
                col = self.T_pinv[:, j]
                out[j] = min(self._axis_limit(col), self._axis_limit(-col))
            out.setflags(write=False)
            self._limits = out
        return self._limits

    def _axis_limit(self, col):
        a = math.inf
        for c, lo, hi in zip(col.tolist(), self._f_min, self._f_max):
            if c > 1e-12:
                a = min(a, hi / c)
            elif c < -1e-12:
                a = min(a, lo / c)
        return a


def disabled_indices(disabled, n):
    """
    Return validated thruster indices as a sorted tuple without repeats.

    Parameters
    ----------
    disabled : sequence of int
        Indices into the vehicle's thruster list (0-based).
    n : int
        Number of thrusters.

    Returns
    -------
    tuple of int
        The sorted, unique indices.

    Raises
    ------
    ThrusterFailureError
        If an index is not an integer in ``[0, n)``.

    """
    out = set()
    for i in disabled:
        if isinstance(i, bool) or not float(i).is_integer():
            raise ThrusterFailureError(
                f'thrusters.disabled: {i!r} is not a thruster index (integer)')
        i = int(i)
        if not 0 <= i < n:
            raise ThrusterFailureError(
                f'thrusters.disabled: index {i} is out of range, the vehicle has {n} '
                f'thrusters (0 .. {n - 1})')
        out.add(i)
    return tuple(sorted(out))


def check_controllable(thrusters, disabled, dofs=range(6), tol=1e-9):
    """
    Check that the thrusters left after removing ``disabled`` control every DOF in ``dofs``.

    The remaining thrusters control a set of DOFs when the rows ``dofs`` of the
    allocation matrix restricted to their columns have full row rank (every wrench on
    those DOFs is a combination of their thrusts, Fossen 2021, §11.2.2) and when each of
    those DOFs can be pushed both ways within the thrust limits by the pseudo-inverse
    allocation (reverse thrust may be zero on a one-way thruster).

    Parameters
    ----------
    thrusters : sequence of Thruster or VehicleParams
        Thruster layout.
    disabled : sequence of int
        Failed thrusters (indices).
    dofs : sequence of int
        Commanded DOFs, indices into ``[X, Y, Z, K, M, N]`` (default all six).
    tol : float
        Relative singular-value tolerance of the rank test.

    Returns
    -------
    tuple of int
        The remaining (healthy) thruster indices.

    Raises
    ------
    ThrusterFailureError
        If the rest cannot control a commanded DOF; the message names the DOFs lost.

    """
    thrusters = _as_thrusters(thrusters)
    n = len(thrusters)
    disabled = disabled_indices(disabled, n)
    dofs = [int(j) for j in dofs]
    rest = [i for i in range(n) if i not in disabled]
    label = f'thrusters.disabled {list(disabled)}'
    if not rest:
        raise ThrusterFailureError(f'{label}: no thruster left')
    B = allocation_matrix(thrusters)[np.ix_(dofs, rest)]
    sv = np.linalg.svd(B, compute_uv=False)
    rank = int(np.sum(sv > tol * max(1.0, float(sv[0]))))
    if rank < len(dofs):
        # A DOF is lost when its unit wrench is not in the range of the rest.
        q, _ = np.linalg.qr(B)
        basis = q[:, :rank] if rank else np.zeros((len(dofs), 0))
        lost = [DOF_NAMES[j] for k, j in enumerate(dofs)
                if np.linalg.norm(basis[k, :]) < 1.0 - 1e-6]
        raise ThrusterFailureError(
            f'{label}: the remaining thrusters {rest} cannot produce a pure '
            f'{", ".join(lost)} wrench (allocation rank {rank} < {len(dofs)} commanded '
            f'DOFs)')
    f_min, f_max = thrust_limits(thrusters)
    pinv = np.linalg.pinv(B)
    for k, j in enumerate(dofs):
        col = pinv[:, k]
        for sign, word in ((1.0, '+'), (-1.0, '-')):
            c = sign * col
            blocked = any((ci > 1e-12 and f_max[i] <= 0.0) or (ci < -1e-12 and f_min[i] >= 0.0)
                          for ci, i in zip(c.tolist(), rest))
            if blocked:
                raise ThrusterFailureError(
                    f'{label}: the remaining thrusters {rest} cannot push {word}'
                    f'{DOF_NAMES[j]} within their thrust limits')
    return tuple(rest)


def allocator_without(thrusters, disabled):
    """
    Return the allocator over the thrusters left after removing ``disabled``.

    Its :attr:`ThrusterAllocator.wrench_limits` are the limits of the degraded vehicle
    (the controller's saturation after a failure).

    Parameters
    ----------
    thrusters : sequence of Thruster or VehicleParams
        Thruster layout.
    disabled : sequence of int
        Failed thrusters (indices); empty gives the intact allocator.

    Returns
    -------
    ThrusterAllocator
        Gives zero thrust to the disabled thrusters.

    Raises
    ------
    ThrusterFailureError
        If an index is invalid or the rest cannot control every DOF.

    """
    return ThrusterAllocator(thrusters, disabled=disabled)


class ThrusterBank:
    """
    Thruster dynamics: per-thruster saturation followed by a first-order lag.

    ``T_i f_i_dot = sat(u_i) - f_i``; :meth:`step` uses the exact discretisation for a
    command held constant over ``dt``. A zero time constant makes the thruster
    instantaneous.

    Parameters
    ----------
    thrusters : sequence of Thruster or VehicleParams
        Thruster layout (limits and time constants).

    """

    def __init__(self, thrusters):
        thrusters = _as_thrusters(thrusters)
        self.thrusters = thrusters
        self.f_min, self.f_max = thrust_limits(thrusters)
        self.time_constants = np.array([t.time_constant for t in thrusters], dtype=float)
        self.state = np.zeros(len(thrusters))

    def saturate(self, cmd):
        """Return ``cmd`` clipped to each thruster's ``[min_thrust, max_thrust]``."""
        return np.clip(np.asarray(cmd, dtype=float), self.f_min, self.f_max)

    def reset(self, state=None):
        """Set the thrust state (zero by default), clipped to the limits."""
        self.state = np.zeros(len(self.thrusters)) if state is None else self.saturate(state)

    def step(self, cmd, dt):
        """
        Advance the thrusts by ``dt`` with ``cmd`` held constant.

        Parameters
        ----------
        cmd : array_like, shape (n,)
            Commanded thrusts (N); saturated first.
        dt : float
            Time step (s), > 0.

        Returns
        -------
        ndarray, shape (n,)
            The new thrust state (also in :attr:`state`).

        """
        u = self.saturate(cmd)
        tc = self.time_constants
        with np.errstate(divide='ignore', over='ignore'):
            a = np.where(tc > 0.0, np.exp(-dt / np.where(tc > 0.0, tc, 1.0)), 0.0)
        self.state = u + a * (self.state - u)
        return self.state
