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
The control laws written once, on components, for one controller or a batch of cases.

A 6-vector is a list of six components; a component is a float (one controller) or an
array of shape (B,) (a batch), with the arithmetic backend ``ops`` of
:mod:`uuv_smc.core.control.ops`. :class:`~uuv_smc.core.control.laws.SlidingModeController`
and :class:`~uuv_smc.core.control.laws.PidController` (the node's controllers) call these
functions with :data:`~uuv_smc.core.control.ops.SCALAR`; the batched engine with
:data:`~uuv_smc.core.control.ops.ARRAY`, so a case of a batch is flown by the very law the
node runs, to the bit. The equations are those of docs/theory.md (sections 2-7); the
classes document the gains.

The nominal model's constants and the thrusters' (:mod:`uuv_smc.core.control.terms`) are
shared by the batch (one nominal vehicle); gains and states may differ per case.
"""

import math

from uuv_smc.core.control.bounds import bound_velocity
from uuv_smc.core.control.bounds import brake_velocity
from uuv_smc.core.control.bounds import brake_yaw
from uuv_smc.core.control.bounds import governor
from uuv_smc.core.control.bounds import latch_tail
from uuv_smc.core.control.bounds import unbounded
from uuv_smc.core.geometry.rotations import cross3
from uuv_smc.core.geometry.rotations import error_quaternion

__all__ = ['desired_lists', 'tracking', 'bound_velocity', 'brake_velocity', 'SmcState',
           'PidState', 'smc_update', 'pid_update']


def _l(x):
    return x.tolist() if hasattr(x, 'tolist') else [float(v) for v in x]


def desired_lists(d):
    """Return a ``DesiredState`` as the kernel's ``(p, q, v, w, a, alpha)`` lists."""
    return (_l(d.p), _l(d.q), _l(d.v), _l(d.w), _l(d.a), _l(d.alpha))


# -- tracking errors (theory eqs. 2.1-2.5) -------------------------------------------------
def tracking(ops, p, q, nu, d):
    """
    Return ``(e, e_dot, nu_tilde, nu_d, nu_d_dot)`` as component lists (theory sec. 2).

    ``p`` (3), ``q`` (4), ``nu`` (6) are the measured state's components; ``d`` is a
    tuple ``(p_d, q_d, v_d, w_d, a_d, alpha_d)`` of component lists (world frame).
    A zero quaternion gives NaN errors (the controller then outputs zero).
    """
    w, x, y, z = q
    n2 = w * w + x * x + y * y + z * z
    n = ops.sqrt(ops.where(n2 > 0.0, n2, math.nan))
    w, x, y, z = w / n, x / n, y / n, z / n
    # columns of R (body axes in the world frame); R^T v = (c0 . v, c1 . v, c2 . v)
    c0 = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))
    c1 = (2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x))
    c2 = (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))

    def rt(v):
        return (c0[0] * v[0] + c0[1] * v[1] + c0[2] * v[2],
                c1[0] * v[0] + c1[1] * v[1] + c1[2] * v[2],
                c2[0] * v[0] + c2[1] * v[1] + c2[2] * v[2])

    pd, qd, vd_w, wd_w, ad_w, al_w = d
    om = nu[3:]
    e_p = rt((pd[0] - p[0], pd[1] - p[1], pd[2] - p[2]))
    b0, b1, b2, b3 = qd
    nb2 = b0 * b0 + b1 * b1 + b2 * b2 + b3 * b3
    nb = ops.sqrt(ops.where(nb2 > 0.0, nb2, math.nan))
    b0, b1, b2, b3 = b0 / nb, b1 / nb, b2 / nb, b3 / nb
    # q_e = conj(q) * q_d (rotations.error_quaternion, the one attitude-error formula)
    we, ex, ey, ez = error_quaternion(w, x, y, z, b0, b1, b2, b3)
    eps = (ex, ey, ez)
    sgn = ops.where(we >= 0.0, 1.0, -1.0)
    vd = rt(vd_w)
    wd = rt(wd_w)
    nu_d = list(vd + wd)
    nt = [a - b for a, b in zip(nu_d, nu)]
    nta = nt[3:]
    oxe = cross3(om, e_p)
    exn = cross3(eps, nta)
    oxv = cross3(om, vd)
    oxw = cross3(om, wd)
    ad = rt(ad_w)
    al = rt(al_w)
    e = list(e_p) + [2.0 * sgn * eps[0], 2.0 * sgn * eps[1], 2.0 * sgn * eps[2]]
    e_dot = [nt[0] - oxe[0], nt[1] - oxe[1], nt[2] - oxe[2],
             sgn * (we * nta[0] - exn[0]), sgn * (we * nta[1] - exn[1]),
             sgn * (we * nta[2] - exn[2])]
    nu_d_dot = [ad[0] - oxv[0], ad[1] - oxv[1], ad[2] - oxv[2],
                al[0] - oxw[0], al[1] - oxw[1], al[2] - oxw[2]]
    return e, e_dot, nt, nu_d, nu_d_dot


