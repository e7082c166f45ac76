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
6-DOF vehicle dynamics (Fossen 2021, ch. 6-8) and the RK4 plant.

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

:class:`VehicleModel` gives the terms as readable numpy functions. :class:`Plant`
integrates the same equations with a state derivative *generated* once per vehicle:
straight-line scalar Python with the vehicle's constants inlined and structurally zero
matrix entries dropped (the BlueROV2's matrices are diagonal, the RexROV's are full).
That removes all per-call array allocation and ``np.linalg`` work from the hot path;
the tests check it against :meth:`VehicleModel.state_derivative` to round-off.
"""

import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError, VehicleConfigError
from uuv_smc.core.geometry.rotations import cross3
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.geometry.rotations import skew
from uuv_smc.core.model.current import OceanCurrent
from uuv_smc.core.model.thrusters import ThrusterAllocator

__all__ = ['VehicleModel', 'Plant', 'PlantError', 'DEFAULT_SUBSTEP', 'coriolis_matrix']

#: Default RK4 substep (s), chosen by the accuracy study in ``bench/bench_plant.py``:
#: the largest candidate dividing 10 and 20 ms control periods whose position error after
#: 10 s of an aggressive thruster manoeuvre stays 5x below 1e-6 m on all three bundled
#: vehicles (BlueROV2 [VB] 8.6e-8 m, [WU] 1.4e-7 m, RexROV 1e-9 m; 5 ms gives 1.8e-6 m).
DEFAULT_SUBSTEP = 0.0025


class PlantError(UuvSmcError):
    """Invalid plant argument (substep, state, input shape)."""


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


# ---------------------------------------------------------------------------------------
# Generated state derivative

def _lit(c):
    return repr(float(c))


def _lin(coeffs, names):
    """Return the source of ``sum(c * n)`` with exact zeros dropped."""
    terms = []
    for c, n in zip(coeffs, names):
        c = float(c)
        if c == 0.0:
            continue
        if c == 1.0:
            terms.append(n)
        elif c == -1.0:
            terms.append(f'-{n}')
        else:
            terms.append(f'{_lit(c)} * {n}')
    if not terms:
        return '0.0'
    return ' + '.join(terms).replace('+ -', '- ')


def generate_derivative_source(params, thrusters, current):
    """
    Return the Python source of the fast state derivative of a vehicle.

    Parameters
    ----------
    params : VehicleParams
        The vehicle; its constants are inlined as exact float literals.
    thrusters : bool
        If True the input is the thruster command (n,), lagged thrusters have states
        ``x[13:]`` and the wrench is ``T @ f``; else the input is the body wrench (6,).
    current : bool
        Whether the world current ``vc`` enters through the relative velocity.

    Returns
    -------
    str
        Source of ``def rhs(x, u, vc)`` returning the derivative as a list.

    """
    M_RB = np.array(params.M_RB)
    M_A = np.array(params.M_A)
    M = np.array(params.M)
    M_inv = np.array(params.M_inv)
    D = np.array(params.linear_damping)
    dq = np.array(params.quadratic_damping)
    W, B = float(params.weight), float(params.buoyancy)
    mr = W * np.array(params.r_g) - B * np.array(params.r_b)
    L = []
    add = L.append
    add('def rhs(x, u, vc):')
    add('    qw = x[3]; qx = x[4]; qy = x[5]; qz = x[6]')
    add('    nu0 = x[7]; nu1 = x[8]; nu2 = x[9]; wp = x[10]; wq = x[11]; wr = x[12]')
    add('    xx = qx * qx; yy = qy * qy; zz = qz * qz')
    add('    xy = qx * qy; xz = qx * qz; yz = qy * qz; wx = qw * qx; wy = qw * qy; wz = qw * qz')
    add('    R00 = 1.0 - 2.0 * (yy + zz); R01 = 2.0 * (xy - wz); R02 = 2.0 * (xz + wy)')
    add('    R10 = 2.0 * (xy + wz); R11 = 1.0 - 2.0 * (xx + zz); R12 = 2.0 * (yz - wx)')
    add('    R20 = 2.0 * (xz - wy); R21 = 2.0 * (yz + wx); R22 = 1.0 - 2.0 * (xx + yy)')
    # kinematics (eqs. 2.40 and 2.57)
    add('    dp0 = R00 * nu0 + R01 * nu1 + R02 * nu2')
    add('    dp1 = R10 * nu0 + R11 * nu1 + R12 * nu2')
    add('    dp2 = R20 * nu0 + R21 * nu1 + R22 * nu2')
    add('    dq0 = -0.5 * (qx * wp + qy * wq + qz * wr)')
    add('    dq1 = 0.5 * (qw * wp - qz * wq + qy * wr)')
    add('    dq2 = 0.5 * (qz * wp + qw * wq - qx * wr)')
    add('    dq3 = 0.5 * (-qy * wp + qx * wq + qw * wr)')
    nu = ['nu0', 'nu1', 'nu2', 'wp', 'wq', 'wr']
    if current:
        add('    vc0 = vc[0]; vc1 = vc[1]; vc2 = vc[2]')
        add('    c0 = R00 * vc0 + R10 * vc1 + R20 * vc2')
        add('    c1 = R01 * vc0 + R11 * vc1 + R21 * vc2')
        add('    c2 = R02 * vc0 + R12 * vc1 + R22 * vc2')
        add('    r0 = nu0 - c0; r1 = nu1 - c1; r2 = nu2 - c2')
        # nu_c_dot = -omega x v_c
        add('    cd0 = wr * c1 - wq * c2; cd1 = wp * c2 - wr * c0; cd2 = wq * c0 - wp * c1')
        nur = ['r0', 'r1', 'r2', 'wp', 'wq', 'wr']
        for i in range(6):
            add(f'    a{i} = {_lin(M_RB[i], nu)}')
        for i in range(6):
            add(f'    b{i} = {_lin(M_A[i], nur)}')
        add('    s0 = a0 + b0; s1 = a1 + b1; s2 = a2 + b2')
        add('    s3 = a3 + b3; s4 = a4 + b4; s5 = a5 + b5')
        # C_RB nu + C_A nu_r = [w x s1; v x a1 + v_r x b1 + w x s2]
        add('    k0 = wq * s2 - wr * s1; k1 = wr * s0 - wp * s2; k2 = wp * s1 - wq * s0')
        add('    k3 = nu1 * a2 - nu2 * a1 + r1 * b2 - r2 * b1 + wq * s5 - wr * s4')
        add('    k4 = nu2 * a0 - nu0 * a2 + r2 * b0 - r0 * b2 + wr * s3 - wp * s5')
        add('    k5 = nu0 * a1 - nu1 * a0 + r0 * b1 - r1 * b0 + wp * s4 - wq * s3')
    else:
        nur = nu
        for i in range(6):
            add(f'    s{i} = {_lin(M[i], nu)}')
        add('    k0 = wq * s2 - wr * s1; k1 = wr * s0 - wp * s2; k2 = wp * s1 - wq * s0')
        add('    k3 = nu1 * s2 - nu2 * s1 + wq * s5 - wr * s4')
        add('    k4 = nu2 * s0 - nu0 * s2 + wr * s3 - wp * s5')
        add('    k5 = nu0 * s1 - nu1 * s0 + wp * s4 - wq * s3')
    # damping
    for i in range(6):
        lin = _lin(D[i], nur)
        quad = f'{_lit(dq[i])} * abs({nur[i]}) * {nur[i]}' if dq[i] != 0.0 else ''
        expr = ' + '.join(e for e in (lin if lin != '0.0' else '', quad) if e) or '0.0'
        add(f'    d{i} = {expr}')
    # restoring forces, g = -[(W - B) k; (W r_g - B r_b) x k], k = R^T e_z
    wb = W - B
    add(f'    g0 = {_lit(-wb)} * R20; g1 = {_lit(-wb)} * R21; g2 = {_lit(-wb)} * R22')
    add(f'    g3 = {_lin([-mr[1], mr[2]], ["R22", "R21"])}')
    add(f'    g4 = {_lin([-mr[2], mr[0]], ["R20", "R22"])}')
    add(f'    g5 = {_lin([-mr[0], mr[1]], ["R21", "R20"])}')
    extra = []
    if thrusters:
        T = np.array(params.allocation_matrix)
        names = []
        lag = []
        for j, t in enumerate(params.thrusters):
            if t.time_constant > 0.0:
                k = len(lag)
                add(f'    f{j} = x[{13 + k}]')
                lag.append((j, 1.0 / t.time_constant))
            else:
                add(f'    f{j} = u[{j}]')
            names.append(f'f{j}')
        for i in range(6):
            add(f'    t{i} = {_lin(T[i], names)}')
        for j, inv_tc in lag:
            extra.append(f'(u[{j}] - f{j}) * {_lit(inv_tc)}')
    else:
        add('    t0 = u[0]; t1 = u[1]; t2 = u[2]; t3 = u[3]; t4 = u[4]; t5 = u[5]')
    for i in range(6):
        cur = ''
        if current:
            mac = _lin(M_A[i, :3], ['cd0', 'cd1', 'cd2'])
            cur = '' if mac == '0.0' else f' + {mac}'
        add(f'    h{i} = t{i} - k{i} - d{i} - g{i}{cur}')
    hs = [f'h{i}' for i in range(6)]
    for i in range(6):
        add(f'    a_{i} = {_lin(M_inv[i], hs)}')
    out = ['dp0', 'dp1', 'dp2', 'dq0', 'dq1', 'dq2', 'dq3'] + [f'a_{i}' for i in range(6)]
    add('    return [' + ', '.join(out + extra) + ']')
    return '\n'.join(L) + '\n'


def build_derivative(params, thrusters, current):
    """Compile :func:`generate_derivative_source` and return ``rhs(x, u, vc) -> list``."""
    src = generate_derivative_source(params, thrusters, current)
    namespace = {}
    code = compile(src, f'<uuv_smc generated rhs: {params.name}>', 'exec')
    exec(code, namespace)  # noqa: S102 - source built from float literals only
    return namespace['rhs']


# ---------------------------------------------------------------------------------------
# Plant

def _state_from(x0):
    if x0 is None:
        return [0.0] * 3 + [1.0, 0.0, 0.0, 0.0] + [0.0] * 6
    arr = np.asarray(x0, dtype=float).reshape(-1)
    if arr.shape != (13,) or not np.all(np.isfinite(arr)):
        raise PlantError(f'x0: expected 13 finite numbers [p, q, nu], got shape {arr.shape}')
    n = float(np.linalg.norm(arr[3:7]))
    if n < 1e-9:
        raise PlantError('x0: the quaternion x0[3:7] is zero')
    arr[3:7] /= n
    return arr.tolist()


class Plant:
    """
    Simulated vehicle: fixed-step RK4 of Fossen's model with thrusters and current.

    Parameters
    ----------
    params : uuv_smc.core.model.vehicle.VehicleParams
        The vehicle.
    substep : float
        Maximum RK4 substep (s); each :meth:`step` of ``dt`` uses
        ``ceil(dt / substep)`` equal substeps.
    ideal_actuators : bool
        If True a commanded wrench is applied exactly. If False (default) it goes
        through the pseudo-inverse allocator (direction-preserving scaling), the
        per-thruster saturation and the first-order thrust lag, whose states are
        integrated together with the vehicle.
    current : OceanCurrent or array_like (3,) or None
        World-frame (NED) current; an :class:`OceanCurrent` is advanced once per
        :meth:`step` (its velocity at the start of the step is held over the step) and
        restarted from its seed by :meth:`reset`; an array is a constant current.
    x0 : array_like (13,), optional
        Initial ``[p, q, nu]`` (default: origin, level, at rest).

    """

    def __init__(self, params, substep=DEFAULT_SUBSTEP, ideal_actuators=False, current=None,
                 x0=None):
        try:
            substep = float(substep)
        except (TypeError, ValueError) as exc:
            raise PlantError(f'substep: expected a number, got {substep!r}') from exc
        if not math.isfinite(substep) or substep <= 0.0:
            raise PlantError(f'substep: must be positive, got {substep}')
        self.params = params
        self.model = VehicleModel(params)
        self.substep = substep
        self.ideal_actuators = bool(ideal_actuators)
        self.n_thrusters = len(params.thrusters)
        if not self.ideal_actuators and self.n_thrusters == 0:
            raise VehicleConfigError(
                f'{params.name}: ideal_actuators=False needs a thruster list')
        self.allocator = ThrusterAllocator(params.thrusters) if self.n_thrusters else None
        if self.n_thrusters:
            self._T = np.array(params.allocation_matrix)
            self._f_min = self.allocator.f_min.tolist()
            self._f_max = self.allocator.f_max.tolist()
        self._lag = [j for j, t in enumerate(params.thrusters) if t.time_constant > 0.0]
        self._failed = ()
        if current is None or isinstance(current, OceanCurrent):
            self.current = current
            self._vc_const = None
        else:
            vc = np.asarray(current, dtype=float).reshape(-1)
            if vc.shape != (3,) or not np.all(np.isfinite(vc)):
                raise PlantError('current: expected an OceanCurrent or 3 finite numbers')
            self.current = None
            self._vc_const = tuple(vc.tolist())
        has_current = self.current is not None or self._vc_const is not None
        self._rhs = build_derivative(params, not self.ideal_actuators, has_current)
        self.reset(x0)

    # state -------------------------------------------------------------------------
    def reset(self, x0=None):
        """Reset time to 0, the state to ``x0`` and the thrusts to zero."""
        xs = _state_from(x0)
        if not self.ideal_actuators:
            xs += [0.0] * len(self._lag)
        self._x = xs
        self._t = 0.0
        self._cmd = [0.0] * self.n_thrusters
        self._tau = [0.0] * 6
        if self.current is not None:
            self.current.reset(self.current.seed)

    @property
    def t(self):
        """Return the simulated time (s)."""
        return self._t

    @property
    def x(self):
        """Return a copy of the state ``[p, q, nu]`` (13,)."""
        return np.array(self._x[:13])

    @property
    def p(self):
        """Return the position (3,) in NED (m)."""
        return np.array(self._x[0:3])

    @property
    def q(self):
        """Return the unit attitude quaternion (4,) ``[w, x, y, z]`` body to NED."""
        return np.array(self._x[3:7])

    @property
    def nu(self):
        """Return the body velocity (6,) ``[u, v, w, p, q, r]``."""
        return np.array(self._x[7:13])

    @property
    def current_velocity(self):
        """Return the world-frame current velocity used in the last step (3,)."""
        if self._vc_const is not None:
            return np.array(self._vc_const)
        if self.current is not None:
            return np.array(self.current.velocity)
        return np.zeros(3)

    @property
    def thrust(self):
        """Return the actual thruster forces (n,) (N); in ideal mode the allocated ones."""
        if self.ideal_actuators:
            if not self.n_thrusters:
                return np.zeros(0)
            return self.allocator.T_pinv @ np.array(self._tau)
        f = list(self._cmd)
        for k, j in enumerate(self._lag):
            f[j] = self._x[13 + k]
        return np.array(f)

    @property
    def wrench(self):
        """Return the body force and moment the actuators apply now, (6,) (N, N m)."""
        if self.ideal_actuators:
            return np.array(self._tau)
        return self._T @ self.thrust

    applied_wrench = wrench

    @property
    def thrust_command(self):
        """Return the saturated thruster command held over the last step (n,)."""
        return np.array(self._cmd)

    # integration ---------------------------------------------------------------------
    def step(self, dt, tau=None, thrust=None):
        """
        Advance the simulation by ``dt`` with the input held constant (zero-order hold).

        Parameters
        ----------
        dt : float
            Step (s), > 0; split into ``ceil(dt / substep)`` RK4 substeps.
        tau : array_like (6,), optional
            Commanded body wrench (FRD, N and N m).
        thrust : array_like (n,), optional
            Per-thruster commands (N), in the vehicle's thruster order; saturated.
            Give at most one of ``tau`` and ``thrust``; with neither the input is zero.

        Raises
        ------
        PlantError
            If ``dt <= 0``, both inputs are given, or an input has the wrong length or
            a non-finite value (the state is left unchanged).

        """
        if not dt > 0.0:
            raise PlantError(f'dt: must be positive, got {dt}')
        if tau is not None and thrust is not None:
            raise PlantError('give tau or thrust, not both')
        if tau is not None:
            tau = [float(v) for v in tau]
            if len(tau) != 6 or not all(map(math.isfinite, tau)):
                raise PlantError(f'tau: expected 6 finite values, got {tau}')
        if thrust is not None:
            thrust = [float(v) for v in thrust]
            if len(thrust) != self.n_thrusters or not all(map(math.isfinite, thrust)):
                raise PlantError(
                    f'thrust: expected {self.n_thrusters} finite values, got {thrust}')
        if self.ideal_actuators:
            if thrust is not None:
                u = (self._T @ np.array(thrust)).tolist()
            elif tau is not None:
                u = tau
            else:
                u = [0.0] * 6
            self._tau = u
        else:
            if thrust is not None:
                cmd = thrust
            elif tau is not None:
                cmd = self.allocator.allocate(tau).tolist()
            else:
                cmd = [0.0] * self.n_thrusters
            u = [lo if f < lo else hi if f > hi else f
                 for f, lo, hi in zip(cmd, self._f_min, self._f_max)]
            self._cmd = u
        if self._vc_const is not None:
            vc = self._vc_const
        elif self.current is not None:
            vc = tuple(self.current.velocity.tolist())
        else:
            vc = (0.0, 0.0, 0.0)
        n = max(1, math.ceil(dt / self.substep - 1e-9))
        self._x = self._integrate(self._x, u, vc, dt / n, n)
        self._t += dt
        if self.current is not None:
            self.current.step(dt)

    @property
    def failed_thrusters(self):
        """Return the indices of the thrusters failed by :meth:`set_failed_thrusters`."""
        return self._failed

    def set_failed_thrusters(self, indices):
        """
        Inject a thruster failure: the given thrusters deliver zero thrust from now on.

        The failed thrusters' limits become zero (so their saturated command is zero)
        and their lagged thrust drops to zero at once; the plant's own allocation of a
        commanded wrench does not know about the failure, as on a real vehicle. An empty
        list repairs every thruster. The failure persists across :meth:`reset`.

        Parameters
        ----------
        indices : sequence of int
            Thruster indices (0-based, the vehicle's order).

        Raises
        ------
        PlantError
            With ideal actuators (no thrusters are simulated) or an invalid index.

        """
        from uuv_smc.core.model.thrusters import disabled_indices

        if self.ideal_actuators:
            raise PlantError('thruster failures need ideal_actuators=False')
        try:
            failed = disabled_indices(indices, self.n_thrusters)
        except ValueError as exc:
            raise PlantError(str(exc)) from None
        self._failed = failed
        self._f_min = self.allocator.f_min.tolist()
        self._f_max = self.allocator.f_max.tolist()
        for i in failed:
            self._f_min[i] = self._f_max[i] = 0.0
            self._cmd[i] = 0.0
            if i in self._lag:
                self._x[13 + self._lag.index(i)] = 0.0

    def _integrate(self, x, u, vc, h, n):
        rhs = self._rhs
        hh = 0.5 * h
        h6 = h / 6.0
        sqrt = math.sqrt
        for _ in range(n):
            k1 = rhs(x, u, vc)
            k2 = rhs([a + hh * b for a, b in zip(x, k1)], u, vc)
            k3 = rhs([a + hh * b for a, b in zip(x, k2)], u, vc)
            k4 = rhs([a + h * b for a, b in zip(x, k3)], u, vc)
            x = [a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
                 for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]
            qn = 1.0 / sqrt(x[3] * x[3] + x[4] * x[4] + x[5] * x[5] + x[6] * x[6])
            x[3] *= qn
            x[4] *= qn
            x[5] *= qn
            x[6] *= qn
        return x

    def derivative(self, u=None):
        """
        Return the full state derivative now (13 + lagged thrusters), for tests.

        Parameters
        ----------
        u : array_like, optional
            Wrench (ideal actuators) or saturated thruster command; default the input
            of the last step.

        Returns
        -------
        ndarray
            ``[p_dot, q_dot, nu_dot, f_dot]``.

        """
        if u is None:
            u = self._tau if self.ideal_actuators else self._cmd
        vc = self._vc_const or tuple(self.current_velocity.tolist())
        return np.array(self._rhs(self._x, [float(v) for v in u], vc))
