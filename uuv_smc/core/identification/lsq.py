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
The weighted least squares of an identification and its standard errors.

Rows are weighted per DOF by the inverse residual standard deviation (two passes).
Standard errors come from the least-squares covariance, inflated per DOF by the residual
autocorrelation (the filtered residual is coloured; a Bartlett-window long-run variance,
Newey & West 1987). The current is estimated by variable projection around the linear
fit (Golub & Pereyra 1973).
"""

import math

import numpy as np

from uuv_smc.core.identification.result import PARAMETER_NAMES
from uuv_smc.core.identification.result import Z95

__all__ = []


def _long_run_factor(r, lags):
    """Return the Bartlett long-run variance over variance ratio of a residual (>= 1)."""
    r = r - r.mean()
    var = float(r @ r) / len(r)
    if var <= 0.0:
        return 1.0
    f = 1.0
    for k in range(1, min(lags, len(r) - 1) + 1):
        rho = float(r[k:] @ r[:-k]) / len(r) / var
        f += 2.0 * (1.0 - k / (lags + 1.0)) * rho
    return max(1.0, f)


def _damping_rel(sol, d, u):
    """Relative 95 % half-width of ``d_l u + d_q u^2`` at the speed ``u``."""
    a, b = f'linear_damping.{d}', f'quadratic_damping.{d}'
    val = sol['theta'][a] * u + sol['theta'][b] * u * u
    ia, ib = sol['index'].get(a), sol['index'].get(b)
    g = np.zeros(len(sol['cov']))
    if ia is not None:
        g[ia] = u
    if ib is not None:
        g[ib] = u * u
    var = float(g @ sol['cov'] @ g) if len(g) else 0.0
    return Z95 * math.sqrt(max(var, 0.0)) / val if val > 0.0 else math.inf


class _Fit:
    """Weighted, bounded linear least squares with the current by variable projection."""

    def __init__(self, model, q, nu, nu_dot, tau, pvals, prior, lags, noise=None,
                 blocks=None, progress=None):
        self.model = model
        self.progress, self.evaluations = progress, 0
        self.lags = lags
        #: current block of each row (the current is constant within a block)
        self.blocks = np.zeros(len(nu), dtype=int) if blocks is None else blocks
        self.n_blocks = int(self.blocks.max()) + 1
        #: (velocity noise std (6,), smoothing gain, derivative gain) for the bias
        #: compensation, or None
        self.noise = noise
        self.q, self.nu, self.nu_dot, self.tau = q, nu, nu_dot, tau
        self.pvals = pvals
        self.lower = np.full(22, -np.inf)
        self.lower[:6] = -np.diag(prior.M_RB) * 0.95   # effective inertia > 0
        self.lower[6:18] = 0.0                          # damping magnitudes >= 0

    def _system(self, vc, frozen):
        vc = np.asarray(vc, dtype=float).reshape(-1, 2)
        rows = vc[self.blocks] if len(vc) > 1 else vc[0]
        y, Phi = self.model.regressor(self.q, self.nu, self.nu_dot, rows)
        y = self.tau + y
        free = [j for j, n in enumerate(PARAMETER_NAMES) if n not in frozen]
        for j, n in enumerate(PARAMETER_NAMES):
            if n in frozen:
                y = y - Phi[:, :, j] * frozen[n]
        return y, Phi[:, :, free], free

    def _compensated(self, A, b, w, free, col):
        """
        Return ``(L, c)`` whose least squares is the bias-compensated one.

        The smoothed velocity and its derivative carry noise, which biases ordinary least
        squares towards zero (errors in variables). Bias-compensated least squares
        (Soderstrom 2018, ch. 6) solves ``(A'A - N Sigma) theta = A'b`` with ``Sigma``
        the noise covariance of the regressors: per DOF, of the acceleration column
        (white velocity noise through the derivative filter) and of the linear and
        quadratic damping columns (through the smoothing filter, to first order in the
        noise). ``L' L = A'A - N Sigma`` (Cholesky) and ``c = L^-T A'b`` give the same
        minimiser under the bounds; without noise data, or when the compensated matrix is
        not positive definite, ``(A, b)`` is returned unchanged.
        """
        if self.noise is None:
            return A, b
        sigma, g_s, g_d = self.noise
        pos = {j: k for k, j in enumerate(free)}
        S = np.zeros((len(free), len(free)))
        n = len(self.nu)
        for i in range(6):
            u = np.abs(self.nu[:, i])
            var_d = n * (w[i] * sigma[i] * g_d) ** 2
            var_v = (w[i] * sigma[i] * g_s) ** 2
            cols = [pos.get(i), pos.get(6 + i), pos.get(12 + i)]
            block = np.array([[var_d, 0.0, 0.0],
                              [0.0, n * var_v, var_v * float(np.sum(2.0 * u))],
                              [0.0, var_v * float(np.sum(2.0 * u)),
                               var_v * float(np.sum(4.0 * u * u))]])
            for a, ca in enumerate(cols):
                for c, cc in enumerate(cols):
                    if ca is not None and cc is not None:
                        S[ca, cc] += block[a, c]
        S = S / np.outer(col, col)
        N = A.T @ A - S
        try:
            L = np.linalg.cholesky(N).T
        except np.linalg.LinAlgError:
            return A, b
        return L, np.linalg.solve(L.T, A.T @ b)

    def _weighted(self, y, Phi, w):
        n = len(y)
        A = (Phi * w[None, :, None]).reshape(n * 6, -1)
        b = (y * w[None, :]).reshape(n * 6)
        return A, b

    def _inner(self, vc, frozen, w):
        y, Phi, free = self._system(vc, frozen)
        A, b = self._weighted(y, Phi, w)
        theta, *_ = np.linalg.lstsq(A, b, rcond=None)
        return A, b, theta, y, Phi, free

    def solve(self, frozen, vc_fixed):
        from scipy.optimize import least_squares, lsq_linear
        w = np.ones(6)
        vc = (np.zeros(2 * self.n_blocks) if vc_fixed is None
              else np.asarray(vc_fixed, dtype=float))
        for _ in range(2):
            if vc_fixed is None:
                def resid(v, w=w):
                    self.evaluations += 1
                    if self.progress is not None:
                        self.progress(self.evaluations, len(v))
                    A, b, theta, *_ = self._inner(v, frozen, w)
                    return b - A @ theta
                vc = least_squares(resid, vc, x_scale=0.1, diff_step=1e-3).x
            y, Phi, free = self._system(vc, frozen)
            r = y - Phi @ np.linalg.lstsq(
                *self._weighted(y, Phi, w), rcond=None)[0]
            w = 1.0 / (np.std(r, axis=0) + 1e-9)
        y, Phi, free = self._system(vc, frozen)
        A, b = self._weighted(y, Phi, w)
        col = np.linalg.norm(A, axis=0)
        col[col == 0.0] = 1.0
        lo = self.lower[free] * col
        As, bs = self._compensated(A / col, b, w, free, col)
        res = lsq_linear(As, bs, bounds=(lo, np.full(len(free), np.inf)),
                         method='bvls', lsmr_tol='auto')
        theta = res.x / col
        r = y - Phi @ theta
        infl = np.array([_long_run_factor(r[:, i], self.lags) for i in range(6)])
        sigma = np.std(r, axis=0) + 1e-12
        wc = 1.0 / (sigma * np.sqrt(infl))
        Ac = (Phi * wc[None, :, None]).reshape(len(y) * 6, -1)
        active = np.abs(res.x - lo) < 1e-12 * np.maximum(1.0, np.abs(lo))
        J = Ac
        if vc_fixed is None:
            # Jacobian of the model output w.r.t. the current, by finite differences
            cols = []
            for k in range(len(vc)):
                dv = np.zeros(len(vc))
                dv[k] = 1e-3
                y2, Phi2, _ = self._system(vc + dv, frozen)
                cols.append((((y2 - Phi2 @ theta) - r) / 1e-3 * wc).reshape(-1))
            J = np.column_stack([Ac] + cols)
        JtJ = J.T @ J
        keep = np.concatenate([~active, np.ones(J.shape[1] - len(free), dtype=bool)])
        cov_full = np.full(JtJ.shape, 0.0)
        idx = np.flatnonzero(keep)
        cov_full[np.ix_(idx, idx)] = np.linalg.pinv(JtJ[np.ix_(idx, idx)])
        # a parameter at its bound has a one-sided interval: use its unconstrained se
        for j in np.flatnonzero(~keep):
            cov_full[j, j] = 1.0 / max(JtJ[j, j], 1e-300)
        names = [PARAMETER_NAMES[j] for j in free]
        theta_d = dict(self.pvals)
        theta_d.update(frozen)
        theta_d.update({n: float(v) for n, v in zip(names, theta)})
        se = {n: math.nan for n in PARAMETER_NAMES}
        se.update({n: math.sqrt(max(cov_full[j, j], 0.0)) for j, n in enumerate(names)})
        vc_se = (np.sqrt(np.maximum(np.diag(cov_full)[len(free):], 0.0))
                 if vc_fixed is None else np.full(len(vc), math.nan))
        return {'theta': theta_d, 'se': se, 'cov': cov_full[:len(free), :len(free)],
                'index': {n: j for j, n in enumerate(names)}, 'vc': vc, 'vc_se': vc_se,
                'residual_rms': np.sqrt(np.mean(r ** 2, axis=0))}