# -- states ----------------------------------------------------------------------------------
class _StartEstimate:
    """
    Least-squares estimate of a constant unmodelled wrench after a reset (theory eq. 6.4).

    The momentum residual ``r(t) = M_hat (nu(t) - nu(0)) - int (tau - C_hat nu - D_hat nu
    - g_hat) dt`` grows as ``d t + c``; ``d_hat`` is the least-squares slope over the
    window. The intercept ``c`` takes up the wrench the lagging thrusters have not yet
    delivered (about ``-tau T_lag`` after a step of the command), which would otherwise
    bias the estimate after a start with a large error. ``on``: the cases still
    estimating (a saturated step ends a case's estimate: its applied wrench is unknown).
    """

    def __init__(self, window, on):
        self.window = float(window)
        self.on = on
        self.t = 0.0
        self.nu0 = None
        self.impulse = [0.0] * 6
        self.n = 0
        self.st = 0.0
        self.sr = [0.0] * 6
        self.tr = [0.0] * 6
        self.tt = 0.0

    def observe(self, nom, nu):
        """Add the residual now; return ``d_hat`` once the window is full (else None)."""
        if self.nu0 is None:
            self.nu0 = list(nu)
        r = nom.mass([a - b for a, b in zip(nu, self.nu0)])
        r = [a - b for a, b in zip(r, self.impulse)]
        t = self.t
        self.n += 1
        self.st += t
        self.sr = [a + b for a, b in zip(self.sr, r)]
        self.tr = [a + t * b for a, b in zip(self.tr, r)]
        self.tt += t * t
        if t >= self.window - 1e-9 and self.n >= 3:
            var = self.tt - self.st * self.st / self.n
            return [(a - self.st * b / self.n) / var for a, b in zip(self.tr, self.sr)]
        return None


class SmcState:
    """
    The sliding mode law's states: ``z``, super-twisting ``v``, adaptive ``kappa``, governor.

    Parameters
    ----------
    zero : float or ndarray
        ``0.0`` (one controller) or ``np.zeros(B)`` (a batch): the shape of a component.
    start_window : float
        Window of the start-up estimate (s); 0: none.

    """

    def __init__(self, zero, start_window=0.0):
        self.z = [zero] * 6
        self.v = [zero] * 6
        self.kappa = [zero + 1.0, zero + 1.0]
        self.gov_k = zero + 1.0
        self.gov_on = zero != zero
        self.tail_on = zero != zero
        self.est = _StartEstimate(start_window, zero == zero) if start_window > 0.0 else None


class PidState:
    """The PID's states: the integral ``z``, the governor, the tail (see :class:`SmcState`)."""

    def __init__(self, zero):
        self.z = [zero] * 6
        self.gov_k = zero + 1.0
        self.gov_on = zero != zero
        self.tail_on = zero != zero


def _sumsq(x):
    acc = x[0] * x[0]
    for c in x[1:]:
        acc = acc + c * c
    return acc


def _block_unit(ops, sigma, rho):
    """Return ``rho * sigma / max(||sigma_blk||, 1)`` per 3-block (theory eq. 4.2)."""
    out = []
    for i in (0, 3):
        blk = sigma[i:i + 3]
        n = ops.sqrt(blk[0] * blk[0] + blk[1] * blk[1] + blk[2] * blk[2])
        den = ops.where(n > 1.0, n, 1.0)
        out += [rho[i + j] * (blk[j] / den) for j in range(3)]
    return out


