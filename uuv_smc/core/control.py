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
measured state ``(p, q, nu)`` and a :class:`~uuv_smc.core.state.DesiredState`
(docs/theory.md). The model-based ones use the nominal model
``M_hat, C_hat, D_hat, g_hat`` of a :class:`~uuv_smc.core.vehicle.VehicleParams`,
evaluated by :class:`~uuv_smc.core.dynamics.VehicleModel` (the plant's model):

- ``'smc'``: inverse dynamics ``tau = M_hat a + C_hat(nu) nu + D_hat(nu) nu +
  g_hat(q)`` (theory eq. 3.4) with the sliding-mode outer loop
  ``a = nu_d_dot + 2 Lambda e_dot + Lambda^2 e + K s + delta_a`` on the integral
  sliding surface ``s = nu_tilde + 2 Lambda e + Lambda^2 z``, ``z_dot = e``
  (eqs. 3.1-3.3); robust term ``delta_a``: unit vector with boundary layer,
  per-axis saturation or super-twisting, optionally with an adaptive gain.
- ``'inverse_dynamics'``: the same law and gains with ``delta_a = 0``.
- ``'pid'``: body-frame PID on ``e`` and ``nu_tilde`` with anti-windup and an
  optional restoring-force feed-forward ``g_hat(q)``.

Gains are described by :data:`GAIN_SCHEMAS` (one :class:`GainSpec` per gain); the
ROS node declares one parameter per spec. The defaults are the gains tuned for the
BlueROV2 Heavy (docs/theory.md, sec. 8); the SMC gains are per unit acceleration, the
PID gains are SI and vehicle-sized. :meth:`Controller.set_gains` validates
every value before applying any.
"""

from dataclasses import dataclass
import math

import numpy as np

from uuv_smc.core.dynamics import VehicleModel
from uuv_smc.core.errors import ControllerConfigError
from uuv_smc.core.tracking import tracking_errors

__all__ = [
    'GainSpec', 'GAIN_SCHEMAS', 'CONTROLLER_TYPES', 'ControlOutput', 'Controller',
    'SlidingModeController', 'PidController', 'default_gains',
    'validate_gains', 'make_controller',
]

CONTROLLER_TYPES = ('smc', 'inverse_dynamics', 'pid')
_KINDS = ('float', 'float6', 'bool', 'str')


@dataclass(frozen=True)
class GainSpec:
    """
    Description of one controller gain (one ROS parameter ``<type>.<name>``).

    Attributes
    ----------
    name : str
        Gain name (key of :attr:`Controller.gains`).
    default : float, tuple of 6 floats, bool or str
        Default value.
    kind : str
        One of ``'float'``, ``'float6'`` (six values, one per DOF
        ``[X, Y, Z, K, M, N]``), ``'bool'``, ``'str'``.
    min, max : float or None
        Inclusive bounds of every element (numeric kinds only).
    description : str
        Meaning and unit, shown in the parameter descriptor.
    choices : tuple of str or None
        Allowed values of a ``'str'`` gain.

    """

    name: str
    default: object
    kind: str
    min: object = None  # noqa: A003
    max: object = None  # noqa: A003
    description: str = ''
    choices: tuple = None


def _f6(*values):
    return tuple(float(v) for v in values)


_SMC_SPECS = (
    GainSpec('surface', 'integral', 'str', None, None,
             "sliding surface: 'integral' s = nu_tilde + 2 Lambda e + Lambda^2 z, "
             "'plain' s = nu_tilde + Lambda e", ('integral', 'plain')),
    GainSpec('robust_term', 'super_twisting', 'str', None, None,
             "robust term delta_a: 'unit_vector' (rho s/||s|| per 3-block with boundary "
             "layer), 'saturation' (rho_i sat(s_i/eps_i)), 'super_twisting'",
             ('unit_vector', 'saturation', 'super_twisting')),
    GainSpec('lambda', _f6(1.0, 1.0, 1.0, 3.58, 3.58, 2.69), 'float6', 1e-3, 100.0,
             'surface bandwidth Lambda per DOF (1/s)'),
    GainSpec('k', _f6(2.0, 2.0, 2.0, 5.47, 5.47, 4.1), 'float6', 0.0, 200.0,
             'reaching gain K on s per DOF (1/s)'),
    GainSpec('rho', _f6(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 'float6', 0.0, 1000.0,
             'robust gain rho (m/s^2 translation, rad/s^2 rotation); with rho_mode '
             "'bounds' the margin added to the computed bound; with super_twisting an "
             'added term rho sat(s/eps)'),
    GainSpec('boundary_layer', _f6(0.195, 0.195, 0.195, 0.2, 0.2, 0.2), 'float6', 1e-6, 100.0,
             'boundary layer width epsilon of s per DOF (m/s, rad/s); zero is refused'),
    GainSpec('integral_limit', _f6(2.0, 2.0, 2.0, 0.5, 0.5, 0.5), 'float6', 0.0, 1e6,
             'bound on |z_i|, the integral of the pose error (m s, rad s)'),
    GainSpec('adaptive', False, 'bool', None, None,
             'adapt the robust gain: rho = kappa rho_0 with '
             'kappa_dot = gamma (||s/eps|| - 1)_+ - sigma (kappa - 1) per 3-block '
             '(super_twisting: kappa scales k1 and rho)'),
    GainSpec('adapt_rate', 1.0, 'float', 0.0, 1000.0, 'adaptation rate gamma (1/s)'),
    GainSpec('adapt_leakage', 0.1, 'float', 0.0, 1000.0, 'adaptation leakage sigma (1/s)'),
    GainSpec('adapt_max', 5.0, 'float', 1.0, 1000.0, 'upper bound of kappa (-)'),
    GainSpec('sta_k1', _f6(1.09, 1.09, 1.09, 1.95, 1.95, 1.95), 'float6', 0.0, 1000.0,
             'super-twisting k1 of k1 |s|^(1/2) sat(s/eps) ((m/s^2)/(m/s)^(1/2), '
             '(rad/s^2)/(rad/s)^(1/2))'),
    GainSpec('sta_k2', _f6(4.9, 4.9, 4.9, 0.8, 0.8, 0.8), 'float6', 0.0, 1000.0,
             'super-twisting k2 of v_dot = k2 sat(s/eps) (m/s^3, rad/s^3)'),
    GainSpec('sta_v_limit', _f6(2.0, 2.0, 2.0, 5.0, 5.0, 5.0), 'float6', 0.0, 1e6,
             'bound on |v_i|, the super-twisting integral state (m/s^2, rad/s^2)'),
    GainSpec('rho_mode', 'direct', 'str', None, None,
             "'direct': rho as given; 'bounds': rho from the relative uncertainty "
             'bounds and the disturbance bound (theory section 5) plus rho as margin',
             ('direct', 'bounds')),
    GainSpec('mass_uncertainty', 0.3, 'float', 0.0, 0.95,
             'relative bound on the inertia (and Coriolis) error |M - M_hat|/|M_hat| (-)'),
    GainSpec('damping_uncertainty', 0.5, 'float', 0.0, 10.0,
             'relative bound on the damping error (-)'),
    GainSpec('restoring_uncertainty', 0.5, 'float', 0.0, 10.0,
             'relative bound on the restoring force error (-)'),
    GainSpec('disturbance_bound', _f6(5.0, 5.0, 5.0, 1.0, 1.0, 1.0), 'float6', 0.0, 1e7,
             'bound on the external disturbance wrench per DOF (N, N m)'),
    GainSpec('start_estimate', 0.0, 'float', 0.0, 10.0,
             'start-up offset estimate window T_w (s): over the first T_w after an integral '
             'reset the constant unmodelled force (e.g. a weight or buoyancy error) is '
             'estimated from the momentum balance and handed to the super-twisting integral '
             '(theory eq. 6.4; not while the wrench saturates); 0 = off'),
)

_PID_SPECS = (
    GainSpec('kp', _f6(168.0, 168.0, 168.0, 49.0, 49.0, 36.8), 'float6', 0.0, 1e7,
             'proportional gain on e (N/m translation, N m/rad rotation)'),
    GainSpec('ki', _f6(343.0, 343.0, 343.0, 43.9, 43.9, 32.9), 'float6', 0.0, 1e7,
             'integral gain on the integral of e (N/(m s), N m/(rad s))'),
    GainSpec('kd', _f6(70.0, 70.0, 70.0, 21.0, 21.0, 17.5), 'float6', 0.0, 1e7,
             'derivative gain on nu_tilde (N s/m, N m s/rad)'),
    GainSpec('integral_limit', _f6(30.0, 30.0, 30.0, 5.0, 5.0, 5.0), 'float6', 0.0, 1e9,
             'bound on the integral wrench |ki_i z_i| (N, N m)'),
    GainSpec('restoring_feedforward', True, 'bool', None, None,
             'add the nominal restoring force g_hat(q) to the wrench'),
)

#: Gain schemas by controller type (``'inverse_dynamics'`` uses ``'smc'``).
GAIN_SCHEMAS = {
    'smc': {spec.name: spec for spec in _SMC_SPECS},
    'pid': {spec.name: spec for spec in _PID_SPECS},
}


def _schema(controller_type):
    if controller_type not in CONTROLLER_TYPES:
        raise ControllerConfigError(
            f'controller_type: {controller_type!r} is not one of {CONTROLLER_TYPES}')
    return GAIN_SCHEMAS['pid' if controller_type == 'pid' else 'smc']


def default_gains(controller_type):
    """Return the default gains of ``controller_type`` as a dict (float6 as lists)."""
    return {name: (list(spec.default) if spec.kind == 'float6' else spec.default)
            for name, spec in _schema(controller_type).items()}


def _check_value(spec, value, prefix):
    label = f'{prefix}.{spec.name}'
    if spec.kind == 'bool':
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        raise ControllerConfigError(f'{label}: expected a bool, got {value!r}')
    if spec.kind == 'str':
        if not isinstance(value, str) or (spec.choices and value not in spec.choices):
            raise ControllerConfigError(
                f'{label}: {value!r} is not one of {spec.choices}')
        return value
    if isinstance(value, (bool, np.bool_, str)):
        raise ControllerConfigError(f'{label}: expected a number, got {value!r}')
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ControllerConfigError(f'{label}: not numeric: {value!r}') from None
    if spec.kind == 'float6':
        if arr.ndim == 0:
            arr = np.full(6, float(arr))
        if arr.shape != (6,):
            raise ControllerConfigError(
                f'{label}: expected 6 values [X, Y, Z, K, M, N], got shape {arr.shape}')
    elif arr.shape != ():
        raise ControllerConfigError(f'{label}: expected one number, got {value!r}')
    if not np.all(np.isfinite(arr)):
        raise ControllerConfigError(f'{label}: values must be finite, got {value!r}')
    if spec.min is not None and np.any(arr < spec.min):
        what = 'negative' if spec.min == 0.0 else f'below the minimum {spec.min:g}'
        if spec.min > 0.0 and spec.min < 1e-2:
            what = 'zero or too small (must be > 0)'
        raise ControllerConfigError(f'{label}: {what}: {value!r}')
    if spec.max is not None and np.any(arr > spec.max):
        raise ControllerConfigError(f'{label}: above the maximum {spec.max:g}: {value!r}')
    if spec.kind == 'float6':
        return [float(v) for v in arr]
    return float(arr)


def validate_gains(controller_type, gains, base=None):
    """
    Validate a (partial) gain dict and return the complete, normalised gains.

    Parameters
    ----------
    controller_type : str
        ``'smc'``, ``'inverse_dynamics'`` or ``'pid'``.
    gains : dict or None
        Gains to set; missing names keep the value of ``base``.
    base : dict, optional
        Current gains (default: the schema defaults).

    Returns
    -------
    dict
        Every gain of the schema, ``float6`` values as lists of 6 floats.

    Raises
    ------
    ControllerConfigError
        Naming the first invalid gain (unknown name, wrong type or shape, negative
        gain, zero boundary layer, value out of range).

    """
    schema = _schema(controller_type)
    prefix = 'pid' if controller_type == 'pid' else 'smc'
    out = dict(default_gains(controller_type) if base is None else base)
    if gains is None:
        gains = {}
    if not isinstance(gains, dict):
        raise ControllerConfigError(f'gains: expected a dict, got {type(gains).__name__}')
    for name, value in gains.items():
        if name not in schema:
            raise ControllerConfigError(
                f'{prefix}.{name}: unknown gain for controller_type {controller_type!r} '
                f'(known: {", ".join(sorted(schema))})')
        out[name] = _check_value(schema[name], value, prefix)
    return out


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

    def __init__(self, nominal, gains=None, wrench_limits=None):
        self._gains = validate_gains(self.controller_type, gains)
        self.set_nominal(nominal)
        self.wrench_limits = _check_limits(wrench_limits)
        self._apply_gains(self._gains)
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

    def set_nominal(self, params):
        """Swap the nominal vehicle model (atomic: built first, then assigned)."""
        if params is None or not hasattr(params, 'M'):
            raise ControllerConfigError('nominal: expected a VehicleParams')
        model = VehicleModel(params)
        if not np.all(np.isfinite(model.M_inv)):
            raise ControllerConfigError('nominal: inertia matrix M is not invertible')
        self._M_inv_abs = np.abs(model.M_inv)
        self.nominal = model

    def set_wrench_limits(self, wrench_limits):
        """Set the per-axis wrench bound (``None`` for none)."""
        self.wrench_limits = _check_limits(wrench_limits)

    def reset(self):
        """Clear every internal state (integrators, adaptation, filters)."""
        self.reset_integral()

    def reset_integral(self):
        """Clear the integral states (call when a new trajectory starts)."""

    def _saturate(self, tau_raw):
        if not math.isfinite(float(tau_raw @ tau_raw)):
            return np.zeros(6), True
        lim = self.wrench_limits
        tau = np.minimum(np.maximum(tau_raw, -lim), lim)
        return tau, bool((tau != tau_raw).any())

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

    def __init__(self, nominal, gains=None, wrench_limits=None, robust=True):
        self._robust = bool(robust)
        if not robust:
            self.controller_type = 'inverse_dynamics'
        super().__init__(nominal, gains, wrench_limits)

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
        """Clear the integral, the super-twisting state and the adaptive gain."""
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
        if self._integral:
            s = nu_tilde + 2.0 * lam * e + self._lam2 * self._z
            a_eq = nu_d_dot + 2.0 * lam * e_dot + self._lam2 * e + self._k * s
        else:
            s = nu_tilde + lam * e
            a_eq = nu_d_dot + lam * e_dot + self._k * s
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
        if 0.0 < dt < math.inf and not saturated:
            self._integrate(e, s, sigma, dt)
        elif 0.0 < dt < math.inf and self._adaptive:
            self._adapt(sigma, dt)
        return ControlOutput(tau, s, e, nu_tilde, tau_eq, tau_robust, saturated)

    def _integrate(self, e, s, sigma, dt):
        if self._integral:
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

    def _apply_gains(self, g):
        self._kp = _f64(g['kp'])
        self._ki = _f64(g['ki'])
        self._kd = _f64(g['kd'])
        lim = _f64(g['integral_limit'])
        with np.errstate(divide='ignore', invalid='ignore'):
            self._z_lim = np.where(self._ki > 0.0, lim / self._ki, 0.0)
        self._ff = bool(g['restoring_feedforward'])
        if hasattr(self, '_z'):
            np.clip(self._z, -self._z_lim, self._z_lim, out=self._z)

    def reset_integral(self):
        """Clear the integral of the pose error."""
        self._z = np.zeros(6)

    def update(self, t, p, q, nu, desired, dt):
        """Compute the PID wrench (same interface as :meth:`SlidingModeController.update`)."""
        e, _, nu_tilde, _, _ = tracking_errors(p, q, nu, desired)
        tau_eq = self._kp * e + self._ki * self._z + self._kd * nu_tilde
        if self._ff:
            tau_eq = tau_eq + self.nominal.g(q)
        tau, saturated = self._saturate(tau_eq)
        if 0.0 < dt < math.inf and not saturated:
            z = np.minimum(np.maximum(self._z + e * dt, -self._z_lim), self._z_lim)
            if math.isfinite(float(z @ z)):
                self._z = z
        return ControlOutput(tau, nu_tilde.copy(), e, nu_tilde, tau_eq, np.zeros(6), saturated)


def make_controller(controller_type, nominal, gains=None, wrench_limits=None):
    """
    Build a controller.

    Parameters
    ----------
    controller_type : str
        ``'smc'`` (default law), ``'inverse_dynamics'`` (same gains, no robust
        term) or ``'pid'``.
    nominal : uuv_smc.core.vehicle.VehicleParams
        Nominal model (``pid`` uses only its restoring forces).
    gains : dict, optional
        Gains of :data:`GAIN_SCHEMAS` (``'smc'`` schema for ``inverse_dynamics``);
        missing names take the defaults.
    wrench_limits : array_like, shape (6,), optional
        Per-axis bound of ``|tau|`` (N, N m), e.g. ``ThrusterAllocator.wrench_limits``.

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
        return PidController(nominal, gains, wrench_limits)
    return SlidingModeController(nominal, gains, wrench_limits,
                                 robust=(controller_type == 'smc'))
