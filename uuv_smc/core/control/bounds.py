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
The bounded approach on components (theory sec. 7), for the laws of the kernel.

The ellipsoid bound of the reference velocity (eq. 7.1), the braking profile of its
error-driven part (eq. 7.2), the approach's tail (eq. 7.4), the conditional integration's
mask and the speed governor; written, as :mod:`uuv_smc.core.control.kernel` is, on
components with an arithmetic backend ``ops`` (one controller or a batch).
:mod:`uuv_smc.core.control.approach` holds the array-level helpers (the bound's speeds and
decelerations from the nominal model).
"""

__all__ = ['bound_velocity', 'brake_velocity', 'brake_yaw', 'unbounded', 'governor',
           'latch_tail',
           'TAIL_STILL', 'GOV_SHRINK', 'GOV_RECOVER', 'GOV_MARGIN', 'GOV_CEIL']


# -- the bound (theory sec. 7.1, eq. 7.1) ---------------------------------------------------
def bound_velocity(ops, nu_r, nu_r_dot, v_max):
    """
    Bound ``nu_r``: translation in the ellipsoid of ``v_max``, the yaw rate by ``v_max[5]``.

    Returns ``(nu_r, nu_r_dot, lim_t, lim_y)``: the bounded reference velocity, its exact
    derivative, and whether the translation and the yaw rate were bounded (inside the
    bound the inputs come back unchanged, to the bit).
    (:func:`uuv_smc.core.control.approach.bound_reference_velocity` is its array form.)
    """
    x0 = nu_r[0] / v_max[0]
    x1 = nu_r[1] / v_max[1]
    x2 = nu_r[2] / v_max[2]
    n2 = x0 * x0 + x1 * x1 + x2 * x2
    lim_t = n2 > 1.0
    b = list(nu_r)
    bd = list(nu_r_dot)
    if ops.any_(lim_t):
        n2s = ops.where(lim_t, n2, 1.0)
        n = ops.sqrt(n2s)
        # d/dt (x / |x|) = (x_dot - x (x . x_dot) / |x|^2) / |x|, x = W^-1 nu_r
        xd = (x0 * nu_r_dot[0] / v_max[0] + x1 * nu_r_dot[1] / v_max[1]
              + x2 * nu_r_dot[2] / v_max[2]) / n2s
        for i in range(3):
            b[i] = ops.where(lim_t, nu_r[i] / n, nu_r[i])
            bd[i] = ops.where(lim_t, (nu_r_dot[i] - nu_r[i] * xd) / n, nu_r_dot[i])
    lim_y = abs(b[5]) > v_max[5]
    if ops.any_(lim_y):
        b[5] = ops.where(lim_y, ops.copysign(v_max[5], b[5]), b[5])
        bd[5] = ops.where(lim_y, 0.0, bd[5])
    return b, bd, lim_t, lim_y


def brake_velocity(ops, k, e, e_dot, inv_a2, tail=None):
    """
    Bound the error-driven reference speed by the braking profile (theory eq. 7.2).

    The error-driven part of the reference translation is ``f = k e`` per DOF (``k`` (3):
    ``2 Lambda`` of the integral surface, ``Lambda`` plain, ``Kd^-1 Kp`` of the PID; 1/s),
    ``e`` (3) the position error ``e_p`` (m, body frame), ``e_dot`` (3) its rate (m/s; or
    None: no derivative wanted), ``inv_a2`` (3) the braking decelerations ``a_i`` as
    ``1 / a_i^2`` (s^4/m^2; 0: none on that DOF). The bound is ``||f|| <= v_b =
    sqrt(2 a(u) ||e||)``, with ``a(u) = 1 / ||A^-1 u||``, ``u = e / ||e||``, ``A =
    diag(a_i)`` (the deceleration along ``e``, an ellipsoid over the DOFs), i.e. ``v_b^2 =
    2 ||e||^2 / ||A^-1 e||``: the speed from which ``a(u)`` stops the vehicle within
    ``||e||``; flown exactly, ``v_b`` decelerates at ``a(u)``. It binds where
    ``||f||^2 ||A^-1 e|| > 2 ||e||^2`` (never at ``e = 0``); there ``f`` is scaled by
    ``1 / r``, ``r^2 = ||f||^2 ||A^-1 e|| / (2 ||e||^2)`` (its direction kept), with the
    exact derivative

        r_dot / r = f . f_dot / ||f||^2 + (sum_i e_i e_dot_i / a_i^2) / (2 ||A^-1 e||^2)
                    - e . e_dot / ||e||^2.

    ``tail = (k_x, r_h, on)`` adds the approach's tail (theory eq. 7.4) where ``on``: ``f =
    k e + k_x (||e|| - r_h)_+ e / ||e||`` (``k_x`` (3) 1/s, ``r_h`` m), the linear law's
    slope raised by ``k_x`` beyond ``r_h``, continuous at ``r_h``, with ``f_dot = k e_dot
    + w e_dot + w_dot e``, ``w = k_x (1 - r_h / ||e||)``, ``w_dot = k_x r_h e . e_dot /
    ||e||^3``; the braking bound then applies to that ``f``.

    Returns ``(lim_b, f, f_dot)``: whether the bound binds and, where it binds or the tail
    is on, the error-driven speed and its derivative (``f_dot`` None without ``e_dot``);
    ``(False, None, None)`` when neither binds nor is on anywhere, checked before
    anything else is computed (the control loop's case).
    """
    e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    q2 = e[0] * e[0] * inv_a2[0] + e[1] * e[1] * inv_a2[1] + e[2] * e[2] * inv_a2[2]
    f = [k[0] * e[0], k[1] * e[1], k[2] * e[2]]
    f_dot = None
    on = False
    if tail is not None and ops.any_(tail[2]):
        k_x, r_h, on = tail
        n = ops.sqrt(e2)
        on = on & (n > r_h)
        if ops.any_(on):
            ns = ops.where(on, n, 1.0)
            w = ops.where(on, 1.0 - r_h / ns, 0.0)
            if e_dot is not None:
                wd = ops.where(on, r_h * (e[0] * e_dot[0] + e[1] * e_dot[1]
                                          + e[2] * e_dot[2]) / (ns * ns * ns), 0.0)
                f_dot = [k[i] * e_dot[i] + k_x[i] * (w * e_dot[i] + wd * e[i])
                         for i in range(3)]
            f = [f[i] + k_x[i] * w * e[i] for i in range(3)]
    f2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2]
    lim_b = f2 * ops.sqrt(q2) > 2.0 * e2
    if not ops.any_(lim_b):
        if ops.any_(on):
            return lim_b, f, f_dot
        return lim_b, None, None
    if f_dot is None and e_dot is not None:
        f_dot = [k[0] * e_dot[0], k[1] * e_dot[1], k[2] * e_dot[2]]
    # where it binds e2 > 0 and q2 > 0 (else both sides are 0); elsewhere any positive
    e2s = ops.where(lim_b, e2, 1.0)
    q2s = ops.where(lim_b, q2, 1.0)
    f2s = ops.where(lim_b, f2, 1.0)
    r = ops.sqrt(f2s * ops.sqrt(q2s) / (2.0 * e2s))
    out = [ops.where(lim_b, f[i] / r, f[i]) for i in range(3)]
    if e_dot is None:
        return lim_b, out, None
    rr = ((f[0] * f_dot[0] + f[1] * f_dot[1] + f[2] * f_dot[2]) / f2s
          + (e[0] * e_dot[0] * inv_a2[0] + e[1] * e_dot[1] * inv_a2[1]
             + e[2] * e_dot[2] * inv_a2[2]) / (2.0 * q2s)
          - (e[0] * e_dot[0] + e[1] * e_dot[1] + e[2] * e_dot[2]) / e2s)
    out_d = [ops.where(lim_b, (f_dot[i] - f[i] * rr) / r, f_dot[i]) for i in range(3)]
    return lim_b, out, out_d


def brake_yaw(ops, k, e, e_dot, inv_2a):
    """
    Bound the error-driven yaw rate ``f = k e`` by the braking profile (theory eq. 7.6).

    ``k`` the law's slope in yaw (1/s: ``2 Lambda``, ``Lambda`` or ``Kp / Kd``), ``e`` the
    heading error (rad), ``e_dot`` its rate (rad/s), ``inv_2a`` the braking profile's
    ``1 / (2 a)`` (s^2/rad; 0: none). The bound is ``|f| <= sqrt(2 a |e|)``, the rate from
    which ``a`` stops the turn within ``|e|``, as eq. 7.2 for the translation; it binds
    where ``k^2 e^2 / (2 a) > |e|``, i.e. beyond ``|e| = 2 a / k^2``. There the rate is
    ``sign(e) sqrt(2 a |e|)``, with the exact derivative ``a e_dot / sqrt(2 a |e|)``.

    Returns ``(lim, f, f_dot)``: whether it binds and, where it does, the bounded rate and
    its derivative; ``(False, None, None)`` where it binds nowhere.
    """
    ae = abs(e)
    lim = k * k * e * e * inv_2a > ae
    if not ops.any_(lim):
        return lim, None, None
    # where it binds inv_2a > 0 and |e| > 0
    inv = ops.where(lim, inv_2a, 1.0)
    v = ops.sqrt(ops.where(lim, ae, 1.0) / inv)
    return lim, ops.copysign(v, e), 0.5 * e_dot / (inv * v)


def unbounded(ops, e, lim_t, lim_y):
    """Return ``e`` with the bounded blocks zeroed (conditional integration, sec. 7)."""
    return [ops.where(lim_t, 0.0, e[0]), ops.where(lim_t, 0.0, e[1]),
            ops.where(lim_t, 0.0, e[2]), e[3], e[4], ops.where(lim_y, 0.0, e[5])]


#: Speed governor: shrink and recovery rates of ``kappa`` (1/s; the approach ramps up from
#: the speed flown to the full bound in about 1 / GOV_RECOVER seconds), normalised speed
#: margin above the flown speed (-), and the largest ``kappa`` (-): while the approach is
#: bounded and the thrusters have headroom, ``kappa`` rises above 1 toward it, so the
#: cruise is limited by the thrust, not by a nominal model that underrates the speed.
GOV_SHRINK, GOV_RECOVER, GOV_MARGIN, GOV_CEIL = 1.0, 0.5, 0.1, 2.0


def governor(ops, st, v_max, nu, lim_t, saturated, dt):
    """
    Advance the speed governor's ``kappa`` (``st.gov_k``) by one period after an output.

    The bound of :func:`~uuv_smc.core.control.approach.velocity_bound` comes from the
    nominal model; a model whose damping is a third of the vehicle's (the WU BlueROV2
    against the VB data) overrates the top speed threefold, and the vehicle then cruises
    with the wrench saturated and a large ``s'``, whose ``M_hat a`` carries the model's
    coupling errors into roll and pitch. While the translation is bounded and the wrench
    saturates, ``kappa`` shrinks the translation ellipsoid toward the speed actually
    flown, never below it plus :data:`GOV_MARGIN` (so the vehicle keeps accelerating).
    While it is bounded and the wrench does not saturate, ``kappa`` rises toward
    :data:`GOV_CEIL`: a model that underrates the speed, or whose error the law has no
    term for (``inverse_dynamics`` while ``z`` holds), would otherwise cruise below what
    the thrusters hold; so the cruise settles at the edge of the thrust. Once the bound
    releases, ``kappa`` returns to 1 at the same rate. At the onset of a bounded approach
    ``kappa`` starts from the speed flown, so a far reference ramps the thrust up instead
    of stepping it. It stays 1 while the bound is inactive (ordinary tracking is
    unchanged).
    """
    k = st.gov_k
    onset = lim_t & ops.not_(st.gov_on)
    st.gov_on = lim_t
    shrink = lim_t & saturated
    x0 = nu[0] / v_max[0]
    x1 = nu[1] / v_max[1]
    x2 = nu[2] / v_max[2]
    flown = ops.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    floor = ops.minimum(GOV_CEIL, flown + GOV_MARGIN)
    # bounded and within the thrust: seek it (up to GOV_CEIL); released: back toward 1
    free = ops.where(lim_t, ops.minimum(GOV_CEIL, k + GOV_RECOVER * dt),
                     ops.where(k < 1.0, ops.minimum(1.0, k + GOV_RECOVER * dt),
                               ops.maximum(1.0, k - GOV_RECOVER * dt)))
    # at the onset of an approach: start from the speed flown (no step of thrust)
    k_new = ops.where(onset, ops.minimum(k, floor),
                      ops.where(shrink, ops.maximum(k - GOV_SHRINK * dt, floor), free))
    k_new = ops.where(shrink, ops.minimum(k_new, st.gov_k), k_new)
    st.gov_k = ops.where(ops.isfinite(k_new), k_new, st.gov_k)


#: A reference slower than this is a point to arrive at, for the approach's tail (m/s).
TAIL_STILL = 0.01


def latch_tail(ops, st, g, e, nu_d, lim_t):
    """
    Latch the tail (theory eq. 7.4) after an output: on once the translation is bounded.

    Only toward a reference at rest (``||nu_d[:3]|| <= TAIL_STILL``: a step, a one-point
    trajectory): a vehicle that fell behind a moving reference (a helix in a strong
    current) catches up at the gains it was tuned with. It stays on until ``||e_p|| <=
    r_h``, where its extra speed has fallen to zero, so the hand-back to the linear law is
    continuous, or until the reference moves; ordinary tracking never bounds the
    translation and never turns it on. The laws call it only when the tail exists
    (``g.tail_k``) and the translation is bounded or the tail latched: in ordinary
    tracking it costs them two checks.
    """
    k_x = g.tail_k
    # a batch's case without a tail has k_x = 0 (batch._OPTIONAL): never latched
    has = (k_x[0] > 0.0) | (k_x[1] > 0.0) | (k_x[2] > 0.0)
    far = e[0] * e[0] + e[1] * e[1] + e[2] * e[2] > g.tail_r * g.tail_r
    still = nu_d[0] * nu_d[0] + nu_d[1] * nu_d[1] + nu_d[2] * nu_d[2] <= TAIL_STILL ** 2
    st.tail_on = (st.tail_on | lim_t) & far & has & still