def _rho_bound(ops, g, nom, m_a, cor, dmp, res):
    """Return the per-block bound of ``||eta_unc||`` (theory eq. 5.3), per DOF."""
    b_m, b_d, b_g = g.beta
    w = [b_m * (abs(m_a[i]) + abs(cor[i])) + b_d * abs(dmp[i]) + b_g * abs(res[i])
         + g.dist[i] for i in range(6)]
    b = nom.inverse_abs(w)
    out = []
    for i in (0, 3):
        blk = b[i:i + 3]
        r = ops.sqrt(blk[0] * blk[0] + blk[1] * blk[1] + blk[2] * blk[2]) / (1.0 - b_m)
        out += [r, r, r]
    return out


def _adapt(ops, st, g, sigma, dt, mask):
    """``kappa_dot = gamma (||sigma_blk|| - 1)_+ - leakage (kappa - 1)`` (theory eq. 6.1)."""
    for j, i in enumerate((0, 3)):
        blk = sigma[i:i + 3]
        n = ops.sqrt(blk[0] * blk[0] + blk[1] * blk[1] + blk[2] * blk[2])
        kdot = g.gamma * ops.maximum(n - 1.0, 0.0) - g.leak * (st.kappa[j] - 1.0)
        k = st.kappa[j] + kdot * dt
        ok = mask & ops.isfinite(k)
        st.kappa[j] = ops.where(ok, ops.minimum(ops.maximum(k, 1.0), g.kappa_max),
                                st.kappa[j])


