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
from types import SimpleNamespace

import numpy as np

from uuv_smc.core.control import kernel
from uuv_smc.core.control.approach import braking_decelerations
from uuv_smc.core.control.approach import velocity_bound
from uuv_smc.core.control.approach import yaw_braking_deceleration
from uuv_smc.core.control.gains import CONTROLLER_TYPES
from uuv_smc.core.control.gains import default_gains
from uuv_smc.core.control.gains import GAIN_SCHEMAS
from uuv_smc.core.control.gains import GainSpec
from uuv_smc.core.control.gains import schema as _schema
from uuv_smc.core.control.gains import validate_gains
from uuv_smc.core.control.ops import SCALAR
from uuv_smc.core.control.terms import Cut
from uuv_smc.core.control.terms import NominalTerms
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
        self._cut = Cut(self.wrench_limits, allocator)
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
        self._terms = NominalTerms(model)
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
        self._cut = Cut(self.wrench_limits, allocator)
        self._refresh_bound()

    def _refresh_bound(self):
        # the bounded approach's v_max (approach.py): nominal model, limits and gains
        g = self._gains
        self.velocity_bound = velocity_bound(self.nominal, self.wrench_limits,
                                             g['approach_fraction'], g['velocity_limit'])
        a = braking_decelerations(self.nominal, self.wrench_limits, g['braking_fraction'])
        # the kernel's form: 1 / a_i^2 (s^4/m^2), 0 where none; only with the bound on
        self._brake = None if a is None or self.velocity_bound is None else \
            _floats(1.0 / (a * a))
        a_y = yaw_braking_deceleration(self.nominal, self.wrench_limits,
                                       g['braking_fraction'])
        # 1 / (2 a) (s^2/rad), only with the bound on (theory eq. 7.6)
        self._brake_yaw = None if a_y is None or self.velocity_bound is None else \
            [0.5 / a_y]

    def reset(self):
        """Clear every internal state (integrators, adaptation, governor)."""
        raise NotImplementedError

    def reset_integral(self):
        """Clear the integral states (call when a new trajectory starts)."""
        raise NotImplementedError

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


def _floats(values):
    return [float(v) for v in values]


def _tail_slopes(g, slopes):
    """Return the approach tail's extra slopes ``(approach_gain - 1) k`` (1/s), or None."""
    beta = float(g['approach_gain'])
    if beta <= 1.0:
        return None
    return [(beta - 1.0) * float(k) for k in slopes]


def _unpack(x):
    """Return a component list as an ndarray (6,) (a batch's (B, 6) is not for here)."""
    return np.array(x, dtype=float)


class SlidingModeController(Controller):
    """
    Sliding mode controller on the nominal inverse dynamics (theory sections 3-6).

    ``controller_type = 'inverse_dynamics'`` gives the same law with
    ``delta_a = 0`` (same Lambda, K, surface and integral). The law itself is
    :func:`uuv_smc.core.control.kernel.smc_update`, the one the batched engine runs.
    """

    controller_type = 'smc'

    def __init__(self, nominal, gains=None, wrench_limits=None, robust=True, allocator=None):
        self._robust = bool(robust)
        if not robust:
            self.controller_type = 'inverse_dynamics'
        super().__init__(nominal, gains, wrench_limits, allocator)

    def _apply_gains(self, g):
        lam = _floats(g['lambda'])
        # the error-driven slopes (theory eqs. 7.2, 7.6): 2 Lambda, Lambda plain
        slopes = [2.0 * x for x in lam] if g['surface'] == 'integral' else lam
        self._pack = pk = SimpleNamespace(
            integral=g['surface'] == 'integral', robust=self._robust, lam=lam,
            lam2=[x * x for x in lam], k=_floats(g['k']), rho0=_floats(g['rho']),
            inv_eps=[1.0 / x for x in _floats(g['boundary_layer'])],
            z_lim=_floats(g['integral_limit']), term=g['robust_term'],
            adaptive=bool(g['adaptive']), gamma=float(g['adapt_rate']),
            leak=float(g['adapt_leakage']), kappa_max=float(g['adapt_max']),
            k1=_floats(g['sta_k1']), k2=_floats(g['sta_k2']), v_lim=_floats(g['sta_v_limit']),
            bounds=g['rho_mode'] == 'bounds',
            beta=(float(g['mass_uncertainty']), float(g['damping_uncertainty']),
                  float(g['restoring_uncertainty'])),
            dist=_floats(g['disturbance_bound']), v_max=None, brake=None, brake_yaw=None,
            brake_k=slopes[:3], yaw_k=slopes[5], tail_k=_tail_slopes(g, slopes[:3]),
            tail_r=float(g['approach_radius']))
        self._start_window = float(g['start_estimate'])
        st = getattr(self, '_state', None)
        if st is not None:
            st.z = [min(max(z, -lim), lim) for z, lim in zip(st.z, pk.z_lim)]
            st.v = [min(max(v, -lim), lim) for v, lim in zip(st.v, pk.v_lim)]
            st.kappa = [min(max(k, 1.0), pk.kappa_max) for k in st.kappa]

    def _refresh_bound(self):
        super()._refresh_bound()
        b = self.velocity_bound
        self._pack.v_max = None if b is None else _floats(b)
        self._pack.brake = self._brake
        self._pack.brake_yaw = self._brake_yaw

    def reset(self):
        """Clear the integral, the super-twisting state, the adaptive gain, the governor."""
        self.reset_integral(governor=True)

    def reset_integral(self, governor=False):
        """Clear ``z`` and ``v``; restart the start-up offset estimate (if enabled)."""
        old = getattr(self, '_state', None)
        window = self._start_window if (self._robust and self._pack.term == 'super_twisting') \
            else 0.0
        st = kernel.SmcState(0.0, window)
        if old is not None and not governor:
            st.kappa, st.gov_k, st.gov_on = old.kappa, old.gov_k, old.gov_on
        self._state = st

    @property
    def _z(self):
        return _unpack(self._state.z)

    @property
    def _v(self):
        return _unpack(self._state.v)

    @property
    def _est(self):
        return self._state.est

    @property
    def governor_kappa(self):
        """Return the speed governor's translation scale (1: the full bound)."""
        return self._state.gov_k

    @property
    def integral_state(self):
        """Return a copy of ``z``, the integral of the pose error (m s, rad s)."""
        return _unpack(self._state.z)

    @property
    def rho(self):
        """Return the current robust gain per DOF (adaptive gain applied)."""
        k = self._state.kappa
        return np.array(self._pack.rho0) * np.repeat(np.array(k), 3)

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
        out = kernel.smc_update(SCALAR, self._state, self._pack, self._terms, self._cut,
                                _list(p), _list(q), _list(nu), kernel.desired_lists(desired),
                                float(dt))
        return _output(out)


