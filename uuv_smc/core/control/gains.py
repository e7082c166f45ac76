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
Gain schemas of the controllers and their validation (one :class:`GainSpec` per gain).

The ROS node declares one parameter ``<type>.<name>`` per spec, the params files list
them, and :func:`validate_gains` checks a (partial) gain dict against them before a
controller applies any (:mod:`uuv_smc.core.control.laws`). ``'inverse_dynamics'`` uses the
``'smc'`` schema. The defaults are the gains tuned for the BlueROV2 Heavy
(docs/theory.md, sec. 8); the SMC gains are per unit acceleration, the PID gains are SI
and vehicle-sized.
"""

from dataclasses import dataclass

import numpy as np

from uuv_smc.core.errors import ControllerConfigError

__all__ = ['GainSpec', 'GAIN_SCHEMAS', 'CONTROLLER_TYPES', 'default_gains',
           'validate_gains', 'schema', 'schema_prefix']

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


def _approach_specs():
    """Return the bounded approach's gains (control/approach.py), alike for every law."""
    return (
        GainSpec('approach_fraction', 0.8, 'float', 0.0, 1.0,
                 'bounded approach (theory section 7): the reference velocity nu_r = nu + s '
                 'is bounded (translation in an ellipsoid, yaw rate alone, roll and pitch '
                 'never) to this fraction of the nominal thrust-limited speeds (velocity_limit '
                 'entries left at 0); 0 = off (-)'),
        GainSpec('velocity_limit', _f6(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 'float6', 0.0, 1000.0,
                 'bound of the reference velocity nu_r per DOF (m/s, rad/s; entries 4-5, roll '
                 'and pitch, unused); 0 = approach_fraction x the thrust-limited speed'),
        GainSpec('braking_fraction', 0.5, 'float', 0.0, 1.0,
                 'braking profile of the bounded approach (theory section 7.2): the error-driven '
                 'reference speed is at most sqrt(2 a |e_p|), a_i = this fraction x the nominal '
                 'thrust-limited deceleration (tau_max_i - |g_i|) / M_ii (added mass included); '
                 'the error-driven yaw rate likewise, at most sqrt(2 a |e_yaw|), a = this '
                 'fraction x tau_max_N / M_66 (theory eq. 7.6); 0 = off (-)'),
        GainSpec('approach_gain', 2.0, 'float', 1.0, 20.0,
                 'tail of a bounded approach (theory eq. 7.4): once the translation has been '
                 'bounded toward a reference at rest, the error-driven reference speed has '
                 "this times the linear law's slope beyond approach_radius (within the "
                 'braking profile) until the error is within approach_radius; 1 = off (-)'),
        GainSpec('approach_radius', 0.05, 'float', 1e-3, 100.0,
                 "radius of the approach tail: where the slope returns to the linear law's and "
                 'the tail ends (m)'),
    )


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
) + _approach_specs()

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
    GainSpec('coriolis_feedforward', False, 'bool', None, None,
             'add the nominal Coriolis and centripetal moments (C_hat(nu) nu) in roll and '
             'pitch: the Munk moment at speed (docs/theory.md sec. 7.2)'),
) + _approach_specs()

#: Gain schemas by controller type (``'inverse_dynamics'`` uses ``'smc'``).
GAIN_SCHEMAS = {
    'smc': {spec.name: spec for spec in _SMC_SPECS},
    'pid': {spec.name: spec for spec in _PID_SPECS},
}


def schema_prefix(controller_type):
    """
    Return the gain schema's name (``'smc'`` or ``'pid'``) of a controller type.

    The sliding mode laws (``smc``, ``inverse_dynamics``) share the ``smc`` gains; it is
    also the prefix of their parameters (``smc.lambda``, ``pid.kp``).
    """
    return 'pid' if controller_type == 'pid' else 'smc'


def schema(controller_type):
    """Return the gain schema of ``controller_type``: name -> :class:`GainSpec`."""
    if controller_type not in CONTROLLER_TYPES:
        raise ControllerConfigError(
            f'controller_type: {controller_type!r} is not one of {CONTROLLER_TYPES}')
    return GAIN_SCHEMAS[schema_prefix(controller_type)]


def default_gains(controller_type):
    """Return the default gains of ``controller_type`` as a dict (float6 as lists)."""
    return {name: (list(spec.default) if spec.kind == 'float6' else spec.default)
            for name, spec in schema(controller_type).items()}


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
    specs = schema(controller_type)
    prefix = schema_prefix(controller_type)
    out = dict(default_gains(controller_type) if base is None else base)
    if gains is None:
        gains = {}
    if not isinstance(gains, dict):
        raise ControllerConfigError(f'gains: expected a dict, got {type(gains).__name__}')
    for name, value in gains.items():
        if name not in specs:
            raise ControllerConfigError(
                f'{prefix}.{name}: unknown gain for controller_type {controller_type!r} '
                f'(known: {", ".join(sorted(specs))})')
        out[name] = _check_value(specs[name], value, prefix)
    return out