# -- the laws ------------------------------------------------------------------------------
def smc_update(ops, st, g, nom, cut, p, q, nu, d, dt):
    """
    One update of the sliding mode law (theory secs. 3-7); advances the states ``st``.

    Parameters
    ----------
    ops : backend
        :data:`~uuv_smc.core.control.ops.SCALAR` or :data:`~uuv_smc.core.control.ops.ARRAY`.
    st : SmcState
        The states (updated in place).
    g : object
        The gains as components (``SlidingModeController`` builds it).
    nom : NominalTerms
        The nominal model.
    cut : Cut
        The wrench limits and the thrusters' cut.
    p, q, nu : list
        Measured position (3), attitude (4), body velocity (6) components.
    d : tuple
        Desired ``(p, q, v, w, a, alpha)`` components (world frame).
    dt : float
        Control period (s); no integration if not positive and finite.

    Returns
    -------
    tuple
        ``(tau, s, e, nu_tilde, tau_eq, tau_robust, saturated)``, component lists and a
        bool (or bool array).

    """
    e, e_dot, nt, nu_d, nu_d_dot = tracking(ops, p, q, nu, d)
    lam = g.lam
    lam2 = g.lam2
    zi = None
    # s = nu_r - nu with the reference velocity nu_r (eqs. 3.1-3.3, 7.1)
    if g.integral:
        zi = [lam2[i] * st.z[i] for i in range(6)]
        s = [nt[i] + 2.0 * lam[i] * e[i] + zi[i] for i in range(6)]
        nrd = [nu_d_dot[i] + 2.0 * lam[i] * e_dot[i] + lam2[i] * e[i] for i in range(6)]
    else:
        s = [nt[i] + lam[i] * e[i] for i in range(6)]
        nrd = [nu_d_dot[i] + lam[i] * e_dot[i] for i in range(6)]
    lim_t = lim_y = lim_e = lim = False
    if g.v_max is not None:
        # the approach part nu_d + 2 Lambda e is bounded (eq. 7.1); the integral term
        # Lambda^2 z stays whole (it holds on a bounded block, so adds no derivative)
        vm = g.v_max
        vm = [vm[0] * st.gov_k, vm[1] * st.gov_k, vm[2] * st.gov_k, vm[3], vm[4], vm[5]]
        if zi is None:
            ap = [s[i] + nu[i] for i in range(6)]
            apd = list(nrd)
        else:
            ap = [s[i] + nu[i] - zi[i] for i in range(6)]
            apd = [nrd[i] - lam2[i] * e[i] for i in range(6)]
        lim_b = tail = False
        if g.brake is not None:
            # its error-driven part within the braking profile (eq. 7.2), with the tail
            # of an approach (eq. 7.4)
            tail = st.tail_on if g.tail_k is not None and ops.any_(st.tail_on) else False
            lim_b, f, fd = brake_velocity(ops, g.brake_k, e, e_dot, g.brake,
                                          None if tail is False else (g.tail_k, g.tail_r, tail))
            if f is not None:
                m = lim_b | tail
                ap = [ops.where(m, nu_d[i] + f[i], ap[i]) for i in range(3)] + ap[3:]
                apd = [ops.where(m, nu_d_dot[i] + fd[i], apd[i]) for i in range(3)] + apd[3:]
        lim_w = False
        if g.brake_yaw is not None:
            # the error-driven yaw rate within its braking profile (eq. 7.6)
            lim_w, fw, fwd = brake_yaw(ops, g.yaw_k, e[5], e_dot[5], g.brake_yaw[0])
            if fw is not None:
                ap[5] = ops.where(lim_w, nu_d[5] + fw, ap[5])
                apd[5] = ops.where(lim_w, nu_d_dot[5] + fwd, apd[5])
        b, bd, lim_e, lim_y = bound_velocity(ops, ap, apd, vm)
        lim_y = lim_y | lim_w
        lim_t = lim_e | lim_b
        lim = lim_t | lim_y | tail
        if ops.any_(lim):
            if zi is None:
                s = [ops.where(lim, b[i] - nu[i], s[i]) for i in range(6)]
                nrd = [ops.where(lim, bd[i], nrd[i]) for i in range(6)]
            else:
                ue = unbounded(ops, e, lim_t, lim_y)
                s = [ops.where(lim, b[i] + zi[i] - nu[i], s[i]) for i in range(6)]
                nrd = [ops.where(lim, bd[i] + lam2[i] * ue[i], nrd[i]) for i in range(6)]
    a_eq = [nrd[i] + g.k[i] * s[i] for i in range(6)]
    cor = nom.coriolis(nu)
    if ops.any_(lim_t):
        # in a bounded approach the damping D(nu) acts on the bounded reference velocity,
        # not on the velocity flown (theory eq. 7.7); D(nu) nu elsewhere, the same bits
        dmp = nom.damping_along(nu, [ops.where(lim_t, b[i], nu[i]) for i in range(3)]
                                + list(nu[3:]))
    else:
        dmp = nom.damping(nu)
    res = nom.restoring(ops, q)
    m_a = nom.mass(a_eq)
    tau_eq = [m_a[i] + cor[i] + dmp[i] + res[i] for i in range(6)]
    est = st.est
    if est is not None:
        d_hat = est.observe(nom, nu)
        if d_hat is not None:
            # hand the force estimate to the super-twisting integral (theory eq. 6.4)
            fin = ops.isfinite(_sumsq(d_hat))
            d_hat = [ops.where(fin, c, 0.0) for c in d_hat]
            v = nom.inverse([-c for c in d_hat])
            for i in range(3):
                st.v[i] = ops.where(est.on, ops.clip(v[i], -g.v_lim[i], g.v_lim[i]), st.v[i])
            st.est = est = None
    sigma = [s[i] * g.inv_eps[i] for i in range(6)]
    if g.robust:
        kap6 = [st.kappa[0]] * 3 + [st.kappa[1]] * 3
        rho = [g.rho0[i] * kap6[i] for i in range(6)] if g.adaptive else list(g.rho0)
        if g.bounds:
            rb = _rho_bound(ops, g, nom, m_a, cor, dmp, res)
            rho = [rho[i] + rb[i] for i in range(6)]
        if g.term == 'unit_vector':
            delta_a = _block_unit(ops, sigma, rho)
        elif g.term == 'saturation':
            delta_a = [rho[i] * ops.clip(sigma[i], -1.0, 1.0) for i in range(6)]
        else:
            # delta_a = kappa k1 |s|^(1/2) sat(s/eps) + v + rho sat(s/eps)  (eq. 6.3)
            k1 = [g.k1[i] * kap6[i] for i in range(6)] if g.adaptive else g.k1
            delta_a = [(k1[i] * ops.sqrt(abs(s[i])) + rho[i]) * ops.clip(sigma[i], -1.0, 1.0)
                       + st.v[i] for i in range(6)]
        tau_r = nom.mass(delta_a)
    else:
        tau_r = [0.0] * 6
    tau, sat = cut.apply(ops, [tau_eq[i] + tau_r[i] for i in range(6)], lim)
    dt_ok = 0.0 < dt < math.inf
    if est is not None:
        # a saturated step ends the estimate: the applied wrench is unknown
        est.on = est.on & ops.not_(sat)
        if dt_ok:
            net = [tau[i] - (cor[i] + dmp[i] + res[i]) for i in range(6)]
            est.impulse = [ops.where(est.on, a + b * dt, a) for a, b in zip(est.impulse, net)]
            est.t += dt
        if not ops.any_(est.on):
            st.est = None
    if g.v_max is not None and dt_ok:
        governor(ops, st, g.v_max, nu, lim_t, sat, dt)
        if g.tail_k is not None and (ops.any_(lim_t) or ops.any_(st.tail_on)):
            latch_tail(ops, st, g, e, nu_d, lim_t)
    if dt_ok:
        _integrate_smc(ops, st, g, e, sigma, dt, sat, lim_t, lim_y)
    return tau, s, e, nt, tau_eq, tau_r, sat