def _list(x):
    return np.asarray(x, dtype=float).tolist()


def _output(out):
    tau, s, e, nt, tau_eq, tau_r, sat = out
    return ControlOutput(np.array(tau), np.array(s), np.array(e), np.array(nt),
                         np.array(tau_eq), np.array(tau_r), bool(sat))


class PidController(Controller):
    """
    Body-frame PID baseline: ``tau = Kp e + Ki z + Kd nu_tilde (+ g_hat(q))``.

    ``z`` integrates ``e`` (frozen while the wrench saturates, ``|Ki z|`` bounded
    by ``integral_limit``); gains in SI units (N/m, N m/rad, ...). The law is
    :func:`uuv_smc.core.control.kernel.pid_update`.
    """

    controller_type = 'pid'

    def _refresh_bound(self):
        super()._refresh_bound()
        b = self.velocity_bound
        # a DOF without damping gain (kd = 0) has no reference velocity: not bounded
        self._bound = None if b is None else np.where(np.array(self._pack.kd) > 0.0, b,
                                                      math.inf)
        self._pack.v_max = None if self._bound is None else _floats(self._bound)
        self._pack.brake = self._brake
        self._pack.brake_yaw = self._brake_yaw

    def _apply_gains(self, g):
        kp, ki, kd = _floats(g['kp']), _floats(g['ki']), _floats(g['kd'])
        lim = _floats(g['integral_limit'])
        inv_kd = [1.0 / a if a > 0.0 else 0.0 for a in kd]
        # the error-driven slopes Kd^-1 Kp (theory eqs. 7.3, 7.6)
        slopes = [p * i for p, i in zip(kp, inv_kd)]
        self._pack = pk = SimpleNamespace(
            kp=kp, ki=ki, kd=kd, ff=bool(g['restoring_feedforward']),
            cff=bool(g['coriolis_feedforward']), v_max=None, brake=None, brake_yaw=None,
            brake_k=slopes[:3], yaw_k=slopes[5], tail_k=_tail_slopes(g, slopes[:3]),
            tail_r=float(g['approach_radius']),
            z_lim=[b / a if a > 0.0 else 0.0 for a, b in zip(ki, lim)],
            inv_kd=inv_kd)
        st = getattr(self, '_state', None)
        if st is not None:
            st.z = [min(max(z, -lim), lim) for z, lim in zip(st.z, pk.z_lim)]

    def reset(self):
        """Clear the integral and the governor."""
        self._state = kernel.PidState(0.0)

    def reset_integral(self):
        """Clear the integral of the pose error."""
        self._state.z = [0.0] * 6

    @property
    def _z(self):
        return _unpack(self._state.z)

    @property
    def governor_kappa(self):
        """Return the speed governor's translation scale (1: the full bound)."""
        return self._state.gov_k

    def update(self, t, p, q, nu, desired, dt):
        """Compute the PID wrench (same interface as :meth:`SlidingModeController.update`)."""
        out = kernel.pid_update(SCALAR, self._state, self._pack, self._terms, self._cut,
                                _list(p), _list(q), _list(nu), kernel.desired_lists(desired),
                                float(dt))
        return _output(out)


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
