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
6-DOF vehicle dynamics (Fossen 2021, ch. 6-8): the model's terms as numpy functions.

Model, body FRD about the body origin, world NED::

    M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r + g(q) = tau
    p_dot = R(q) v,   q_dot = T(q) omega                  (eqs. 2.40, 2.57)

with the relative velocity ``nu_r = nu - [R(q)^T V_c; 0]`` for a world-frame current
``V_c`` held constant over a substep, so that ``nu_c_dot = [-S(omega) v_c; 0]``
(Fossen §10.3) and ``M_A nu_r_dot = M_A nu_dot - M_A nu_c_dot``:

* ``C_RB``, ``C_A``: the velocity-independent skew-symmetric parametrisation
  (eq. 6.43 / 3.46) ``C(M, nu) = [[0, -S(M11 v + M12 w)], [-S(M11 v + M12 w),
  -S(M21 v + M22 w)]]``, hence ``nu' C nu = 0``;
* ``D(nu_r) = D_lin + diag(d_q * |nu_r|)`` (eq. 6.57 with positive coefficients);
* ``g(q) = -[f_g + f_b; r_g x f_g + r_b x f_b]``, ``f_g = R^T [0, 0, W]``,
  ``f_b = -R^T [0, 0, B]`` (eq. 4.6, from the quaternion, no Euler angles).

