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
Configuration of the navigation filter (:class:`EstimatorConfig`) and its errors.

Every number is validated at construction and a bad one raises
:class:`EstimatorConfigError` naming the field. Process noise densities are continuous
white-noise standard deviations per square root of a second: a random walk of sigma
``s`` grows by ``s * sqrt(dt)`` over ``dt`` (docs/estimation.md, section "Tuning").
"""

from dataclasses import dataclass
from dataclasses import field
import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError

__all__ = ['EstimatorConfig', 'EstimatorConfigError', 'EstimatorError', 'DISTURBANCES',
           'MODEL_ERRORS', 'SENSORS', 'DEFAULT_TIMEOUTS', 'WRENCH_BIAS_PRIOR',
           'WRENCH_BIAS_WALK', 'MAX_DAMPING_SCALE']

#: Disturbance models: the world current (3, NED, m/s) in the relative velocity
#: ``nu_r``; a generalised body force bias (6, FRD, N and N m) added to ``tau``; none.
DISTURBANCES = ('current', 'force', 'none')
#: The sensors of the contract, the optional DVL ``water_track`` (velocity through the
#: water) and ``command`` (the commanded wrench).
SENSORS = ('imu', 'dvl', 'water_track', 'depth', 'position_fix', 'command')
#: Model-error parameters estimated with the state: none; ``damping``: the log of a
#: per-DOF scale of the nominal damping ``D(nu_r) nu_r`` (6); ``bias``: a generalised body
#: wrench bias (6, N and N m); ``damping_bias``: both (12).
#: ``auto`` (the default) is ``damping_bias``, or ``damping`` when the disturbance is a
#: force (which is a wrench bias already).
MODEL_ERRORS = ('auto', 'none', 'damping', 'bias', 'damping_bias')
#: Prior (N, N m) and random walk (N/sqrt(s), N m/sqrt(s)) of the wrench bias of
#: ``model_error`` ``bias`` and ``damping_bias``, surge to yaw. Holding still in a current,
#: a horizontal body force is the current or a bias, and nothing the filter measures tells
#: which; the narrow surge, sway and yaw rows read it as the current unless the motion
#: through the water shows it body-fixed. The heave force and the roll and pitch moments
#: (a buoyancy or trim error, which no horizontal current explains) keep wide ones.
WRENCH_BIAS_PRIOR = (0.5, 0.5, 20.0, 5.0, 5.0, 0.2)
#: Largest factor by which the damping scale may correct the nominal damping, either way:
#: ``|eta| <= ln(MAX_DAMPING_SCALE)`` after every update (a projection of the state on its
#: physical range). The [WU] set is 3-10x off; unbounded, a run of large innovations once
#: drove ``eta`` to 4590 and made the model's damping so stiff that the 20 ms RK4
#: prediction diverged (a study case on sensors: 1161 m/s of current, the vehicle lost).
MAX_DAMPING_SCALE = 20.0
WRENCH_BIAS_WALK = (0.02, 0.02, 0.5, 0.5, 0.5, 0.02)
#: Age (s) beyond which a sensor is not live (:meth:`ModelAidedEstimator.sensor_status`).
DEFAULT_TIMEOUTS = {'imu': 0.5, 'dvl': 1.0, 'water_track': 2.0, 'depth': 1.0,
                    'position_fix': 5.0, 'command': 1.0}


class EstimatorConfigError(UuvSmcError):
    """An estimator setting is invalid (the message names it)."""


class EstimatorError(UuvSmcError):
    """The estimator cannot answer (not initialised, a time outside its history)."""


def _positive(name, value, allow_zero=False):
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise EstimatorConfigError(f'{name}: expected a number, got {value!r}') from None
    if not math.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        kind = 'finite and >= 0' if allow_zero else 'finite and > 0'
        raise EstimatorConfigError(f'{name}: must be {kind}, got {value!r}')
    return x


def _sigmas(name, value, n, allow_zero=True):
    arr = np.atleast_1d(np.array(value, dtype=object))
    if arr.shape == (1,):
        arr = np.repeat(arr, n)
    if arr.shape != (n,):
        raise EstimatorConfigError(f'{name}: expected a number or {n} numbers, got {value!r}')
    return np.array([_positive(f'{name}[{i}]', v, allow_zero) for i, v in enumerate(arr)])


@dataclass
class EstimatorConfig:
    """
    Settings of :class:`~uuv_smc.core.estimation.ModelAidedEstimator`.

    Attributes
    ----------
    disturbance : str
        ``'current'`` (default): the world current ``V_c`` (NED, m/s) of the relative
        velocity ``nu_r = nu - [R^T V_c; 0]`` (Fossen 2021 §10.3); ``'force'``: a body
        wrench bias ``b`` with ``M nu_dot = tau + b - C nu - D nu - g``; ``'none'``.
    current_vertical : bool
        Estimate the current's down component too (default False: a horizontal current,
        its down component held at 0 with neither prior nor walk). A vertical current
        and a buoyancy error push alike on a vehicle flying level; ocean currents are
        mostly horizontal (vertical speeds in the ocean are orders of magnitude smaller).
    estimate_gyro_bias : bool
        Estimate a constant gyro bias (random walk) in the IMU rate model
        ``omega_m = omega + b_g``.
    max_step : float
        Longest propagation step (s); a longer interval is split.
    history : float
        Length (s) of the measurement history: a measurement up to this much older than
        the newest one is fused by re-propagation; older ones are refused (``too_old``).
    max_gap : float
        A measurement more than this (s) after the filter time restarts the filter
        there (prior covariance, state kept; counted in ``restarts``) instead of
        propagating blind over the gap.
    command_timeout : float
        A command older than this (s) is no longer known: kinematic propagation.
    max_wrench : float
        Commands with a component beyond this (N, N m) are refused.
    sigma_linear_acceleration, sigma_angular_acceleration : float
        Model-aided mode: white acceleration noise on ``nu_dot`` (m/s^2/sqrt(Hz),
        rad/s^2/sqrt(Hz)): the model's error.
    kinematic_linear_acceleration, kinematic_angular_acceleration : float
        Kinematic (constant velocity) mode: the same, covering the vehicle's whole
        acceleration (larger).
    sigma_position, sigma_attitude : float
        Small white noise on ``p_dot`` (m/sqrt(s)) and on the attitude (rad/sqrt(s)).
    sigma_disturbance : float or array_like
        Random walk of the disturbance ((m/s)/sqrt(s) for a current, N/sqrt(s) for a
        force; 3 or 6 values or one for all).
    sigma_gyro_bias : float
        Random walk of the gyro bias (rad/s/sqrt(s)).
    initial_sigma_position, initial_sigma_attitude, initial_sigma_linear_velocity,
    initial_sigma_angular_velocity, initial_sigma_gyro_bias : float
        Prior standard deviations after :meth:`reset` or an automatic start.
    initial_sigma_disturbance : float or array_like or None
        Prior of the disturbance; None: 0.5 m/s (current) or 20 N / 5 N m (force).
    gate_probability : float
        Chi-square gate: a measurement whose normalised innovation squared exceeds the
        quantile of this probability is refused (``gated``); 1 disables the gate.
    gate_max_consecutive : int
        After this many consecutive gated measurements of one sensor the next one is
        fused anyway (the filter, not the sensor, is then likely wrong).
    min_variance : float
        Floor added to a measurement covariance whose smallest eigenvalue is below it.
    unknown_variance : float
        A measurement component whose variance is at least this is unknown: not fused
        (a depth message's x and y, a horizontal-only fix's z).
    timeouts : dict
        Per sensor (:data:`SENSORS`), the age (s) beyond which it is not live.
    model_error : str
        Model-error parameters estimated with the state (:data:`MODEL_ERRORS`):
        ``'damping'``: ``eta`` (6), the log of a per-DOF scale of the nominal damping,
        ``D(nu_r) nu_r -> diag(exp(eta)) D(nu_r) nu_r``, so that a nominal whose damping
        is several times off is corrected online instead of biasing the current and the
        prediction; ``'bias'``: a generalised body wrench bias (6, N and N m) next to the
        disturbance (a buoyancy or trim error, a tether); ``'damping_bias'``: both (12);
        ``'none'``: the nominal model is trusted; ``'auto'`` (default): ``damping_bias``,
        or ``damping`` when the disturbance is a force. Only the model-aided prediction
        uses them (frozen otherwise).
    sigma_damping_scale : float
        Random walk of ``eta`` (1/sqrt(s)).
    initial_sigma_damping_scale : float
        Prior standard deviation of ``eta`` (1: a factor e either way is one sigma).
    sigma_wrench_bias : float or array_like
        Random walk of the wrench bias (N/sqrt(s), N m/sqrt(s); 6 values or one; default
        :data:`WRENCH_BIAS_WALK`).
    initial_sigma_wrench_bias : float or array_like or None
        Its prior; None: :data:`WRENCH_BIAS_PRIOR`.

    """

    disturbance: str = 'current'
    current_vertical: bool = False
    estimate_gyro_bias: bool = True
    max_step: float = 0.02
    history: float = 3.0
    max_gap: float = 10.0
    command_timeout: float = 1.0
    max_wrench: float = 1e5
    sigma_linear_acceleration: float = 0.1
    sigma_angular_acceleration: float = 0.5
    kinematic_linear_acceleration: float = 0.3
    kinematic_angular_acceleration: float = 0.3
    sigma_position: float = 1e-4
    sigma_attitude: float = 1e-4
    sigma_disturbance: object = 0.005
    sigma_gyro_bias: float = 1e-4
    initial_sigma_position: float = 100.0
    initial_sigma_attitude: float = 1.0
    initial_sigma_linear_velocity: float = 1.0
    initial_sigma_angular_velocity: float = 0.5
    initial_sigma_disturbance: object = None
    initial_sigma_gyro_bias: float = 0.01
    gate_probability: float = 0.9999
    gate_max_consecutive: int = 10
    min_variance: float = 1e-12
    unknown_variance: float = 1e6
    timeouts: dict = field(default_factory=lambda: dict(DEFAULT_TIMEOUTS))
    model_error: str = 'auto'
    sigma_damping_scale: float = 0.005
    initial_sigma_damping_scale: float = 1.0
    sigma_wrench_bias: object = WRENCH_BIAS_WALK
    initial_sigma_wrench_bias: object = None

    def __post_init__(self):
        if self.disturbance not in DISTURBANCES:
            raise EstimatorConfigError(
                f'disturbance: must be one of {", ".join(DISTURBANCES)}, got '
                f'{self.disturbance!r}')
        if not isinstance(self.estimate_gyro_bias, (bool, np.bool_)):
            raise EstimatorConfigError(
                f'estimate_gyro_bias: expected a bool, got {self.estimate_gyro_bias!r}')
        self.estimate_gyro_bias = bool(self.estimate_gyro_bias)
        if not isinstance(self.current_vertical, (bool, np.bool_)):
            raise EstimatorConfigError(
                f'current_vertical: expected a bool, got {self.current_vertical!r}')
        self.current_vertical = bool(self.current_vertical)
        for name in ('max_step', 'history', 'max_gap', 'command_timeout', 'max_wrench',
                     'initial_sigma_position', 'initial_sigma_attitude',
                     'initial_sigma_linear_velocity', 'initial_sigma_angular_velocity',
                     'initial_sigma_gyro_bias', 'min_variance', 'unknown_variance'):
            setattr(self, name, _positive(name, getattr(self, name)))
        for name in ('sigma_linear_acceleration', 'sigma_angular_acceleration',
                     'kinematic_linear_acceleration', 'kinematic_angular_acceleration',
                     'sigma_position', 'sigma_attitude', 'sigma_gyro_bias'):
            setattr(self, name, _positive(name, getattr(self, name), allow_zero=True))
        if self.max_step > self.max_gap:
            raise EstimatorConfigError(
                f'max_step ({self.max_step:g} s) must not exceed max_gap ({self.max_gap:g} s)')
        nd = self.n_disturbance
        if nd:
            self.sigma_disturbance = _sigmas('sigma_disturbance', self.sigma_disturbance, nd)
            prior = self.initial_sigma_disturbance
            if prior is None:
                prior = 0.5 if nd == 3 else [20.0, 20.0, 20.0, 5.0, 5.0, 5.0]
            self.initial_sigma_disturbance = _sigmas('initial_sigma_disturbance', prior, nd,
                                                     allow_zero=False)
            if self.disturbance == 'current' and not self.current_vertical:
                # a horizontal current: its down component held at 0 (no prior, no walk)
                self.sigma_disturbance[2] = 0.0
                self.initial_sigma_disturbance[2] = 0.0
        else:
            self.sigma_disturbance = np.zeros(0)
            self.initial_sigma_disturbance = np.zeros(0)
        if self.model_error not in MODEL_ERRORS:
            raise EstimatorConfigError(
                f'model_error: must be one of {", ".join(MODEL_ERRORS)}, got '
                f'{self.model_error!r}')
        if self.model_error == 'auto':
            self.model_error = 'damping' if self.disturbance == 'force' else 'damping_bias'
        if self.disturbance == 'force' and self.model_error in ('bias', 'damping_bias'):
            raise EstimatorConfigError(
                f'model_error: {self.model_error!r} adds a wrench bias, and disturbance '
                f'force is one already')
        self.sigma_damping_scale = _positive('sigma_damping_scale', self.sigma_damping_scale,
                                             allow_zero=True)
        self.initial_sigma_damping_scale = _positive('initial_sigma_damping_scale',
                                                     self.initial_sigma_damping_scale)
        walk, prior = [], []
        if self.model_error in ('damping', 'damping_bias'):
            walk += [self.sigma_damping_scale] * 6
            prior += [self.initial_sigma_damping_scale] * 6
        if self.model_error in ('bias', 'damping_bias'):
            walk += list(_sigmas('sigma_wrench_bias', self.sigma_wrench_bias, 6))
            bias_prior = self.initial_sigma_wrench_bias
            if bias_prior is None:
                bias_prior = WRENCH_BIAS_PRIOR
            prior += list(_sigmas('initial_sigma_wrench_bias', bias_prior, 6,
                                  allow_zero=False))
        self.sigma_model_error = np.array(walk)
        self.initial_sigma_model_error = np.array(prior)
        p = self.gate_probability
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0.5 <= p <= 1.0:
            raise EstimatorConfigError(
                f'gate_probability: must be a number in [0.5, 1], got {p!r}')
        self.gate_probability = float(p)
        n = self.gate_max_consecutive
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise EstimatorConfigError(
                f'gate_max_consecutive: must be an integer >= 1, got {n!r}')
        self.gate_max_consecutive = int(n)
        if self.unknown_variance <= self.min_variance:
            raise EstimatorConfigError('unknown_variance must exceed min_variance')
        if not isinstance(self.timeouts, dict):
            raise EstimatorConfigError(f'timeouts: expected a dict, got {self.timeouts!r}')
        unknown = sorted(set(self.timeouts) - set(SENSORS))
        if unknown:
            raise EstimatorConfigError(
                f'timeouts: unknown sensors {unknown} (known: {", ".join(SENSORS)})')
        self.timeouts = {s: _positive(f'timeouts[{s}]', self.timeouts.get(
            s, DEFAULT_TIMEOUTS[s])) for s in SENSORS}
        self._gates = self._gate_thresholds()

    @property
    def scales_damping(self):
        """Return True when the model-error parameters start with the 6 damping scales."""
        return self.model_error in ('damping', 'damping_bias')

    @property
    def n_model_error(self):
        """Return the number of model-error parameters: 0, 6 or 12."""
        return self.initial_sigma_model_error.size

    @property
    def n_disturbance(self):
        """Return the disturbance dimension: 3 (current), 6 (force) or 0."""
        return {'current': 3, 'force': 6, 'none': 0}[self.disturbance]

    def _gate_thresholds(self):
        if self.gate_probability >= 1.0:
            return {m: math.inf for m in range(1, 7)}
        from scipy.stats import chi2

        return {m: float(chi2.ppf(self.gate_probability, m)) for m in range(1, 7)}

    def gate(self, dof):
        """Return the chi-square gate of a ``dof``-dimensional innovation (inf: none)."""
        return self._gates.get(int(dof), math.inf)
