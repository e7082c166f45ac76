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
The nominal model's terms and the thrusters' cut on components (see :mod:`.kernel`).

A product with a constant matrix is generated straight-line code summed in order, zeros
dropped (:func:`uuv_smc.core.model.derivative.build_matvec`, the plant's allocation
uses the same): the same float operations for one controller and for a batch, and the
diagonal matrices of the BlueROV2 cost six products, not thirty-six.
"""

import math

from uuv_smc.core.geometry.rotations import cross3
from uuv_smc.core.model.derivative import build_matvec

__all__ = ['NominalTerms', 'Cut']


class NominalTerms:
    """
    The nominal model's ``M``, ``M^-1``, ``C(nu) nu``, ``D(nu) nu`` and ``g(q)`` on components.

    ``mass(a) = M a``, ``inverse(x) = M^-1 x``, ``inverse_abs(x) = |M^-1| x``
    (element-wise absolute value) take and return component lists.

    Parameters
    ----------
    model : uuv_smc.core.model.dynamics.VehicleModel
        The nominal model (its terms are the reference; these are the same multiplied out).

    """

    def __init__(self, model):
        self.mass = build_matvec(model.M)
        self.inverse = build_matvec(model.M_inv)
        self.inverse_abs = build_matvec(abs(model.M_inv))
        self._d_lin = build_matvec(model.D_lin)
        self.d_quad = [float(c) for c in model.d_quad]
        self.f = -float(model.W - model.B)
        self.arm = [float(c) for c in model.W * model.r_g - model.B * model.r_b]

    def coriolis(self, nu):
        """Return ``C(nu) nu = [w x p1; v x p1 + w x p2]``, ``[p1; p2] = M nu`` (eq. 6.43)."""
        pm = self.mass(nu)
        a = cross3(nu[3:], pm[:3])
        b = cross3(nu[:3], pm[:3])
        c = cross3(nu[3:], pm[3:])
        return [a[0], a[1], a[2], b[0] + c[0], b[1] + c[1], b[2] + c[2]]

    def damping(self, nu):
        """Return ``D(nu) nu = D_lin nu + d_q |nu| nu`` (eq. 6.57)."""
        return self.damping_along(nu, nu)

    def damping_along(self, nu, x):
        """Return ``D(nu) x = D_lin x + d_q |nu| x``: the damping matrix at ``nu`` on ``x``."""
        lin = self._d_lin(x)
        return [lin[i] + self.d_quad[i] * abs(nu[i]) * x[i] for i in range(6)]

    def restoring(self, ops, q):
        """Return ``g(q) = -[(W - B) k; (W r_g - B r_b) x k]``, ``k = R^T e_z`` (eq. 4.6)."""
        w, x, y, z = q
        n2 = w * w + x * x + y * y + z * z
        n2 = ops.where(n2 != 0.0, n2, math.nan)
        k = (2.0 * (x * z - w * y) / n2, 2.0 * (y * z + w * x) / n2,
             (w * w - x * x - y * y + z * z) / n2)
        m = cross3(self.arm, k)
        f = self.f
        return [f * k[0], f * k[1], f * k[2], -m[0], -m[1], -m[2]]


# -- the thrusters' cut (theory sec. 7.2) --------------------------------------------------
class Cut:
    """
    Saturation of the wrench: per-axis limits, then the thrusters' roll/pitch-first cut.

    Parameters
    ----------
    limits : sequence of 6 float
        Per-axis bound of ``|tau_i|`` (inf if none).
    allocator : uuv_smc.core.model.thrusters.ThrusterAllocator or None
        The nominal thrusters (:meth:`~uuv_smc.core.model.thrusters.ThrusterAllocator.
        feasible_wrench` is the readable reference of the cut).

    """

    FIRST = (3, 4)

    def __init__(self, limits, allocator=None):
        self.limits = [float(v) for v in limits]
        self.allocator = allocator
        if allocator is not None:
            self._alloc = build_matvec(allocator.T_pinv)
            self.f_min = [float(v) for v in allocator.f_min]
            self.f_max = [float(v) for v in allocator.f_max]

    def _scale(self, ops, f):
        s = 1.0
        for fj, lo, hi in zip(f, self.f_min, self.f_max):
            over = fj > hi
            under = fj < lo
            den = ops.where(over | under, fj, 1.0)
            r = ops.where(over, hi / den, ops.where(under, lo / den, 1.0))
            s = ops.minimum(s, r)
        return s

    def apply(self, ops, raw, approach=True):
        """
        Return ``(tau, saturated)``: zero if ``raw`` is not finite.

        The thrusters' roll/pitch-first cut applies where ``approach`` (the bounded approach
        is limiting: a far reference, theory sec. 7.2); in ordinary tracking a wrench beyond
        the thrusters is left to the vehicle's direction-preserving allocation (the cut
        there starved the translation of a PID at 20 Hz, whose attitude demands took the
        thrust, and the vehicle drifted away; docs/benchmarks.md sec. 1).
        """
        ss = raw[0] * raw[0]
        for i in range(1, 6):
            ss = ss + raw[i] * raw[i]
        bad = ops.not_(ops.isfinite(ss))
        tau = [ops.clip(r, -lim, lim) for r, lim in zip(raw, self.limits)]
        sat = bad
        for a, b in zip(tau, raw):
            sat = sat | (a != b)
        if self.allocator is not None:
            tau, cut = self._feasible(ops, tau, approach)
            sat = sat | cut
        tau = [ops.where(bad, 0.0, t) for t in tau]
        return tau, sat

    def _feasible(self, ops, tau, approach=True):
        f = self._alloc(tau)
        cut = (self._scale(ops, f) < 1.0) & approach
        if not ops.any_(cut):
            return tau, cut
        t1 = [tau[i] if i in self.FIRST else 0.0 for i in range(6)]
        f1 = self._alloc(t1)
        s1 = self._scale(ops, f1)
        t2 = [tau[i] - t1[i] for i in range(6)]
        f2 = [a - b for a, b in zip(f, f1)]
        t1 = [c * s1 for c in t1]
        f1 = [c * s1 for c in f1]
        alpha = 1.0
        for a, b, lo, hi in zip(f2, f1, self.f_min, self.f_max):
            pos = a > 1e-12
            neg = a < -1e-12
            den = ops.where(pos | neg, a, 1.0)
            r = ops.where(pos, (hi - b) / den, ops.where(neg, (lo - b) / den, 1.0))
            alpha = ops.minimum(alpha, r)
        alpha = ops.maximum(alpha, 0.0)
        out = [ops.where(cut, t1[i] + alpha * t2[i], tau[i]) for i in range(6)]
        return out, cut
