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
The spread of a robustness study: its keys, their distributions and the draw of a case.

A *case* is one draw of the plant and the sea from the nominal vehicle (the spread):
mass, added mass, linear and quadratic damping and inertia each scaled by ``1 + x``,
the net buoyancy ``B - W`` moved by ``x W`` (the displaced volume follows), the centre
of buoyancy moved by ``x`` metres in a random direction, the thruster lag, a current
of random speed and horizontal direction plus a Gauss-Markov part, the odometry noise
(a factor on :data:`~uuv_smc.core.simulation.closed_loop.ROBUSTNESS_NOISE`) and the
control rate. Each spread key draws from its own generator seeded by
``(seed, case, key)`` (common random numbers, see :mod:`uuv_smc.core.simulation.study`).
"""

import math

import numpy as np

from uuv_smc.core.simulation import closed_loop as cl
from uuv_smc.core.simulation.study_limits import check_support
from uuv_smc.core.simulation.study_limits import StudyError
from uuv_smc.core.simulation.study_limits import support as _support

__all__ = ['SPREAD_KEYS', 'DEFAULT_SPREAD', 'parse_spread', 'draw_case',
           'perturb_vehicle', 'case_sea']

#: Spread keys, in drawing order: ``name -> (kind, description)``. ``relative`` keys
#: scale a field by ``1 + x`` and need ``1 + x > 0`` over the whole support.
SPREAD_KEYS = {
    'mass': ('relative', 'rigid-body mass m scaled by 1 + x'),
    'added_mass': ('relative', 'added mass M_A scaled by 1 + x'),
    'linear_damping': ('relative', 'linear damping D_l scaled by 1 + x'),
    'quadratic_damping': ('relative', 'quadratic damping d_q scaled by 1 + x'),
    'inertia': ('relative', 'inertia about the CG scaled by 1 + x'),
    'net_buoyancy': ('fraction', 'B - W moved by x times the weight (volume follows)'),
    'cob_offset': ('length', 'centre of buoyancy moved by x m in a random direction'),
    'thruster_lag': ('time', 'time constant of every thruster (s)'),
    'current_speed': ('speed', 'mean current speed (m/s), random horizontal direction'),
    'current_sigma': ('speed', 'Gauss-Markov current sigma per horizontal axis (m/s)'),
    'current_time_constant': ('time', 'Gauss-Markov current time constant (s)'),
    'noise_scale': ('factor', 'factor on the odometry noise of the robustness scenario'),
    'control_rate': ('rate', 'control and odometry rate (Hz)'),
}
#: The spread of the issue (config/study_spread.yaml ships the same).
DEFAULT_SPREAD = {
    'mass': {'uniform': [-0.3, 0.3]},
    'added_mass': {'uniform': [-0.3, 0.3]},
    'linear_damping': {'uniform': [-0.3, 0.3]},
    'quadratic_damping': {'uniform': [-0.3, 0.3]},
    'inertia': {'uniform': [-0.3, 0.3]},
    'net_buoyancy': {'uniform': [-0.05, 0.05]},
    'cob_offset': {'uniform': [0.0, 0.01]},
    'thruster_lag': {'uniform': [0.03, 0.08]},
    'current_speed': {'uniform': [0.0, 0.5]},
    'current_sigma': {'fixed': 0.03},
    'current_time_constant': {'fixed': 20.0},
    'noise_scale': {'uniform': [0.5, 1.5]},
    'control_rate': {'choice': [20.0, 50.0, 100.0]},
}
_DISTRIBUTIONS = ('uniform', 'normal', 'choice', 'fixed')


def _numbers(value, n, where):
    try:
        arr = [float(v) for v in (value if isinstance(value, (list, tuple)) else [value])]
    except (TypeError, ValueError):
        raise StudyError(f'{where}: expected numbers, got {value!r}') from None
    if (n is not None and len(arr) != n) or not all(map(math.isfinite, arr)) or not arr:
        raise StudyError(f'{where}: expected {n or "some"} finite numbers, got {value!r}')
    return arr


def _parse_dist(name, value):
    where = f'spread {name}'
    if not isinstance(value, dict):
        return {'fixed': _numbers(value, 1, where)[0]}
    kinds = [k for k in value if k in _DISTRIBUTIONS]
    extra = sorted(set(value) - set(_DISTRIBUTIONS) - {'clip'})
    if len(kinds) != 1 or extra:
        raise StudyError(f'{where}: expected one of {", ".join(_DISTRIBUTIONS)} '
                         f'(and clip for normal), got {sorted(value)}')
    kind = kinds[0]
    if kind == 'fixed':
        return {'fixed': _numbers(value[kind], 1, where)[0]}
    if kind == 'choice':
        return {'choice': _numbers(value[kind], None, where)}
    lo, hi = _numbers(value[kind], 2, f'{where} {kind}')
    if kind == 'uniform' and hi < lo:
        raise StudyError(f'{where}: uniform needs low <= high, got [{lo}, {hi}]')
    if kind == 'normal' and hi < 0.0:
        raise StudyError(f'{where}: normal needs [mean, sigma >= 0], got [{lo}, {hi}]')
    out = {kind: [lo, hi]}
    if 'clip' in value:
        if kind != 'normal':
            raise StudyError(f'{where}: clip applies to normal only')
        c = _numbers(value['clip'], 2, f'{where} clip')
        if c[1] < c[0]:
            raise StudyError(f'{where}: clip needs low <= high, got {c}')
        out['clip'] = c
    return out


def parse_spread(spread, nominal=None):
    """
    Validate a spread (``key -> distribution``) and complete it with the defaults.

    A distribution is ``{uniform: [low, high]}``, ``{normal: [mean, sigma], clip: [low,
    high]}``, ``{choice: [v1, v2, ...]}``, ``{fixed: v}`` or a bare number (fixed).
    Keys missing from ``spread`` take :data:`DEFAULT_SPREAD`.

    Parameters
    ----------
    spread : dict or None
        The spread file's ``spread`` mapping.
    nominal : VehicleParams, optional
        The vehicle the cases are drawn from; given, the net buoyancy range is checked
        against a non-positive displaced volume.

    Returns
    -------
    dict
        Every key of :data:`SPREAD_KEYS` to its normalised distribution.

    Raises
    ------
    StudyError
        An unknown key or distribution, a malformed value, or a support that makes a
        mass, inertia, damping, volume, lag, speed, noise or rate invalid.

    """
    if spread is None:
        spread = {}
    if not isinstance(spread, dict):
        raise StudyError(f'spread: expected a mapping of keys to distributions, got '
                         f'{type(spread).__name__}')
    unknown = sorted(set(spread) - set(SPREAD_KEYS))
    if unknown:
        raise StudyError(f'spread: unknown key(s) {", ".join(map(str, unknown))} '
                         f'(known: {", ".join(SPREAD_KEYS)})')
    out = {}
    for name, (kind, _) in SPREAD_KEYS.items():
        dist = _parse_dist(name, spread.get(name, DEFAULT_SPREAD[name]))
        lo, hi = _support(dist)
        if kind == 'relative' and not 1.0 + lo > 0.0:
            raise StudyError(f'spread {name}: the lower end {lo} of the support makes the '
                             f'{name.replace("_", " ")} non-positive (1 + x must stay > 0; '
                             'clip a normal distribution)')
        if kind in ('length', 'time', 'speed', 'factor') and lo < 0.0:
            raise StudyError(f'spread {name}: must be >= 0 over its support, got the lower '
                             f'end {lo}')
        check_support(name, lo, hi)
        if kind == 'fraction' and nominal is not None:
            w_min = nominal.weight * (1.0 + _support(out['mass'])[0])
            if not w_min * (1.0 + lo) + nominal.buoyancy - nominal.weight > 0.0:
                raise StudyError(f'spread {name}: the lower end {lo} makes the displaced '
                                 'volume non-positive')
        out[name] = dist
    return out


def _draw(dist, rng):
    (kind, arg), = ((k, v) for k, v in dist.items() if k != 'clip')
    if kind == 'fixed':
        return float(arg)
    if kind == 'choice':
        return float(arg[int(rng.integers(len(arg)))])
    if kind == 'uniform':
        return float(rng.uniform(arg[0], arg[1]))
    x = float(rng.normal(arg[0], arg[1]))
    if 'clip' in dist:
        x = min(max(x, dist['clip'][0]), dist['clip'][1])
    return x


def draw_case(spread, seed, case):
    """
    Draw the perturbation of one case.

    Parameters
    ----------
    spread : dict
        A :func:`parse_spread` result.
    seed : int
        Study seed.
    case : int
        Case index (>= 0).

    Returns
    -------
    dict
        Each spread key to its value, plus ``cob_direction`` (3,) (unit, body FRD),
        ``current_heading_deg`` (direction the current flows to, from north) and
        ``sim_seed`` (the seed of the run's noise and current).

    """
    values = {}
    for index, name in enumerate(SPREAD_KEYS):
        rng = np.random.default_rng([int(seed), int(case), index])
        values[name] = _draw(spread[name], rng)
        if name == 'cob_offset':
            d = rng.standard_normal(3)
            values['cob_direction'] = (d / np.linalg.norm(d)).tolist()
        elif name == 'current_speed':
            values['current_heading_deg'] = float(rng.uniform(0.0, 360.0))
    sim = np.random.SeedSequence([int(seed), int(case), len(SPREAD_KEYS)])
    values['sim_seed'] = int(sim.generate_state(1)[0])
    return values


def perturb_vehicle(base, values):
    """
    Return the plant of a case: ``base`` with the perturbations of ``values`` applied.

    Raises
    ------
    VehicleConfigError
        If the perturbed vehicle is invalid (a failed case, recorded as such).

    """
    from uuv_smc.core.model.vehicle import Thruster
    mass = base.mass * (1.0 + values['mass'])
    weight = mass * base.gravity
    net = base.buoyancy - base.weight + values['net_buoyancy'] * weight
    volume = (weight + net) / (base.rho * base.gravity)
    r_b = np.asarray(base.r_b) + values['cob_offset'] * np.asarray(values['cob_direction'])
    thrusters = tuple(
        Thruster(t.position, t.direction, t.min_thrust, t.max_thrust,
                 values['thruster_lag'], t.name) for t in base.thrusters)
    return base.replace(
        mass=mass, volume=volume, r_b=r_b,
        inertia=np.asarray(base.inertia) * (1.0 + values['inertia']),
        added_mass=np.asarray(base.added_mass) * (1.0 + values['added_mass']),
        linear_damping=np.asarray(base.linear_damping) * (1.0 + values['linear_damping']),
        quadratic_damping=np.asarray(base.quadratic_damping) * (
            1.0 + values['quadratic_damping']),
        thrusters=thrusters)


def case_sea(values):
    """Return ``(current, noise)`` arguments of :func:`closed_loop.simulate` for a case."""
    heading = math.radians(values['current_heading_deg'])
    speed = values['current_speed']
    sigma = values['current_sigma']
    current = {'mean': (speed * math.cos(heading), speed * math.sin(heading), 0.0),
               'sigma': (sigma, sigma, sigma / 3.0),
               'time_constant': values['current_time_constant']}
    noise = {k: v * values['noise_scale'] for k, v in cl.ROBUSTNESS_NOISE.items()}
    return current, noise