def _integrate_smc(ops, st, g, e, sigma, dt, sat, lim_t, lim_y):
    # conditional integration (theory sec. 7): nothing integrates on a saturated step; z
    # holds on a bounded block (it would wind up on an error of metres); v and kappa
    # follow the bounded s
    ok = ops.not_(sat)
    if not ops.any_(ok) and not g.adaptive:
        return
    if g.integral:
        ue = unbounded(ops, e, lim_t, lim_y)
        z = [ops.clip(st.z[i] + ue[i] * dt, -g.z_lim[i], g.z_lim[i]) for i in range(6)]
        keep = ok & ops.isfinite(_sumsq(z))
        st.z = [ops.where(keep, z[i], st.z[i]) for i in range(6)]
    if g.robust and g.term == 'super_twisting':
        v = [ops.clip(st.v[i] + g.k2[i] * ops.clip(sigma[i], -1.0, 1.0) * dt,
                      -g.v_lim[i], g.v_lim[i]) for i in range(6)]
        keep = ok & ops.isfinite(_sumsq(v))
        st.v = [ops.where(keep, v[i], st.v[i]) for i in range(6)]
    if g.adaptive:
        mask = (ok & g.robust) | (ops.not_(ok) & ops.not_(lim_t | lim_y))
        if ops.any_(mask):
            _adapt(ops, st, g, sigma, dt, mask)


def _speed_feedforward(ops, g, nom, nu_r, b, vm, e_dot, nu_d_dot, fd, braked, lim_t):
    """
    Return the PID's feed-forward ``M_hat (b . b_dot / |b|^2) b`` of a bounded approach.

    Where the translation is bounded (``lim_t``), the change of speed of its bounded
    reference ``b`` (theory eq. 7.5): a velocity loop of gain Kd alone lags a braking
    reference by ``M_hat a / Kd``. Along ``b`` only: the turn of ``b`` in the body frame
    (omega x b while the vehicle pitches, omega x e of a far e) is the rigid body's own
    C(nu) nu, which the PID does not cancel. ``b_dot`` is the exact derivative of eqs.
    7.1-7.4: from ``nu_d_dot + Kd^-1 Kp e_dot``, or the braking profile's ``fd`` where it
    binds or the tail is on (``braked``). Called only in a bounded approach.
    """
    nrd = [ops.where(braked, nu_d_dot[i] + fd[i], nu_d_dot[i] + g.brake_k[i] * e_dot[i])
           if fd is not None else nu_d_dot[i] + g.brake_k[i] * e_dot[i] for i in range(3)]
    _, bd, _, _ = bound_velocity(ops, nu_r, nrd + [0.0] * 3, vm)
    bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2]
    w = ops.where(lim_t & (bb > 0.0), (b[0] * bd[0] + b[1] * bd[1] + b[2] * bd[2])
                  / ops.where(bb > 0.0, bb, 1.0), 0.0)
    return nom.mass([w * b[0], w * b[1], w * b[2], 0.0, 0.0, 0.0])


