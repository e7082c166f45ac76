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
:class:`ModelAidedEstimator`: the navigation filter behind the ``state_estimator`` node.

An error-state (multiplicative) extended Kalman filter on Fossen's model
(:mod:`uuv_smc.core.estimation.errorstate`, :mod:`uuv_smc.core.estimation.updates`),
with a history of the last ``history`` seconds so that a late or out-of-order
measurement (a USBL fix that describes an earlier time) is fused where it belongs:

1. every event (a measurement, a command) is kept in time order with the filter state
   just after it (a checkpoint);
2. an event older than the newest one restores the last checkpoint before its time,
   then the new event and every later one are processed again (re-propagation);
3. an event older than the history is refused and counted (``too_old``).

Events at the same time keep their arrival order. The filter never holds a non-finite
number: a measurement that would make it so is refused (``numerical``), and a
model-aided step that would is redone kinematically.

Usage::

    est = ModelAidedEstimator(vehicle_params)      # None: kinematic only
    est.reset(t0, p0, q0, nu0)                      # or let the first measurement start it
    est.command(t, tau)                             # body wrench held from t
    est.update(ImuMeasurement(...))                 # -> True if fused
    nav = est.estimate(t)                           # NavState at t; the filter is unchanged
"""

import bisect
from dataclasses import dataclass
import math

import numpy as np

from uuv_smc.core.estimation.config import EstimatorConfig
from uuv_smc.core.estimation.config import EstimatorConfigError
from uuv_smc.core.estimation.config import EstimatorError
from uuv_smc.core.estimation.config import MAX_DAMPING_SCALE
from uuv_smc.core.estimation.config import SENSORS
from uuv_smc.core.estimation.errorstate import FilterState
from uuv_smc.core.estimation.errorstate import KINEMATIC
from uuv_smc.core.estimation.errorstate import MODEL_AIDED
from uuv_smc.core.estimation.errorstate import Predictor
from uuv_smc.core.estimation.updates import check_measurement
from uuv_smc.core.estimation.updates import kalman_update
from uuv_smc.core.estimation.updates import measurement_rows
from uuv_smc.core.estimation.updates import Rejected
from uuv_smc.core.estimation.updates import sensor_of
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.thrusters import ThrusterAllocator

__all__ = ['ModelAidedEstimator', 'NavState']

_COUNTERS = ('accepted', 'late', 'rejected')
_MAX_LOG_SCALE = math.log(MAX_DAMPING_SCALE)


@dataclass
class NavState:
    """
    The estimate at one time (world NED, body FRD, SI units).

    Attributes
    ----------
    t : float
        Time (s).
    p : ndarray, shape (3,)
        Position (m).
    q : ndarray, shape (4,)
        Attitude ``[w, x, y, z]`` body to NED.
    nu : ndarray, shape (6,)
        Body velocity ``[u, v, w, p, q, r]`` over ground (m/s, rad/s).
    cov : ndarray, shape (12, 12)
        Covariance of ``[p, dtheta, v, omega]``; ``dtheta`` is the attitude error rotation
        vector in the body frame (``q_true = q (x) Exp(dtheta)``).
    disturbance : ndarray, shape (0,), (3,) or (6,)
        Current ``V_c`` (NED, m/s) or body force bias (N, N m), per the configuration.
    disturbance_cov : ndarray
        Its covariance.
    gyro_bias : ndarray, shape (0,) or (3,)
        Gyro bias (rad/s).
    mode : str
        :data:`MODEL_AIDED` or :data:`KINEMATIC`: how the last step was propagated.
    model_error : ndarray, shape (0,), (6,) or (12,)
        The model-error parameters (``model_error``): the log damping scales, then the
        wrench bias (N, N m).
    model_error_cov : ndarray
        Their covariance.

    """

    t: float
    p: np.ndarray
    q: np.ndarray
    nu: np.ndarray
    cov: np.ndarray
    disturbance: np.ndarray
    disturbance_cov: np.ndarray
    gyro_bias: np.ndarray
    mode: str
    model_error: np.ndarray = None
    model_error_cov: np.ndarray = None

    @classmethod
    def of(cls, s):
        """Return the NavState of a :class:`FilterState`."""
        return cls(t=s.t, p=s.p.copy(), q=s.q.copy(), nu=s.nu.copy(), cov=s.P[:12, :12].copy(),
                   disturbance=s.d.copy(), disturbance_cov=s.P[s.D, s.D].copy(),
                   gyro_bias=s.b.copy(), mode=s.mode, model_error=s.e.copy(),
                   model_error_cov=s.P[s.E, s.E].copy())


class ModelAidedEstimator:
    """
    Error-state EKF on the nominal vehicle model with the commanded wrench.

    Parameters
    ----------
    params : uuv_smc.core.model.vehicle.VehicleParams or None
        Nominal vehicle; None: kinematic (constant velocity) propagation only.
    config : EstimatorConfig or dict or None
        Settings (a dict is passed to :class:`EstimatorConfig`); None: the defaults.

    Raises
    ------
    EstimatorConfigError
        If a setting is invalid.

    """

    def __init__(self, params, config=None):
        if config is None:
            config = EstimatorConfig()
        elif isinstance(config, dict):
            try:
                config = EstimatorConfig(**config)
            except TypeError as exc:
                raise EstimatorConfigError(f'config: {exc}') from None
        elif not isinstance(config, EstimatorConfig):
            raise EstimatorConfigError(
                f'config: expected an EstimatorConfig or a dict, got {type(config).__name__}')
        self.config = config
        self.params = params
        self.model = None if params is None else VehicleModel(params)
        # A command beyond what the thrusters deliver acts as the saturated one (per DOF).
        self.wrench_limits = None
        if params is not None and getattr(params, 'thrusters', None):
            self.wrench_limits = np.array(ThrusterAllocator(params.thrusters).wrench_limits)
        self.saturated = 0
        self.predictor = Predictor(self.model, config)
        self.counters = {s: dict.fromkeys(_COUNTERS, 0) for s in SENSORS}
        self.rejections = {s: {} for s in SENSORS}
        self.restarts = 0
        self._last = dict.fromkeys(SENSORS)     # time described of the last accepted
        self._gated_run = dict.fromkeys(SENSORS, 0)
        self._pending_tau = None
        self._clear()

    # ------------------------------------------------------------------ state
    def _clear(self):
        self._state = None
        self._base = None
        self._log = []           # [(key, kind, payload, state_after, forced)], key = (t, seq)
        self._seq = 0

    @property
    def initialized(self):
        """Return True once :meth:`reset` or the first measurement started the filter."""
        return self._state is not None

    @property
    def t(self):
        """Return the filter time (s): the newest event processed; None before a start."""
        return None if self._state is None else self._state.t

    @property
    def mode(self):
        """Return how the last step was propagated (:data:`MODEL_AIDED`, :data:`KINEMATIC`)."""
        return KINEMATIC if self._state is None else self._state.mode

    def _prior(self):
        cfg = self.config
        sig = ([cfg.initial_sigma_position] * 3 + [cfg.initial_sigma_attitude] * 3
               + [cfg.initial_sigma_linear_velocity] * 3
               + [cfg.initial_sigma_angular_velocity] * 3
               + list(cfg.initial_sigma_disturbance)
               + list(cfg.initial_sigma_model_error)
               + ([cfg.initial_sigma_gyro_bias] * 3 if cfg.estimate_gyro_bias else []))
        return np.diag(np.square(sig))

    def reset(self, t, p=None, q=None, nu=None, cov=None):
        """
        Start (or restart) the filter at ``t`` with the prior covariance.

        Parameters
        ----------
        t : float
            Time (s).
        p, q, nu : array_like, optional
            Position (NED), attitude ``[w, x, y, z]`` and body velocity; default zero,
            level, at rest.
        cov : array_like, shape (n, n), optional
            Error-state covariance; default the configured prior.

        Raises
        ------
        EstimatorError
            If a value is not finite or has the wrong shape, or ``q`` is zero.

        """
        try:
            t = float(t)
            p = np.zeros(3) if p is None else np.array(p, dtype=float).reshape(3)
            q = np.array([1.0, 0, 0, 0]) if q is None else np.array(q, dtype=float).reshape(4)
            nu = np.zeros(6) if nu is None else np.array(nu, dtype=float).reshape(6)
        except (TypeError, ValueError) as exc:
            raise EstimatorError(f'reset: {exc}') from None
        if not all(np.all(np.isfinite(a)) for a in (t, p, q, nu)):
            raise EstimatorError('reset: t, p, q and nu must be finite')
        n = float(np.linalg.norm(q))
        if n < 1e-9:
            raise EstimatorError('reset: q is zero')
        P = self._prior()
        if cov is not None:
            cov = np.array(cov, dtype=float)
            if cov.shape != P.shape or not np.all(np.isfinite(cov)):
                raise EstimatorError(f'reset: cov must be a finite {P.shape} matrix')
            P = 0.5 * (cov + cov.T)
        cfg = self.config
        self._clear()
        s = FilterState(t, p, q / n, nu, np.zeros(cfg.n_disturbance),
                        np.zeros(3 if cfg.estimate_gyro_bias else 0), P,
                        np.zeros(cfg.n_model_error))
        if self._pending_tau is not None:
            s.tau_t, s.tau = self._pending_tau
        self._state = s
        self._base = s.copy()

    # ------------------------------------------------------------------ inputs
    def command(self, t, tau):
        """
        Record the commanded body wrench ``tau`` (6, FRD, N and N m), held from ``t``.

        A component beyond the vehicle's thruster wrench limits is saturated to them (the
        thrusters cannot deliver more; counted in :attr:`saturated`).

        Returns
        -------
        bool
            True if taken; False if refused (non-finite, beyond ``max_wrench``, too old;
            counted under ``command``).

        """
        try:
            t = float(t)
            tau = np.array(tau, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            return self._refuse('command', 'malformed')
        if tau.shape != (6,) or not math.isfinite(t):
            return self._refuse('command', 'malformed')
        if not np.all(np.isfinite(tau)):
            return self._refuse('command', 'non_finite')
        if np.max(np.abs(tau)) > self.config.max_wrench:
            return self._refuse('command', 'out_of_range')
        if self.wrench_limits is not None and np.any(np.abs(tau) > self.wrench_limits):
            self.saturated += 1
            tau = np.clip(tau, -self.wrench_limits, self.wrench_limits)
        if self._state is None:
            self._pending_tau = (t, tau)
            self._count('command', t, late=False)
            return True
        return self._event(t, 'command', tau)

    def update(self, measurement):
        """
        Fuse one measurement (:mod:`uuv_smc.core.model.measurements`) at its time ``t``.

        Before :meth:`reset` the first valid measurement starts the filter at its time
        (prior covariance; the attitude and rate of an IMU sample, the velocity of a DVL
        sample, the position of a fix or the depth are taken as they are).

        Returns
        -------
        bool
            True if fused (also late, by re-propagation); False if refused, counted in
            :attr:`counters` and :attr:`rejections` under the reason.

        """
        try:
            sensor, t, values = check_measurement(measurement, self.config)
        except Rejected as exc:
            sensor = sensor_of(measurement, default=None)
            if sensor is None:
                raise EstimatorError(str(exc)) from None
            return self._refuse(sensor, exc.reason)
        if self._state is None:
            self._start(sensor, t, values)
        return self._event(t, sensor, values)

    def _start(self, sensor, t, values):
        self.reset(t)
        s = self._state
        if sensor == 'imu':
            s.q = values['q'].copy()
            s.nu[3:] = values['omega']
        elif sensor == 'dvl':
            s.nu[:3] = values['v']
        elif sensor == 'depth':
            s.p[2] = values['z'][0]
        elif sensor == 'position_fix':
            known = np.diag(values['cov']) < self.config.unknown_variance
            s.p[known] = values['p'][known]
        self._base = s.copy()

    # ------------------------------------------------------------------ events
    def _refuse(self, sensor, reason):
        self.counters[sensor]['rejected'] += 1
        self.rejections[sensor][reason] = self.rejections[sensor].get(reason, 0) + 1
        return False

    def _count(self, sensor, t, late):
        self.counters[sensor]['accepted'] += 1
        self.counters[sensor]['late'] += bool(late)
        if self._last[sensor] is None or t > self._last[sensor]:
            self._last[sensor] = t

    def _apply(self, s, kind, payload, forced=None):
        """
        Apply an event to ``s``, already propagated to its time (raises Rejected).

        ``forced`` None: decide from the sensor's run of gated samples; a replay passes
        the decision taken when the event first arrived. Returns that decision.
        """
        if kind == 'command':
            s.tau = payload
            return False
        r, H, R = measurement_rows(kind, payload, s, self.config)
        if r.size == 0:
            raise Rejected('unknown_variance', 'every component is marked unknown')
        if forced is None:
            forced = self._gated_run[kind] >= self.config.gate_max_consecutive
        if forced:
            # Gated gate_max_consecutive times in a row: the filter, not the sensor, is
            # likely wrong. Its covariance of the measured states grows by the squared
            # innovation, so that this measurement is taken nearly as it is.
            s.P = s.P + H.T @ np.diag(r * r) @ H
        kalman_update(s, r, H, R, math.inf if forced else self.config.gate(r.size))
        if self.config.scales_damping:
            # the damping scale's physical range (config.MAX_DAMPING_SCALE)
            np.clip(s.e[:6], -_MAX_LOG_SCALE, _MAX_LOG_SCALE, out=s.e[:6])
        return forced

    def _event(self, t, kind, payload):
        s = self._state
        sensor = kind
        if t < self._base.t:
            return self._refuse(sensor, 'too_old')
        if t - s.t > self.config.max_gap:
            # A gap the filter should not bridge blind: restart there, state kept.
            self.restarts += 1
            keep = s.copy()
            self.reset(t, keep.p, keep.q, keep.nu)
            self._state.d, self._state.b, self._state.e = keep.d, keep.b, keep.e
            self._state.tau, self._state.tau_t = keep.tau, keep.tau_t
            self._base = self._state.copy()
            s = self._state
        key = (t, self._seq)
        self._seq += 1
        late = t < s.t
        if not late:
            trial = s.copy()
            self.predictor.propagate(trial, t)
            if kind == 'command':
                trial.tau_t = t
            try:
                forced = self._apply(trial, kind, payload)
            except Rejected as exc:
                # Refused: the filter stays where it was (a refused measurement, maybe
                # stamped ahead, never moves the filter's time).
                self._note_gate(sensor, exc.reason)
                return self._refuse(sensor, exc.reason)
            self._note_gate(sensor, None)
            self._state = trial
            self._log.append((key, kind, payload, trial.copy(), forced))
            self._count(sensor, t, late=False)
            self._trim()
            return True
        return self._replay(key, kind, payload, sensor)

    def _note_gate(self, sensor, reason):
        if sensor != 'command':
            self._gated_run[sensor] = self._gated_run[sensor] + 1 if reason == 'gated' else 0

    def _replay(self, key, kind, payload, sensor):
        """Insert a late event at its time and process the later events again."""
        keys = [e[0] for e in self._log]
        i = bisect.bisect_right(keys, (key[0], math.inf))
        start = self._log[i - 1][3] if i > 0 else self._base
        s = start.copy()
        self.predictor.propagate(s, key[0])
        if kind == 'command':
            s.tau_t = key[0]
        try:
            forced = self._apply(s, kind, payload)
        except Rejected as exc:
            self._note_gate(sensor, exc.reason)
            return self._refuse(sensor, exc.reason)
        self._note_gate(sensor, None)
        new_log = self._log[:i] + [(key, kind, payload, s.copy(), forced)]
        for k, other, data, _, was_forced in self._log[i:]:
            self.predictor.propagate(s, k[0])
            if other == 'command':
                s.tau_t = k[0]
            try:
                # the gate decision of its arrival (forced or not) is kept
                self._apply(s, other, data, was_forced)
            except Rejected:
                pass  # refused on replay (gated): it was counted when it arrived
            new_log.append((k, other, data, s.copy(), was_forced))
        end_t = self._state.t
        self.predictor.propagate(s, end_t)
        self._log = new_log
        self._state = s
        self._count(sensor, key[0], late=True)
        self._trim()
        return True

    def _trim(self):
        horizon = self._state.t - self.config.history
        drop = 0
        while drop < len(self._log) and self._log[drop][0][0] < horizon:
            drop += 1
        if drop:
            self._base = self._log[drop - 1][3]
            del self._log[:drop]

    # ------------------------------------------------------------------ outputs
    def estimate(self, t):
        """
        Return the :class:`NavState` at ``t``, propagated on a copy: the filter is unchanged.

        ``t`` after the filter time: the filter state predicted to ``t`` (the model with
        the command in force, or constant velocity). ``t`` inside the history: the state
        after the last event at or before ``t``, predicted to ``t``.

        Raises
        ------
        EstimatorError
            Before the filter started, for a non-finite ``t``, a ``t`` before the history
            or more than ``max_gap`` after the filter time.

        """
        if self._state is None:
            raise EstimatorError('estimate: the filter has not started (no reset, no '
                                 'measurement yet)')
        t = float(t)
        if not math.isfinite(t):
            raise EstimatorError('estimate: t is not finite')
        if t >= self._state.t:
            if t - self._state.t > self.config.max_gap:
                raise EstimatorError(
                    f'estimate: t = {t:.3f} s is more than max_gap '
                    f'({self.config.max_gap:g} s) after the last measurement')
            s = self._state.copy()
        elif t >= self._base.t:
            keys = [e[0] for e in self._log]
            i = bisect.bisect_right(keys, (t, math.inf))
            s = (self._log[i - 1][3] if i > 0 else self._base).copy()
        else:
            raise EstimatorError(f'estimate: t = {t:.3f} s is before the history '
                                 f'(from {self._base.t:.3f} s)')
        self.predictor.propagate(s, t)
        return NavState.of(s)

    def sensor_status(self, t):
        """
        Return, per sensor (and ``command``), whether it is live at ``t``.

        Returns
        -------
        dict
            ``sensor -> {'live', 'age', 'last_t', 'accepted', 'late', 'rejected',
            'reasons'}``; ``age`` is ``t`` minus the time described by the newest
            accepted one (None if none), ``live`` means ``age <= timeouts[sensor]``.

        """
        out = {}
        for sensor in SENSORS:
            last = self._last[sensor]
            age = None if last is None else float(t) - last
            out[sensor] = dict(live=age is not None and age <= self.config.timeouts[sensor],
                               age=age, last_t=last, **self.counters[sensor],
                               reasons=dict(self.rejections[sensor]))
        return out

    @property
    def model_aided(self):
        """Return True when a nominal model is configured (MODEL_AIDED is possible)."""
        return self.model is not None


__all__ += ['KINEMATIC', 'MODEL_AIDED']
