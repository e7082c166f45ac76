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
The generated state derivative of the plant: straight-line scalar Python per vehicle.

The vehicle's constants are inlined as exact float literals and structurally zero matrix
entries dropped (the BlueROV2's matrices are diagonal, the RexROV's are full). That
removes all per-call array allocation and ``np.linalg`` work from the hot path of
:class:`~uuv_smc.core.model.plant.Plant`. The equations are those of
:mod:`uuv_smc.core.model.dynamics`.
"""

import numpy as np

__all__ = ['generate_derivative_source', 'build_derivative']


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
