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
Trajectory-tracking controllers: sliding mode (default) and two baselines.

All controllers compute a body-frame wrench ``tau = [X, Y, Z, K, M, N]`` from the
measured state ``(p, q, nu)`` and a :class:`~uuv_smc.core.geometry.state.DesiredState`
(docs/theory.md). The model-based ones use the nominal model
``M_hat, C_hat, D_hat, g_hat`` of a :class:`~uuv_smc.core.model.vehicle.VehicleParams`,
evaluated by :class:`~uuv_smc.core.model.dynamics.VehicleModel` (the plant's model):

- ``'smc'``: inverse dynamics ``tau = M_hat a + C_hat(nu) nu + D_hat(nu) nu +
  g_hat(q)`` (theory eq. 3.4) with the sliding-mode outer loop
  ``a = nu_d_dot + 2 Lambda e_dot + Lambda^2 e + K s + delta_a`` on the integral
  sliding surface ``s = nu_tilde + 2 Lambda e + Lambda^2 z``, ``z_dot = e``
  (eqs. 3.1-3.3); robust term ``delta_a``: unit vector with boundary layer,
  per-axis saturation or super-twisting, optionally with an adaptive gain.
- ``'inverse_dynamics'``: the same law and gains with ``delta_a = 0``.
- ``'pid'``: body-frame PID on ``e`` and ``nu_tilde`` with anti-windup and an
  optional restoring-force feed-forward ``g_hat(q)``.

Gains are described by :data:`GAIN_SCHEMAS` (one :class:`GainSpec` per gain, in
:mod:`uuv_smc.core.control.gains`); the ROS node declares one parameter per spec. The defaults
are the gains tuned for the BlueROV2 Heavy (docs/theory.md, sec. 8); the SMC gains are
per unit acceleration, the PID gains are SI and vehicle-sized.
:meth:`Controller.set_gains` validates every value before applying any.
"""

from dataclasses import dataclass
import math

import numpy as np

from uuv_smc.core.control.approach import bound_reference_velocity
from uuv_smc.core.control.approach import SpeedGovernor
from uuv_smc.core.control.approach import unbounded_part
from uuv_smc.core.control.approach import velocity_bound
from uuv_smc.core.control.gains import CONTROLLER_TYPES
from uuv_smc.core.control.gains import default_gains
from uuv_smc.core.control.gains import GAIN_SCHEMAS
from uuv_smc.core.control.gains import GainSpec
from uuv_smc.core.control.gains import schema as _schema
from uuv_smc.core.control.gains import validate_gains
from uuv_smc.core.control.tracking import tracking_errors
from uuv_smc.core.errors import ControllerConfigError
from uuv_smc.core.model.dynamics import VehicleModel

__all__ = [
    'GainSpec', 'GAIN_SCHEMAS', 'CONTROLLER_TYPES', 'ControlOutput', 'Controller',
    'SlidingModeController', 'PidController', 'default_gains',
    'validate_gains', 'make_controller',
]


@dataclass
class ControlOutput:
    """
    Result of one control update (all arrays (6,), body frame).

    Attributes
    ----------
    tau : ndarray
        Commanded wrench after saturation (N, N m); always finite.
    s : ndarray
        Sliding variable (m/s, rad/s); the PID has none and reports
        ``s = nu_tilde``.
    e : ndarray
        Pose error ``[e_p; e_theta]`` (m, rad).
    nu_tilde : ndarray
        Velocity error (m/s, rad/s).
    tau_eq : ndarray
        Equivalent (model-based) part of the wrench before saturation.
    tau_robust : ndarray
        Robust part ``M_hat delta_a`` before saturation (zero for the baselines).
    saturated : bool
        True if any component was clipped to the wrench limits (or the raw
        wrench was not finite and zero was sent instead).

    """

    tau: np.ndarray
    s: np.ndarray
    e: np.ndarray
    nu_tilde: np.ndarray
    tau_eq: np.ndarray
    tau_robust: np.ndarray
    saturated: bool


def _f64(values):
    return np.asarray(values, dtype=float).copy()


class Controller:
    """
    Base class of the controllers; see :func:`make_controller`.

    Attributes
    ----------
    controller_type : str
        ``'smc'``, ``'inverse_dynamics'`` or ``'pid'``.
    wrench_limits : ndarray, shape (6,)
        Per-axis bound of ``|tau_i|`` (inf if none).

    """

    controller_type = None

    def __init__(self, nominal, gains=None, wrench_limits=None, allocator=None):
        self._gains = validate_gains(self.controller_type, gains)
        self.set_nominal(nominal)
        self.wrench_limits = _check_limits(wrench_limits)
        self.allocator = allocator
        self._apply_gains(self._gains)
        self._refresh_bound()
        self.reset()

    @property
    def gains(self):
        """Return a copy of the current gain values (float6 as lists)."""
        return {k: (list(v) if isinstance(v, list) else v) for k, v in self._gains.items()}

    def set_gains(self, gains):
        """
        Validate ``gains`` (a partial dict) and apply them all, or none.

        Raises
        ------
        ControllerConfigError
            Naming the offending gain; the controller is then unchanged.

        """
        new = validate_gains(self.controller_type, gains, base=self._gains)
        self._apply_gains(new)
        self._gains = new
        self._refresh_bound()

    def set_nominal(self, params):
        """Swap the nominal vehicle model (atomic: built first, then assigned)."""
        if params is None or not hasattr(params, 'M'):
            raise ControllerConfigError('nominal: expected a VehicleParams')
        model = VehicleModel(params)
        if not np.all(np.isfinite(model.M_inv)):
            raise ControllerConfigError('nominal: inertia matrix M is not invertible')
        self._M_inv_abs = np.abs(model.M_inv)
        self.nominal = model
        if hasattr(self, 'wrench_limits'):
            self._refresh_bound()

    def set_wrench_limits(self, wrench_limits, allocator=None):
        """
        Set the per-axis wrench bound (``None`` for none) and the thrusters behind it.

        With an ``allocator`` (:class:`~uuv_smc.core.model.thrusters.ThrusterAllocator` of the
        nominal thrusters) the output is also cut to what the thrusters deliver together,
        roll and pitch first (:meth:`ThrusterAllocator.feasible_wrench`).
        """
        self.wrench_limits = _check_limits(wrench_limits)
        self.allocator = allocator
        self._refresh_bound()

    def _refresh_bound(self):
        # the bounded approach's v_max (approach.py): nominal model, limits and gains
        g = self._gains
        self.velocity_bound = velocity_bound(self.nominal, self.wrench_limits,
                                             g['approach_fraction'], g['velocity_limit'])

    def reset(self):
        """Clear every internal state (integrators, adaptation, filters)."""
        self.governor = SpeedGovernor()
        self.reset_integral()

    def reset_integral(self):
        """Clear the integral states (call when a new trajectory starts)."""

    def _saturate(self, tau_raw):
        if not math.isfinite(float(tau_raw @ tau_raw)):
            return np.zeros(6), True
        lim = self.wrench_limits
        tau = np.minimum(np.maximum(tau_raw, -lim), lim)
        clipped = bool((tau != tau_raw).any())
        if self.allocator is not None:
            tau, cut = self.allocator.feasible_wrench(tau)
            return tau, clipped or cut
        return tau, clipped

    def _apply_gains(self, gains):
        raise NotImplementedError


def _check_limits(wrench_limits):
    if wrench_limits is None:
        return np.full(6, np.inf)
    arr = np.asarray(wrench_limits, dtype=float)
    if arr.shape != (6,) or np.any(np.isnan(arr)) or np.any(arr <= 0.0):
        raise ControllerConfigError(
            f'wrench_limits: expected 6 positive values (N, N m), got {wrench_limits!r}')
    return arr.copy()


def _block_unit(sigma, rho):
    """Return ``rho * sigma / max(||sigma_blk||, 1)`` per 3-block (theory eq. 4.2)."""
    out = np.empty(6)
    for i in (0, 3):
        blk = sigma[i:i + 3]
        n = math.sqrt(blk[0] * blk[0] + blk[1] * blk[1] + blk[2] * blk[2])
        out[i:i + 3] = blk / (n if n > 1.0 else 1.0)
    return rho * out


class _StartEstimate:
    """
    Least-squares estimate of a constant unmodelled wrench after a reset (theory eq. 6.4).

    The momentum residual ``r(t) = M_hat (nu(t) - nu(0)) - int (tau - C_hat nu - D_hat nu
    - g_hat) dt`` grows as ``d t + c``; ``d_hat`` is the least-squares slope over the
    window. The intercept ``c`` takes up the wrench the lagging thrusters have not yet
    delivered (about ``-tau T_lag`` after a step of the command), which would otherwise
    bias the estimate after a start with a large error.
    """

    def __init__(self, window):
        self.window = float(window)
        self.t = 0.0
        self.nu0 = None
        self.impulse = np.zeros(6)
        self._n = 0
        self._st = 0.0
        self._sr = np.zeros(6)
        self._tr = np.zeros(6)
        self._tt = 0.0

    def observe(self, M, nu):
        """Add the residual at the current sample; return ``d_hat`` once the window is full."""
        if self.nu0 is None:
            self.nu0 = np.array(nu, dtype=float)
        r = M @ (nu - self.nu0) - self.impulse
        self._n += 1
        self._st += self.t
        self._sr += r
        self._tr += self.t * r
        self._tt += self.t * self.t
        if self.t >= self.window - 1e-9 and self._n >= 3:
            var = self._tt - self._st * self._st / self._n
            d = (self._tr - self._st * self._sr / self._n) / var
            return d if np.all(np.isfinite(d)) else np.zeros(6)
        return None

    def integrate(self, tau_net, dt):
        """Accumulate ``(tau - n_hat(nu, q)) dt`` held over the next period ``dt``."""
        self.impulse += tau_net * dt
        self.t += dt


class SlidingModeController(Controller):
    """
    Sliding mode controller on the nominal inverse dynamics (theory sections 3-6).

    ``controller_type = 'inverse_dynamics'`` gives the same law with
    ``delta_a = 0`` (same Lambda, K, surface and integral).
    """

    controller_type = 'smc'

    def __init__(self, nominal, gains=None, wrench_limits=None, robust=True, allocator=None):
        self._robust = bool(robust)
        if not robust:
            self.controller_type = 'inverse_dynamics'
        super().__init__(nominal, gains, wrench_limits, allocator)

    def _apply_gains(self, g):
        lam = _f64(g['lambda'])
        self._integral = g['surface'] == 'integral'
        self._lam = lam
        self._lam2 = lam * lam
        self._k = _f64(g['k'])
        self._rho0 = _f64(g['rho'])
        self._eps = _f64(g['boundary_layer'])
        self._inv_eps = 1.0 / self._eps
        self._z_lim = _f64(g['integral_limit'])
        self._term = g['robust_term']
        self._adaptive = bool(g['adaptive'])
        self._gamma = float(g['adapt_rate'])
        self._leak = float(g['adapt_leakage'])
        self._kappa_max = float(g['adapt_max'])
        self._k1 = _f64(g['sta_k1'])
        self._k2 = _f64(g['sta_k2'])
        self._v_lim = _f64(g['sta_v_limit'])
        self._bounds = g['rho_mode'] == 'bounds'
        self._beta = (float(g['mass_uncertainty']), float(g['damping_uncertainty']),
                      float(g['restoring_uncertainty']))
        self._dist = _f64(g['disturbance_bound'])
        self._start_window = float(g['start_estimate'])
        if hasattr(self, '_z'):
            np.clip(self._z, -self._z_lim, self._z_lim, out=self._z)
            np.clip(self._v, -self._v_lim, self._v_lim, out=self._v)
            np.clip(self._kappa, 1.0, self._kappa_max, out=self._kappa)
            self._kappa6 = np.repeat(self._kappa, 3)

    def reset(self):
        """Clear the integral, the super-twisting state, the adaptive gain, the governor."""
        self.governor = SpeedGovernor()
        self._kappa = np.ones(2)
        self._kappa6 = np.ones(6)
        self.reset_integral()

    def reset_integral(self):
        """Clear ``z`` and ``v``; restart the start-up offset estimate (if enabled)."""
        self._z = np.zeros(6)
        self._v = np.zeros(6)
        self._est = _StartEstimate(self._start_window) if (
            self._start_window > 0.0 and self._robust
            and self._term == 'super_twisting') else None

    @property
    def integral_state(self):
        """Return a copy of ``z``, the integral of the pose error (m s, rad s)."""
        return self._z.copy()

    @property
    def rho(self):
        """Return the current robust gain per DOF (adaptive gain applied)."""
        return self._rho0 * self._kappa6

    def update(self, t, p, q, nu, desired, dt):
        """
        Compute the wrench for the measured state and the desired state.

        Parameters
        ----------
        t : float
            Time (s); unused by the law, kept for the common interface.
        p, q, nu : array_like
            Measured position (3,) world NED, attitude (4,) ``[w, x, y, z]``,
            body velocity (6,).
        desired : DesiredState
            Desired motion at ``t``.
        dt : float
            Control period (s) used to integrate the internal states after the
            output is computed (no integration if not positive and finite).

        Returns
        -------
        ControlOutput

        """
        nu = np.asarray(nu, dtype=float)
        e, e_dot, nu_tilde, _, nu_d_dot = tracking_errors(p, q, nu, desired)
        lam = self._lam
        # s = nu_r - nu with the reference velocity nu_r (eqs. 3.1-3.3, 7.1)
        if self._integral:
            s = nu_tilde + 2.0 * lam * e + self._lam2 * self._z
            nu_r_dot = nu_d_dot + 2.0 * lam * e_dot + self._lam2 * e
        else:
            s = nu_tilde + lam * e
            nu_r_dot = nu_d_dot + lam * e_dot
        limited = 0
        if self.velocity_bound is not None:
            nu_r, nu_r_dot, limited = bound_reference_velocity(
                s + nu, nu_r_dot, self.governor.scaled(self.velocity_bound))
            if limited:
                s = nu_r - nu
        a_eq = nu_r_dot + self._k * s
        model = self.nominal
        cor = model.coriolis_forces(nu)
        dmp = model.damping_forces(nu)
        res = model.g(q)
        m_a = model.M @ a_eq
        tau_eq = m_a + cor + dmp + res
        est = self._est
        if est is not None:
            d_hat = est.observe(model.M, nu)
            if d_hat is not None:
                # hand the force estimate to the super-twisting integral (theory eq. 6.4)
                v = np.clip(-(model.M_inv @ d_hat), -self._v_lim, self._v_lim)
                self._v[:3] = v[:3]
                self._est = est = None
        sigma = s * self._inv_eps
        if self._robust:
            rho = self._rho0 * self._kappa6 if self._adaptive else self._rho0
            if self._bounds:
                rho = rho + self._rho_bound(m_a, cor, dmp, res)
            term = self._term
            if term == 'unit_vector':
                delta_a = _block_unit(sigma, rho)
            elif term == 'saturation':
                delta_a = rho * np.minimum(np.maximum(sigma, -1.0), 1.0)
            else:
                # delta_a = kappa k1 |s|^(1/2) sat(s/eps) + v + rho sat(s/eps)  (eq. 6.3)
                sat = np.minimum(np.maximum(sigma, -1.0), 1.0)
                k1 = self._k1 * self._kappa6 if self._adaptive else self._k1
                delta_a = (k1 * np.sqrt(np.abs(s)) + rho) * sat + self._v
            tau_robust = model.M @ delta_a
        else:
            tau_robust = np.zeros(6)
        tau, saturated = self._saturate(tau_eq + tau_robust)
        if est is not None and saturated:
            self._est = None        # the applied wrench is unknown: no estimate
        elif est is not None and 0.0 < dt < math.inf:
            est.integrate(tau - (cor + dmp + res), dt)
        if self.velocity_bound is not None and 0.0 < dt < math.inf:
            self.governor.update(self.velocity_bound, nu, limited, saturated, dt)
        if 0.0 < dt < math.inf and not saturated:
            self._integrate(e, s, sigma, dt, limited)
        elif 0.0 < dt < math.inf and self._adaptive and not limited:
            self._adapt(sigma, dt)
        return ControlOutput(tau, s, e, nu_tilde, tau_eq, tau_robust, saturated)

    def _integrate(self, e, s, sigma, dt, limited=0):
        # conditional integration (theory sec. 7): z holds on a bounded block (it would
        # wind up on an error of metres); v and kappa follow the bounded s
        if self._integral:
            e = unbounded_part(e, limited)
            z = np.minimum(np.maximum(self._z + e * dt, -self._z_lim), self._z_lim)
            if math.isfinite(float(z @ z)):
                self._z = z
        if self._robust and self._term == 'super_twisting':
            sat = np.minimum(np.maximum(sigma, -1.0), 1.0)
            v = np.minimum(np.maximum(self._v + self._k2 * sat * dt, -self._v_lim), self._v_lim)
            if math.isfinite(float(v @ v)):
                self._v = v
        if self._robust and self._adaptive:
            self._adapt(sigma, dt)

    def _adapt(self, sigma, dt):
        # kappa_dot = gamma (||sigma_blk|| - 1)_+ - leakage (kappa - 1)   (theory eq. 6.1)
        for j, i in enumerate((0, 3)):
            blk = sigma[i:i + 3]
            n = math.sqrt(float(blk @ blk))
            kdot = self._gamma * max(n - 1.0, 0.0) - self._leak * (self._kappa[j] - 1.0)
            k = self._kappa[j] + kdot * dt
            if math.isfinite(k):
                self._kappa[j] = min(max(k, 1.0), self._kappa_max)
        self._kappa6 = np.repeat(self._kappa, 3)

    def _rho_bound(self, m_a, cor, dmp, res):
        """Return the per-block bound of ``||eta_unc||`` (theory eq. 5.3), per DOF."""
        b_m, b_d, b_g = self._beta
        w = b_m * (np.abs(m_a) + np.abs(cor)) + b_d * np.abs(dmp) + \
            b_g * np.abs(res) + self._dist
        b = self._M_inv_abs @ w
        out = np.empty(6)
        for i in (0, 3):
            blk = b[i:i + 3]
            out[i:i + 3] = math.sqrt(float(blk @ blk)) / (1.0 - b_m)
        return out


class PidController(Controller):
    """
    Body-frame PID baseline: ``tau = Kp e + Ki z + Kd nu_tilde (+ g_hat(q))``.

    ``z`` integrates ``e`` (frozen while the wrench saturates, ``|Ki z|`` bounded
    by ``integral_limit``); gains in SI units (N/m, N m/rad, ...).
    """

    controller_type = 'pid'

    def _refresh_bound(self):
        super()._refresh_bound()
        b = self.velocity_bound
        # a DOF without damping gain (kd = 0) has no reference velocity: not bounded
        self._bound = None if b is None else np.where(self._kd > 0.0, b, math.inf)

    def _apply_gains(self, g):
        self._kp = _f64(g['kp'])
        self._ki = _f64(g['ki'])
        self._kd = _f64(g['kd'])
        lim = _f64(g['integral_limit'])
        with np.errstate(divide='ignore', invalid='ignore'):
            self._z_lim = np.where(self._ki > 0.0, lim / self._ki, 0.0)
        self._ff = bool(g['restoring_feedforward'])
        with np.errstate(divide='ignore'):
            self._inv_kd = np.where(self._kd > 0.0, 1.0 / self._kd, 0.0)
        self._zero6 = np.zeros(6)
        if hasattr(self, '_z'):
            np.clip(self._z, -self._z_lim, self._z_lim, out=self._z)

    def reset_integral(self):
        """Clear the integral of the pose error."""
        self._z = np.zeros(6)

    def update(self, t, p, q, nu, desired, dt):
        """Compute the PID wrench (same interface as :meth:`SlidingModeController.update`)."""
        e, _, nu_tilde, _, _ = tracking_errors(p, q, nu, desired)
        tau_eq = self._kp * e + self._ki * self._z + self._kd * nu_tilde
        limited = 0
        if self._bound is not None:
            # tau = Kd (nu_r - nu), nu_r = nu + tau_eq / Kd, bounded (theory eq. 7.3)
            nu = np.asarray(nu, dtype=float)
            nu_r, _, limited = bound_reference_velocity(
                nu + tau_eq * self._inv_kd, self._zero6, self.governor.scaled(self._bound))
            if limited:
                tau_eq = self._kd * (nu_r - nu)
        if self._ff:
            tau_eq = tau_eq + self.nominal.g(q)
        tau, saturated = self._saturate(tau_eq)
        if self._bound is not None and 0.0 < dt < math.inf:
            self.governor.update(self._bound, nu, limited, saturated, dt)
        if 0.0 < dt < math.inf and not saturated:
            e_int = unbounded_part(e, limited)
            z = np.minimum(np.maximum(self._z + e_int * dt, -self._z_lim), self._z_lim)
            if math.isfinite(float(z @ z)):
                self._z = z
        return ControlOutput(tau, nu_tilde.copy(), e, nu_tilde, tau_eq, np.zeros(6), saturated)


def make_controller(controller_type, nominal, gains=None, wrench_limits=None, allocator=None):
    """
    Build a controller.

    Parameters
    ----------
    controller_type : str
        ``'smc'`` (default law), ``'inverse_dynamics'`` (same gains, no robust
        term) or ``'pid'``.
    nominal : uuv_smc.core.model.vehicle.VehicleParams
        Nominal model (``pid`` uses only its restoring forces).
    gains : dict, optional
        Gains of :data:`GAIN_SCHEMAS` (``'smc'`` schema for ``inverse_dynamics``);
        missing names take the defaults.
    wrench_limits : array_like, shape (6,), optional
        Per-axis bound of ``|tau|`` (N, N m), e.g. ``ThrusterAllocator.wrench_limits``.
    allocator : uuv_smc.core.model.thrusters.ThrusterAllocator, optional
        The nominal thrusters: the output is cut to what they deliver together, roll and
        pitch first (:meth:`Controller.set_wrench_limits`).

    Returns
    -------
    Controller

    Raises
    ------
    ControllerConfigError
        Unknown type, invalid gain or invalid limits.

    """
    _schema(controller_type)
    if controller_type == 'pid':
        return PidController(nominal, gains, wrench_limits, allocator)
    return SlidingModeController(nominal, gains, wrench_limits,
                                 robust=(controller_type == 'smc'), allocator=allocator)