def pid_update(ops, st, g, nom, cut, p, q, nu, d, dt):
    """
    One update of the body-frame PID ``tau = Kp e + Ki z + Kd nu_tilde (+ g_hat(q))``.

    The same interface and returns as :func:`smc_update` (``s = nu_tilde``); the
    reference velocity ``nu_d + Kd^-1 Kp e`` is bounded (theory eq. 7.3), and where its
    translation is, the change of its speed is fed forward with ``M_hat`` (eq. 7.5), as
    is the yaw braking profile's change of rate (eq. 7.6). With
    ``coriolis_feedforward`` the nominal ``C_hat(nu) nu`` is added in roll and pitch.
    """
    e, e_dot, nt, nu_d, nu_d_dot = tracking(ops, p, q, nu, d)
    tau_eq = [g.kp[i] * e[i] + g.ki[i] * st.z[i] + g.kd[i] * nt[i] for i in range(6)]
    lim_t = lim_y = lim_e = lim = False
    if g.v_max is not None:
        # tau = Kd (nu_r - nu) + Ki z, nu_r = nu_d + Kd^-1 Kp e bounded (theory eq. 7.3)
        zi = [g.ki[i] * st.z[i] for i in range(6)]
        vm = g.v_max
        vm = [vm[0] * st.gov_k, vm[1] * st.gov_k, vm[2] * st.gov_k, vm[3], vm[4], vm[5]]
        nu_r = [nu[i] + (tau_eq[i] - zi[i]) * g.inv_kd[i] for i in range(6)]
        lim_b = tail = False
        fd = None
        if g.brake is not None:
            # its error-driven part Kd^-1 Kp e within the braking profile (eq. 7.2), with
            # the tail of an approach (eq. 7.4)
            tail = st.tail_on if g.tail_k is not None and ops.any_(st.tail_on) else False
            lim_b, f, fd = brake_velocity(ops, g.brake_k, e, e_dot, g.brake,
                                          None if tail is False else (g.tail_k, g.tail_r, tail))
            if f is not None:
                m = lim_b | tail
                nu_r = [ops.where(m, nu_d[i] + f[i], nu_r[i]) for i in range(3)] + nu_r[3:]
        lim_w = False
        if g.brake_yaw is not None:
            # the error-driven yaw rate Kp / Kd e within its braking profile (eq. 7.6)
            lim_w, fw, fwd = brake_yaw(ops, g.yaw_k, e[5], e_dot[5], g.brake_yaw[0])
            if fw is not None:
                nu_r[5] = ops.where(lim_w, nu_d[5] + fw, nu_r[5])
        b, _, lim_e, lim_r = bound_velocity(ops, nu_r, [0.0] * 6, vm)
        lim_y = lim_r | lim_w
        lim_t = lim_e | lim_b
        lim = lim_t | lim_y | tail
        if ops.any_(lim):
            m_a = _speed_feedforward(ops, g, nom, nu_r, b, vm, e_dot, nu_d_dot, fd,
                                     lim_b | tail, lim_t)
            if ops.any_(lim_w):
                # the braking profile's change of yaw rate, fed forward (eq. 7.6)
                ry = nom.mass([0.0] * 5
                              + [ops.where(lim_w & ops.not_(lim_r), nu_d_dot[5] + fwd, 0.0)])
                m_a = [m_a[i] + ry[i] for i in range(6)]
            tau_eq = [ops.where(lim, g.kd[i] * (b[i] - nu[i]) + zi[i] + m_a[i], tau_eq[i])
                      for i in range(6)]
    if g.ff:
        res = nom.restoring(ops, q)
        tau_eq = [tau_eq[i] + res[i] for i in range(6)]
    if g.cff:
        # the nominal Coriolis and centripetal moments in roll and pitch (the Munk moment
        # of a fast approach; the attitude gains alone cannot hold it, theory sec. 7.4), at
        # the velocity flown: the moment acts on it (the reference, which the vehicle lags
        # while it accelerates, over-compensated to 12.8 deg; switching between the two at
        # the bound, 11 deg of roll)
        cor = nom.coriolis(nu)
        tau_eq[3] = tau_eq[3] + cor[3]
        tau_eq[4] = tau_eq[4] + cor[4]
    tau, sat = cut.apply(ops, tau_eq, lim)
    dt_ok = 0.0 < dt < math.inf
    if g.v_max is not None and dt_ok:
        governor(ops, st, g.v_max, nu, lim_t, sat, dt)
        if g.tail_k is not None and (ops.any_(lim_t) or ops.any_(st.tail_on)):
            latch_tail(ops, st, g, e, nu_d, lim_t)
    if dt_ok:
        ok = ops.not_(sat)
        if ops.any_(ok):
            ue = unbounded(ops, e, lim_t, lim_y)
            z = [ops.clip(st.z[i] + ue[i] * dt, -g.z_lim[i], g.z_lim[i]) for i in range(6)]
            keep = ok & ops.isfinite(_sumsq(z))
            st.z = [ops.where(keep, z[i], st.z[i]) for i in range(6)]
    return tau, nt, e, nt, tau_eq, [0.0] * 6, sat