:class:`VehicleModel` gives the terms as readable numpy functions. The RK4 plant,
:class:`~uuv_smc.core.model.plant.Plant`, integrates the same equations with the state
derivative generated once per vehicle in :mod:`uuv_smc.core.model.derivative`; the
tests check it against :meth:`VehicleModel.state_derivative` to round-off.
"""

import math

import numpy as np

from uuv_smc.core.geometry.rotations import cross3
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.rotations import skew

__all__ = ['VehicleModel', 'coriolis_matrix']


def coriolis_matrix(M, nu):
    """
    Return the skew-symmetric Coriolis-centripetal matrix of a mass matrix.

    Parameters
    ----------
    M : array_like, shape (6, 6)
        Symmetric mass matrix (``M_RB`` or ``M_A``).
    nu : array_like, shape (6,)
        Velocity (``nu`` for the rigid body, ``nu_r`` for added mass).

    Returns
    -------
    ndarray, shape (6, 6)
        ``[[0, -S(a1)], [-S(a1), -S(a2)]]`` with ``a = M @ nu`` (Fossen eq. 6.43);
        ``C = -C^T``.

    """
    a = np.asarray(M, dtype=float) @ np.asarray(nu, dtype=float)
    C = np.zeros((6, 6))
    S1 = skew(a[:3])
    C[:3, 3:] = -S1
    C[3:, :3] = -S1
    C[3:, 3:] = -skew(a[3:])
    return C


class VehicleModel:
    """
    The terms of Fossen's model for one vehicle: the one implementation of C, D and g.

    The matrices ``C_RB``, ``C_A``, ``D`` are the readable reference; the controller's
    hot path uses the vector forms :meth:`coriolis_forces` and :meth:`damping_forces`
    (the same terms multiplied out, checked against the matrices by the tests) and
    :meth:`g`. The plant's generated derivative is checked against
    :meth:`state_derivative`.

    Parameters
    ----------
    params : uuv_smc.core.model.vehicle.VehicleParams
        Validated vehicle parameters.

    """

    def __init__(self, params):
        self.params = params
        self.M_RB = np.array(params.M_RB)
        self.M_A = np.array(params.M_A)
        self.M = np.array(params.M)
        self.M_inv = np.array(params.M_inv)
        self.D_lin = np.array(params.linear_damping)
        self.d_quad = np.array(params.quadratic_damping)
        self.W = float(params.weight)
        self.B = float(params.buoyancy)
        self.r_g = np.array(params.r_g)
        self.r_b = np.array(params.r_b)
        self._W_minus_B = self.W - self.B
        self._arm = (self.W * self.r_g - self.B * self.r_b).tolist()

    def C_RB(self, nu):
        """Return the rigid-body Coriolis matrix at ``nu`` (6, 6), Fossen eq. 6.43 form."""
        return coriolis_matrix(self.M_RB, nu)

    def C_A(self, nu_r):
        """Return the added-mass Coriolis matrix at ``nu_r`` (6, 6), Fossen eq. 6.43 form."""
        return coriolis_matrix(self.M_A, nu_r)

    def C(self, nu, nu_r=None):
        """Return ``C_RB(nu) + C_A(nu_r)`` (``nu_r = nu`` when not given)."""
        return self.C_RB(nu) + self.C_A(nu if nu_r is None else nu_r)

    def D(self, nu_r):
        """Return the damping matrix ``D_lin + diag(d_q * |nu_r|)`` at ``nu_r`` (6, 6)."""
        return self.D_lin + np.diag(self.d_quad * np.abs(np.asarray(nu_r, dtype=float)))

    def g(self, q):
        """
        Return the restoring forces at attitude ``q`` (6,), Fossen eq. 4.6.

        Parameters
        ----------
        q : array_like, shape (4,)
            Attitude quaternion (body to NED); a non-unit one is normalised.

        Returns
        -------
        ndarray, shape (6,)
            ``-[(W - B) k; (W r_g - B r_b) x k]`` in the body frame, with
            ``k = R(q)^T e_z`` the world down axis in the body frame (the same as
            ``-[f_g + f_b; r_g x f_g + r_b x f_b]``, ``f_g = W k``, ``f_b = -B k``).

        """
        w, x, y, z = np.asarray(q, dtype=float).tolist()
        n2 = w * w + x * x + y * y + z * z or math.nan
        k = (2.0 * (x * z - w * y) / n2, 2.0 * (y * z + w * x) / n2,
             (w * w - x * x - y * y + z * z) / n2)
        f = -self._W_minus_B
        m = cross3(self._arm, k)
        return np.array((f * k[0], f * k[1], f * k[2], -m[0], -m[1], -m[2]))

    def coriolis_forces(self, nu):
        """
        Return ``C(nu) nu = C_RB(nu) nu + C_A(nu) nu`` (6,), without current (hot path).

        The Kirchhoff form of eq. 6.43 for ``M = M_RB + M_A``: with ``[p1; p2] = M nu``,
        ``C(nu) nu = [w x p1; v x p1 + w x p2]``; equal to ``C(nu) @ nu``.
        """
        pm = (self.M @ nu).tolist()
        n = nu.tolist()
        v = n[:3]
        w = n[3:]
        p1 = pm[:3]
        a = cross3(w, p1)
        b = cross3(v, p1)
        c = cross3(w, pm[3:])
        return np.array((a[0], a[1], a[2], b[0] + c[0], b[1] + c[1], b[2] + c[2]))

    def damping_forces(self, nu):
        """Return ``D(nu) nu = D_lin nu + d_q |nu| nu`` (6,) (hot path; equal to ``D @ nu``)."""
        return self.D_lin @ nu + self.d_quad * np.abs(nu) * nu

    def relative_velocity(self, q, nu, current=None):
        """Return ``nu_r = nu - [R(q)^T V_c; 0]`` for a world current ``V_c`` (3,)."""
        nu = np.asarray(nu, dtype=float)
        if current is None:
            return nu.copy()
        v_c = quat_to_rotmat(np.asarray(q, dtype=float)).T @ np.asarray(current, dtype=float)
        return nu - np.concatenate([v_c, np.zeros(3)])

    def forces(self, q, nu, nu_r=None):
        """
        Return ``C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(q)`` (6,).

        Parameters
        ----------
        q : array_like, shape (4,)
            Attitude quaternion.
        nu : array_like, shape (6,)
            Body velocity.
        nu_r : array_like, shape (6,), optional
            Velocity relative to the water (``nu`` without current).

        Returns
        -------
        ndarray, shape (6,)
            The generalised forces the actuators must overcome.

        """
        nu = np.asarray(nu, dtype=float)
        nu_r = nu if nu_r is None else np.asarray(nu_r, dtype=float)
        return (self.C_RB(nu) @ nu + self.C_A(nu_r) @ nu_r + self.D(nu_r) @ nu_r
                + self.g(q))

    def kinetic_energy(self, nu):
        """Return ``0.5 nu' M nu`` (J), rigid body plus added mass."""
        nu = np.asarray(nu, dtype=float)
        return 0.5 * float(nu @ self.M @ nu)

    def acceleration(self, q, nu, tau, current=None):
        """
        Return ``nu_dot`` (6,) for a body wrench ``tau`` and a world current.

        Solves ``M nu_dot = tau - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g(q)
        + M_A nu_c_dot`` with ``nu_c_dot = [-omega x v_c; 0]`` (current constant in the
        world frame).
        """
        nu = np.asarray(nu, dtype=float)
        nu_r = self.relative_velocity(q, nu, current)
        rhs = np.asarray(tau, dtype=float) - self.forces(q, nu, nu_r)
        if current is not None:
            v_c = nu[:3] - nu_r[:3]
            nu_c_dot = np.concatenate([-np.cross(nu[3:], v_c), np.zeros(3)])
            rhs = rhs + self.M_A @ nu_c_dot
        return self.M_inv @ rhs

    def state_derivative(self, x, tau, current=None):
        """
        Return ``x_dot`` (13,) for the state ``x = [p, q, nu]`` (reference version).

        Parameters
        ----------
        x : array_like, shape (13,)
            Position (m, NED), unit quaternion, body velocity.
        tau : array_like, shape (6,)
            Body wrench (N, N m).
        current : array_like, shape (3,), optional
            World-frame current velocity (m/s).

        Returns
        -------
        ndarray, shape (13,)
            ``[R(q) v, T(q) omega, nu_dot]``.

        """
        x = np.asarray(x, dtype=float)
        q, nu = x[3:7], x[7:13]
        R = quat_to_rotmat(q)
        w, e1, e2, e3 = q
        T = 0.5 * np.array([[-e1, -e2, -e3], [w, -e3, e2], [e3, w, -e1], [-e2, e1, w]])
        return np.concatenate([R @ nu[:3], T @ nu[3:], self.acceleration(q, nu, tau, current)])
