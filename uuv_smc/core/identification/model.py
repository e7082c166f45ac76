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
The identification's model: Fossen's terms batched over samples, and its simulation.

The prior vehicle gives the rigid-body part and every off-diagonal term;
:func:`prior_values` reads the prior's value of each fitted name, :func:`build_vehicle`
writes fitted values back into a vehicle, and :func:`simulate_velocity` integrates the
identified model along a recorded run (the output-error check of the held-out segments).
"""

import math

import numpy as np

from uuv_smc.core.geometry.rotations_batch import quat_conjugate_many, quat_rotate_many
from uuv_smc.core.identification.result import DOFS
from uuv_smc.core.identification.result import IdentificationError

__all__ = ['prior_values', 'build_vehicle', 'simulate_velocity']


def _kirchhoff(M, nu):
    """Return ``C(nu) nu`` for mass matrix ``M`` (Fossen eq. 6.43), batched (N, 6)."""
    a = nu @ np.asarray(M).T
    v, w = nu[:, :3], nu[:, 3:]
    return np.hstack([np.cross(w, a[:, :3]), np.cross(v, a[:, :3]) + np.cross(w, a[:, 3:])])


def _gravity_axis(q):
    """Return ``k = R(q)^T e_z`` per sample (N, 3)."""
    return quat_rotate_many(quat_conjugate_many(q), np.array([0.0, 0.0, 1.0]))


def _body_current(q, v_c):
    """Return ``R(q)^T V_c`` per sample (N, 3) for a world current (3,)."""
    return quat_rotate_many(quat_conjugate_many(q), np.asarray(v_c, dtype=float))


def prior_values(prior):
    """
    Return the prior's value of every name in :data:`PARAMETER_NAMES` (dict).

    Parameters
    ----------
    prior : uuv_smc.core.model.vehicle.VehicleParams
        The prior vehicle.

    """
    vals = {}
    for i, d in enumerate(DOFS):
        vals[f'added_mass.{d}'] = float(prior.added_mass[i, i])
        vals[f'linear_damping.{d}'] = float(prior.linear_damping[i, i])
        vals[f'quadratic_damping.{d}'] = float(prior.quadratic_damping[i])
    vals['net_weight'] = float(prior.weight - prior.buoyancy)
    m = prior.weight * np.asarray(prior.r_g) - prior.buoyancy * np.asarray(prior.r_b)
    for j, a in enumerate('xyz'):
        vals[f'restoring_moment.{a}'] = float(m[j])
    return vals


class _Model:
    """Regressor of the identification model for one prior (see the module docstring)."""

    def __init__(self, prior):
        self.prior = prior
        self.M_RB = np.array(prior.M_RB)
        self.MA_off = np.array(prior.added_mass) - np.diag(np.diag(prior.added_mass))
        self.Dl_off = np.array(prior.linear_damping) - np.diag(np.diag(prior.linear_damping))

    def regressor(self, q, nu, nu_dot, v_c):
        """
        Return ``(y, Phi)``: ``y = Phi theta`` row-wise, ``y`` (N, 6), ``Phi`` (N, 6, 22).

        ``v_c`` is the horizontal world current, (2,) or one per row (N, 2).

        ``y`` holds everything known: the wrench minus the rigid-body and the prior's
        off-diagonal terms.
        """
        n = len(nu)
        v_c = np.asarray(v_c, dtype=float).reshape(-1, 2)
        vc_b = _body_current(q, np.column_stack([v_c, np.zeros(len(v_c))]))
        nu_r = nu.copy()
        nu_r[:, :3] -= vc_b
        nuc_dot = np.zeros((n, 6))
        nuc_dot[:, :3] = -np.cross(nu[:, 3:], vc_b)
        Phi = np.zeros((n, 6, 22))
        for j in range(6):
            # C_A(nu_r) nu_r is linear in diag(a): the Kirchhoff form of a_j e_j e_j^T
            Phi[:, :, j] = self._coriolis_col(nu_r, j)
            Phi[:, j, j] += nu_dot[:, j] - nuc_dot[:, j]
            Phi[:, j, 6 + j] = nu_r[:, j]
            Phi[:, j, 12 + j] = np.abs(nu_r[:, j]) * nu_r[:, j]
        k = _gravity_axis(q)
        Phi[:, :3, 18] = -k
        for j in range(3):
            ej = np.zeros(3)
            ej[j] = 1.0
            Phi[:, 3:, 19 + j] = -np.cross(ej, k)
        y = np.zeros((n, 6))
        y -= nu_dot @ self.M_RB.T + _kirchhoff(self.M_RB, nu)
        y -= (nu_dot - nuc_dot) @ self.MA_off.T + _kirchhoff(self.MA_off, nu_r)
        y -= nu_r @ self.Dl_off.T
        return y, Phi

    @staticmethod
    def _coriolis_col(nu_r, j):
        """Return ``d(C_A(nu_r) nu_r)/d a_j`` for ``M_A = diag(a)`` (N, 6)."""
        pi = np.zeros_like(nu_r)
        pi[:, j] = nu_r[:, j]
        v, w = nu_r[:, :3], nu_r[:, 3:]
        return np.hstack([np.cross(w, pi[:, :3]),
                          np.cross(v, pi[:, :3]) + np.cross(w, pi[:, 3:])])


def build_vehicle(prior, values):
    """
    Return the prior vehicle with the identified values (a :class:`VehicleParams`).

    The diagonal added mass, linear and quadratic damping replace the prior's diagonal;
    the net weight sets the volume (``B = W - (W - B)``, the mass stays the prior's),
    the restoring moment ``W r_g - B r_b`` sets ``r_b`` (``r_g`` stays the prior's).
    """
    added = np.array(prior.added_mass)
    lin = np.array(prior.linear_damping)
    quad = np.array(prior.quadratic_damping)
    for i, d in enumerate(DOFS):
        added[i, i] = values[f'added_mass.{d}']
        lin[i, i] = values[f'linear_damping.{d}']
        quad[i] = values[f'quadratic_damping.{d}']
    W = prior.weight
    B = W - values['net_weight']
    if B <= 0.0:
        raise IdentificationError(f'net_weight {values["net_weight"]:.4g} N exceeds the '
                                  f'weight {W:.4g} N: check the mass')
    m = np.array([values[f'restoring_moment.{a}'] for a in 'xyz'])
    r_b = (W * np.asarray(prior.r_g) - m) / B
    return prior.replace(added_mass=added, linear_damping=lin, quadratic_damping=quad,
                         volume=B / (prior.rho * prior.gravity), r_b=r_b)


def simulate_velocity(vehicle, t, q, tau, nu, nu_dot, current=(0.0, 0.0, 0.0)):
    """
    Simulate each velocity component of a model over measured segments (RK4).

    For DOF ``i`` the model's equation ``i`` is integrated from the measured initial
    velocity while the other components (and their accelerations, through the
    off-diagonal inertia) are the measured ones: a per-DOF output-error prediction, so
    that a DOF the data did not identify does not spoil the prediction of the others.
    Attitude and wrench are held over each step.

    Parameters
    ----------
    vehicle : VehicleParams
        The model.
    t : array_like, shape (S, L)
        Uniform times of ``S`` segments of ``L`` samples (s).
    q : array_like, shape (S, L, 4)
        Measured attitude.
    tau : array_like, shape (S, L, 6)
        Applied wrench.
    nu, nu_dot : array_like, shape (S, L, 6)
        Measured (smoothed) velocity and its derivative.
    current : array_like, shape (3,) or (S, L, 3)
        World current (NED, m/s), constant or per sample.

    Returns
    -------
    ndarray, shape (S, L, 6)
        Simulated velocity (NaN after a divergence).

    """
    t = np.asarray(t, dtype=float)
    S, L = t.shape
    M = np.array(vehicle.M)
    M_RB = np.array(vehicle.M_RB)
    M_A = np.array(vehicle.added_mass)
    Dl = np.array(vehicle.linear_damping)
    dq = np.array(vehicle.quadratic_damping)
    W, B = vehicle.weight, vehicle.buoyancy
    mvec = W * np.asarray(vehicle.r_g) - B * np.asarray(vehicle.r_b)
    eye = np.eye(6, dtype=bool)
    cur = np.broadcast_to(np.asarray(current, dtype=float), (S, L, 3))
    out = np.full((S, L, 6), math.nan)
    X = np.array(nu[:, 0, :], dtype=float)       # (S, 6): run i integrates component i
    out[:, 0] = X
    Moff = M - np.diag(np.diag(M))
    Mdiag = np.diag(M)

    def accel(X, k, s):
        num = (1.0 - s) * nu[:, k] + s * nu[:, min(k + 1, L - 1)]           # (S, 6)
        ndm = (1.0 - s) * nu_dot[:, k] + s * nu_dot[:, min(k + 1, L - 1)]
        NU = np.repeat(num[:, None, :], 6, axis=1)                          # (S, 6, 6)
        NU[:, eye] = X
        qk = q[:, k]
        vc_b = _body_current(qk, cur[:, k])                                 # (S, 3)
        flat = NU.reshape(-1, 6)
        NUr = flat.copy()
        NUr[:, :3] -= np.repeat(vc_b, 6, axis=0)
        kz = np.repeat(_gravity_axis(qk), 6, axis=0)
        g = -np.hstack([(W - B) * kz, np.cross(mvec, kz)])
        nuc = np.zeros_like(flat)
        nuc[:, :3] = -np.cross(flat[:, 3:], NUr[:, :3] * 0.0 + np.repeat(vc_b, 6, axis=0))
        f = (_kirchhoff(M_RB, flat) + _kirchhoff(M_A, NUr) + NUr @ Dl.T
             + dq * np.abs(NUr) * NUr + g - nuc @ M_A.T)
        f = f.reshape(S, 6, 6)[:, eye]                                      # (S, 6)
        rhs = tau[:, k] - f - ndm @ Moff.T
        return rhs / Mdiag

    for k in range(L - 1):
        h = t[:, k + 1] - t[:, k]
        h = h[:, None]
        k1 = accel(X, k, 0.0)
        k2 = accel(X + 0.5 * h * k1, k, 0.5)
        k3 = accel(X + 0.5 * h * k2, k, 0.5)
        k4 = accel(X + h * k3, k, 1.0)
        X = X + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        X[~np.isfinite(X) | (np.abs(X) > 1e3)] = math.nan
        out[:, k + 1] = X
    return out
