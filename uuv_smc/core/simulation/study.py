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
Monte Carlo robustness study on the core closed loop: case sampling, runs, statistics.

A *case* is one draw of the plant and the sea from the nominal vehicle (the spread):
mass, added mass, linear and quadratic damping and inertia each scaled by ``1 + x``,
the net buoyancy ``B - W`` moved by ``x W`` (the displaced volume follows), the centre
of buoyancy moved by ``x`` metres in a random direction, the thruster lag, a current
of random speed and horizontal direction plus a Gauss-Markov part, the odometry noise
(a factor on :data:`~uuv_smc.core.simulation.closed_loop.ROBUSTNESS_NOISE`) and the control rate.
A *run* is one case flown by one controller on one scenario
(:func:`~uuv_smc.core.simulation.closed_loop.simulate`). Every controller and scenario flies the
same cases (common random numbers): each spread key draws from its own generator seeded
by ``(seed, case, key)``, and the noise and current of the run are seeded by
``(seed, case)``; so a case gives the same result on any worker, in any order, and
changing the distribution of one key leaves the draws of the others unchanged.

Pure numpy (no ROS); the command line, report and plots are in
:mod:`uuv_smc.tools.study`.
"""

from dataclasses import dataclass
import functools
import math

import numpy as np

from uuv_smc.core.control.builder import build_controller
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.state import DesiredState
from uuv_smc.core.simulation import closed_loop as cl
from uuv_smc.core.simulation.study_limits import check_support
from uuv_smc.core.simulation.study_limits import support as _support

__all__ = [
    'StudyError', 'SPREAD_KEYS', 'DEFAULT_SPREAD', 'SCENARIOS', 'VARIANTS', 'METRICS',
    'parse_spread', 'draw_case', 'perturb_vehicle', 'make_reference', 'StudySpec',
    'run_case', 'simulate_run', 'STUDY_SUBSTEP', 'summarise', 'percentile', 'spearman',
    'goal_checks', 'ratio_breakdown',
]


class StudyError(UuvSmcError):
    """Invalid study input (spread, scenario, controller, case count)."""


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

#: Scenarios: ``name -> (planner pattern, parameters, limits)`` (world NED, start at rest
#: at 2 m depth heading north): the shapes and limits of config/trajectory_helix.yaml and
#: trajectory_lawnmower.yaml at 0.4 and 0.5 m/s (so that a BlueROV2 Heavy can still
#: follow them in most of the spread's currents), and station keeping at the start.
SCENARIOS = {
    'helix': ('helix', {'radius': 4.0, 'pitch': 0.5, 'speed': 0.4},
              {'max_speed': 0.8, 'max_accel': 0.2, 'max_yaw_rate': 0.3,
               'max_yaw_accel': 0.2}),
    'lawnmower': ('lawnmower', {'rows': 4, 'row_length': 20.0, 'row_spacing': 5.0,
                                'turn_radius': 2.5, 'side': 'left'},
                  {'max_speed': 0.5, 'max_accel': 0.2, 'max_yaw_rate': 0.4,
                   'max_yaw_accel': 0.3}),
    'station': ('hold', {}, {}),
}

#: Controller variants: ``name -> (controller_type, smc gain overrides)``. The
#: ablation variants keep the parameter file's surface bandwidths, reaching gains and
#: boundary layer; the unit-vector ones get ``rho = sta_k1 sqrt(boundary_layer)``, the
#: super-twisting proportional term at the edge of the layer (when the file's ``rho``
#: is zero), so that each variant changes one part of the law.
VARIANTS = {
    'smc': ('smc', {}),
    'inverse_dynamics': ('inverse_dynamics', {}),
    'pid': ('pid', {}),
    'plain': ('smc', {'surface': 'plain', 'robust_term': 'unit_vector'}),
    'integral': ('smc', {'surface': 'integral', 'robust_term': 'unit_vector'}),
    'adaptive': ('smc', {'surface': 'integral', 'robust_term': 'unit_vector',
                         'adaptive': True}),
    'super_twisting': ('smc', {'surface': 'integral', 'robust_term': 'super_twisting'}),
}

#: ``smc.*`` gains of the robust term only (``inverse_dynamics`` does not use them).
ROBUST_TERM_GAINS = ('robust_term', 'rho', 'adaptive', 'adapt_rate', 'adapt_leakage',
                     'adapt_max', 'sta_k1', 'sta_k2', 'sta_v_limit', 'rho_mode',
                     'mass_uncertainty', 'damping_uncertainty', 'restoring_uncertainty',
                     'disturbance_bound', 'start_estimate')

#: Per-run metrics (steady phase ``t >= settle`` unless prefixed ``transient_``).
METRICS = ('position_rmse_m', 'position_max_m', 'attitude_rmse_deg', 'attitude_max_deg',
           'effort_force_rms_n', 'effort_moment_rms_nm', 'chattering_mean',
           'saturation_fraction', 'transient_position_rmse_m', 'transient_position_max_m',
           'transient_chattering_mean')

#: Default RK4 substep of the study's plants (s): four times the plant node's
#: :data:`~uuv_smc.core.model.plant.DEFAULT_SUBSTEP` (chosen there for 1e-6 m of position
#: accuracy), which makes the study 1.6-1.9x faster. Against 2.5 ms, on the BlueROV2 Heavy
#: helix (20 s, smc and pid), the position RMSE and max error move by at most 4e-5
#: relative and the chattering and attitude error by at most 4.3e-4 relative in the
#: coarsest corner of the spread (20 Hz control, 30 ms thruster lag); 4e-6 at 50 Hz.
#: That is far below what 500 cases resolve (``test_study.py`` checks 1e-3).
STUDY_SUBSTEP = 0.01

#: A run whose position error exceeds this (m) or whose state is not finite diverged.
DIVERGED_M = 10.0
#: A case is thrust-saturated when its reference needs more thrust than the thrusters
#: give (:func:`demand_saturation`) this fraction of the steady phase.
SATURATED_FRACTION = 0.01


# -- spread ------------------------------------------------------------------------------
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


# -- references --------------------------------------------------------------------------
class _SampledReference:
    """A plan sampled once on the control grid (``sample(k dt)`` is a lookup)."""

    def __init__(self, samples, dt, n, duration):
        self._dt = dt
        self._n = n
        self._out = samples
        self.duration = duration

    def sample(self, t):
        k = min(max(int(round(t / self._dt)), 0), self._n)
        o = self._out
        return DesiredState(p=o['p'][k], q=o['q'][k], v=o['v'][k], w=o['w'][k],
                            a=o['a'][k], alpha=o['alpha'][k])


START = DesiredState.hold((0.0, 0.0, 2.0), (1.0, 0.0, 0.0, 0.0))


@functools.lru_cache(maxsize=32)
def _sampled_plan(scenario, duration, control_rate):
    from uuv_smc.core.trajectory import plan_trajectory
    pattern, params, limits = SCENARIOS[scenario]
    plan = plan_trajectory(pattern, dict(params), START, dict(limits) or None)
    n = int(round(duration * control_rate))
    samples = plan.sample_many(np.arange(n + 1) * (1.0 / control_rate))
    for arr in samples.values():
        if isinstance(arr, np.ndarray):
            arr.flags.writeable = False     # shared by every run of the worker
    return samples, n, plan.duration


def make_reference(scenario, duration, control_rate):
    """
    Return the reference of ``scenario`` sampled every ``1 / control_rate`` s.

    The samples are computed once per worker process and ``(scenario, duration,
    control_rate)`` and shared read-only by the runs (the plan is deterministic).

    Raises
    ------
    StudyError
        An unknown scenario.

    """
    if scenario not in SCENARIOS:
        raise StudyError(f'unknown scenario {scenario!r} (known: {", ".join(SCENARIOS)})')
    samples, n, plan_duration = _sampled_plan(scenario, float(duration), float(control_rate))
    return _SampledReference(samples, 1.0 / control_rate, n, plan_duration)


# -- controllers -------------------------------------------------------------------------
def variant_params(flat, variant):
    """
    Return the flat controller parameters of ``variant`` from a parameter file's.

    Only the gains the variant uses are kept (``pid.*`` for ``pid``, ``smc.*`` for the
    others, without the robust term's for ``inverse_dynamics``), so that a variant's
    parameters identify its runs.

    Parameters
    ----------
    flat : dict
        ``smc_controller`` parameters (dotted names, as in the params file).
    variant : str
        A name of :data:`VARIANTS`.

    Raises
    ------
    StudyError
        An unknown variant.

    """
    if variant not in VARIANTS:
        raise StudyError(f'unknown controller {variant!r} (known: {", ".join(VARIANTS)})')
    ctype, overrides = VARIANTS[variant]
    other = 'smc.' if ctype == 'pid' else 'pid.'
    out = {k: v for k, v in flat.items() if not k.startswith(other)
           and not (ctype == 'inverse_dynamics' and k[4:] in ROBUST_TERM_GAINS)}
    out['controller_type'] = ctype
    for name, value in overrides.items():
        out['smc.' + name] = value
    if overrides.get('robust_term') == 'unit_vector' and not any(out.get('smc.rho') or []):
        from uuv_smc.core.control.laws import default_gains
        g = dict(default_gains('smc'))
        g.update({k[4:]: v for k, v in flat.items() if k.startswith('smc.')})
        out['smc.rho'] = [round(k1 * math.sqrt(eps), 4)
                          for k1, eps in zip(g['sta_k1'], g['boundary_layer'])]
    return out


# -- runs --------------------------------------------------------------------------------
@dataclass(frozen=True)
class StudySpec:
    """
    Everything a worker needs to run cases (picklable; no open files).

    Attributes
    ----------
    plant_base : VehicleParams
        The vehicle the plants are drawn from.
    controllers : tuple of (str, dict)
        ``(name, flat controller parameters)`` for every controller flown.
    scenarios : tuple of str
        Scenario names (:data:`SCENARIOS`).
    spread : dict
        A :func:`parse_spread` result.
    seed : int
        Study seed.
    duration : float
        Simulated time per run (s).
    settle : float
        End of the start-up transient (s); steady metrics are taken after it.
    uncertainty : bool
        Also record ``eta_p95`` (:func:`uncertainty_p95`) and ``ultimate_bound_m``
        (:func:`ultimate_bound`) per run (the trade-off curves).
    substep : float
        The plants' RK4 substep (s), at most a third of the case's thruster lag
        (:data:`STUDY_SUBSTEP` by default).

    """

    plant_base: object
    controllers: tuple
    scenarios: tuple
    spread: dict
    seed: int = 0
    duration: float = 60.0
    settle: float = 10.0
    uncertainty: bool = False
    substep: float = STUDY_SUBSTEP


def _slice(out, mask):
    return {k: (v[mask] if isinstance(v, np.ndarray) and v.shape[:1] == mask.shape else v)
            for k, v in out.items()}


def thrust_saturation(out, plant):
    """
    Return the per-step flags of thrust saturation of a run (N,) bool.

    A step is saturated when the controller clipped its wrench or the plant's allocation
    of the commanded wrench asks a thruster for more than its limit.
    """
    sat = np.asarray(out['saturated'], dtype=bool).copy()
    if plant.thrusters:
        from uuv_smc.core.model.thrusters import ThrusterAllocator
        alloc = ThrusterAllocator(plant.thrusters)
        f = out['tau'] @ np.asarray(alloc.T_pinv).T
        sat |= np.any((f > alloc.f_max * (1.0 + 1e-9)) | (f < alloc.f_min * (1.0 + 1e-9)),
                      axis=1)
    return sat


def demand_saturation(plant, reference, values, duration, settle, step=0.1):
    """
    Return the fraction of the steady phase in which the reference needs more thrust.

    The feedforward wrench of the case's plant along the reference in the mean current,
    ``tau_ff = M nu_dot_d + C(nu_d) nu_d + D(nu_r) nu_r + g(q_d)`` (Fossen eq. 6.3, with
    ``nu_d = [R_d^T v_d; R_d^T w_d]``, ``nu_dot_d = [R_d^T a_d - w_d^b x v_d^b; R_d^T
    alpha_d]`` and ``nu_r`` relative to the water), allocated by the pseudo-inverse, is
    compared with the thrust limits every ``step`` seconds. A case the thrusters cannot
    follow even without disturbance and error is the vehicle's limit, not the law's.
    """
    if not plant.thrusters:
        return 0.0
    from uuv_smc.core.geometry.rotations import quat_to_rotmat
    from uuv_smc.core.model.dynamics import VehicleModel
    from uuv_smc.core.model.thrusters import ThrusterAllocator
    model = VehicleModel(plant)
    alloc = ThrusterAllocator(plant.thrusters)
    current = np.asarray(case_sea(values)[0]['mean'], dtype=float)
    ts = np.arange(settle, duration, step)
    over = 0
    for t in ts:
        d = reference.sample(t)
        Rt = quat_to_rotmat(d.q).T
        v, w = Rt @ d.v, Rt @ d.w
        nu = np.concatenate((v, w))
        nu_dot = np.concatenate((Rt @ d.a - np.cross(w, v), Rt @ d.alpha))
        nu_r = model.relative_velocity(d.q, nu, current)
        tau = model.M @ nu_dot + model.forces(d.q, nu, nu_r)
        f = alloc.T_pinv @ tau
        over += bool(np.any((f > alloc.f_max) | (f < alloc.f_min)))
    return over / max(1, len(ts))


def uncertainty_p95(out, nominal, settle, rate=10.0):
    """
    Return the 95th percentile of ``|eta_unc|`` per DOF along a run (theory eq. 3.5).

    ``eta_unc = M_hat^-1 (tau - C_hat nu - D_hat nu - g_hat) - nu_dot``: what the nominal
    model fails to predict of the true acceleration (model error, current, thruster lag),
    from the true states of the run (``nu_dot`` by differences over one control period),
    sampled at ``rate`` Hz in the steady phase (m/s^2, rad/s^2).
    """
    from uuv_smc.core.model.dynamics import VehicleModel
    model = VehicleModel(nominal)
    t = out['t']
    dt = t[1] - t[0]
    stride = max(1, int(round(1.0 / (rate * dt))))
    idx = [k for k in range(0, len(t) - 1, stride) if t[k] >= settle]
    eta = np.empty((len(idx), 6))
    for j, k in enumerate(idx):
        acc = model.M_inv @ (out['tau'][k] - model.forces(out['q'][k], out['nu'][k]))
        eta[j] = acc - (out['nu'][k + 1] - out['nu'][k]) / dt
    return np.percentile(np.abs(eta), 95, axis=0).tolist()


def ultimate_bound(flat, eta):
    """
    Return the theory's ultimate bound of the position error (m) for a first-order law.

    Inside the boundary layer the unit-vector and saturation terms are linear, so (theory
    sec. 5) ``|s_i| <= eta_i / (K_i + rho_i / eps_i)``; the surface then bounds the pose
    error: ``|e_i| <= |s_i| / lambda_i`` (plain) or ``|e_i| <= 2 |s_i| / (e lambda_i)``
    (integral surface: the L1 norm of the impulse response of ``p / (p + lambda)^2``).
    The bound is the norm of the three translational ones; ``nan`` for super-twisting.
    """
    from uuv_smc.core.control.laws import validate_gains
    g = validate_gains('smc', {k[4:]: v for k, v in flat.items() if k.startswith('smc.')})
    if flat.get('controller_type') != 'smc' or g['robust_term'] == 'super_twisting':
        return math.nan
    c = 1.0 if g['surface'] == 'plain' else 2.0 / math.e
    b = [c * eta[i] / (g['lambda'][i] * (g['k'][i] + g['rho'][i] / g['boundary_layer'][i]))
         for i in range(3)]
    return math.sqrt(sum(x * x for x in b))


def _run_metrics(out, sat, settle):
    t = out['t']
    steady = t >= settle
    early = ~steady
    m = cl.metrics(_slice(out, steady), 0.0)
    ep = np.linalg.norm(out['p_d'] - out['p'], axis=1)
    tau = out['tau'][steady]
    rec = {
        'position_rmse_m': m['position_rmse_m'], 'position_max_m': m['position_max_m'],
        'attitude_rmse_deg': m['attitude_rmse_deg'],
        'attitude_max_deg': m['attitude_max_deg'],
        'effort_force_rms_n': float(np.sqrt(np.mean(np.sum(tau[:, :3] ** 2, axis=1)))),
        'effort_moment_rms_nm': float(np.sqrt(np.mean(np.sum(tau[:, 3:] ** 2, axis=1)))),
        'chattering_mean': m['chattering_mean'],
        'saturation_fraction': float(np.mean(sat[steady])),
    }
    if early.sum() > 1:
        rec['transient_position_rmse_m'] = float(np.sqrt(np.mean(ep[early] ** 2)))
        rec['transient_position_max_m'] = float(np.max(ep[early]))
        rec['transient_chattering_mean'] = cl.chattering_index(out['tau'][early])
    else:
        rec.update(transient_position_rmse_m=0.0, transient_position_max_m=0.0,
                   transient_chattering_mean=0.0)
    return rec, float(np.max(ep))


def simulate_run(spec, case, scenario, flat, values=None):
    """
    Fly one run and return ``(values, plant, result)`` (the time histories of simulate).

    Raises
    ------
    ValueError, FloatingPointError, OverflowError
        Whatever the plant or controller raise (a failed run).

    """
    if values is None:
        values = draw_case(spec.spread, spec.seed, case)
    plant = perturb_vehicle(spec.plant_base, values)
    current, noise = case_sea(values)
    rate = values['control_rate']
    built = build_controller(flat)
    ref = make_reference(scenario, spec.duration, rate)
    lag = values['thruster_lag']
    substep = min(spec.substep, lag / 3.0) if lag > 0.0 else spec.substep
    with np.errstate(over='raise', invalid='raise'):
        out = cl.simulate(plant, built.vehicle, None, None, ref, spec.duration,
                          control_rate=rate, current=current, noise=noise,
                          seed=values['sim_seed'], controller=built.controller,
                          substep=substep)
    return values, plant, out


def _perturbation_record(values):
    return {k: values[k] for k in (*SPREAD_KEYS, 'current_heading_deg')}


def run_case(spec, case):
    """
    Run every scenario and controller of ``spec`` on case ``case``.

    Returns
    -------
    list of dict
        One record per run (scenario-major, in ``spec`` order): ``case``, ``scenario``,
        ``controller``, ``status`` (``'ok'`` or ``'failed'``), ``reason``,
        ``demand_saturation`` (:func:`demand_saturation`, the same for every controller),
        ``saturated`` (it exceeds :data:`SATURATED_FRACTION`: the case is beyond the
        vehicle), the perturbation (``params``) and the :data:`METRICS` (``None`` when
        failed; ``saturation_fraction`` is the controller's own time at a limit).

    """
    values = draw_case(spec.spread, spec.seed, case)
    params = _perturbation_record(values)
    records = []
    for scenario in spec.scenarios:
        try:
            demand = demand_saturation(perturb_vehicle(spec.plant_base, values),
                                       make_reference(scenario, spec.duration, 10.0),
                                       values, spec.duration, spec.settle)
        except ValueError:
            demand = 0.0
        for name, flat in spec.controllers:
            rec = {'case': int(case), 'scenario': scenario, 'controller': name,
                   'status': 'ok', 'reason': '', 'params': params,
                   'demand_saturation': demand, 'saturated': demand > SATURATED_FRACTION}
            try:
                _, plant, out = simulate_run(spec, case, scenario, flat, values)
                sat = thrust_saturation(out, plant)
                metrics, worst = _run_metrics(out, sat, spec.settle)
                finite = all(math.isfinite(v) for v in metrics.values())
                if not finite or not worst <= DIVERGED_M:
                    raise FloatingPointError(
                        f'diverged: position error {worst:.3g} m > {DIVERGED_M:g} m'
                        if finite else 'diverged: the plant state became non-finite')
                rec.update(metrics)
                if spec.uncertainty:
                    eta = uncertainty_p95(out, build_controller(flat).vehicle, spec.settle)
                    rec['eta_p95'] = eta
                    rec['ultimate_bound_m'] = ultimate_bound(flat, eta)
            except (ValueError, FloatingPointError, OverflowError, ArithmeticError) as exc:
                rec['status'] = 'failed'
                rec['reason'] = f'{type(exc).__name__}: {exc}'.splitlines()[0][:200]
                rec.update(dict.fromkeys(METRICS))
            records.append(rec)
    return records


# -- statistics --------------------------------------------------------------------------
def percentile(values, q):
    """
    Return the nearest-rank percentile ``q`` (``inf`` counts, so failures stay in).

    ``None`` (a failed run) is taken as ``+inf``; an empty list gives ``nan``.
    """
    vals = sorted(math.inf if v is None else float(v) for v in values)
    if not vals:
        return math.nan
    k = max(0, min(len(vals) - 1, math.ceil(q / 100.0 * len(vals)) - 1))
    return vals[k]


def _ranks(x):
    order = np.argsort(x, kind='stable')
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    # average ties
    xs = np.asarray(x)[order]
    i = 0
    while i < len(xs):
        j = i
        while j + 1 < len(xs) and xs[j + 1] == xs[i]:
            j += 1
        r[order[i:j + 1]] = 0.5 * (i + j)
        i = j + 1
    return r


def spearman(x, y):
    """Return Spearman's rank correlation of ``x`` and ``y`` (``nan`` if one is constant)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if len(x) < 3 or np.ptp(x) == 0.0 or np.ptp(y) == 0.0:
        return math.nan
    rx, ry = _ranks(x), _ranks(y)
    return float(np.corrcoef(rx, ry)[0, 1])


def _stats(records, key):
    vals = [r[key] for r in records]
    return {'median': percentile(vals, 50), 'p95': percentile(vals, 95),
            'worst': percentile(vals, 100)}


def _within(records, limit):
    ok = sum(1 for r in records if r['status'] == 'ok' and r['position_max_m'] <= limit)
    return ok / max(1, len(records))


def summarise(records, within_m=0.1):
    """
    Return the statistics of a study per scenario and controller.

    For every metric: ``median``, ``p95`` and ``worst`` (nearest rank, failed runs
    count as ``inf``), over all cases and over the cases that are not thrust-saturated
    (``followable``); the counts of runs, failures and saturated runs; the fraction of
    runs within ``within_m`` max position error; and the rank correlation of the
    steady position RMSE with every perturbed parameter (``sensitivity``).
    """
    groups = {}
    for r in records:
        groups.setdefault(r['scenario'], {}).setdefault(r['controller'], []).append(r)
    out = {}
    for scenario, by_ctrl in groups.items():
        out[scenario] = {}
        for ctrl, recs in by_ctrl.items():
            follow = [r for r in recs if not r['saturated'] and r['status'] == 'ok'] + \
                [r for r in recs if r['status'] != 'ok']
            ok = [r for r in recs if r['status'] == 'ok']
            entry = {
                'runs': len(recs), 'failed': len(recs) - len(ok),
                'saturated': sum(1 for r in recs if r['saturated']),
                'within_fraction': _within(recs, within_m),
                'within_fraction_followable': _within(follow, within_m),
                'all': {k: _stats(recs, k) for k in METRICS},
                'followable': {k: _stats(follow, k) for k in METRICS},
                'sensitivity': {},
            }
            y = [r['position_rmse_m'] for r in ok]
            for key in SPREAD_KEYS:
                rho = spearman([r['params'][key] for r in ok], y)
                if math.isfinite(rho):
                    entry['sensitivity'][key] = rho
            out[scenario][ctrl] = entry
    return out


def _cases_of(records, scenario, ctrl):
    return {r['case']: r for r in records
            if r['scenario'] == scenario and r['controller'] == ctrl}


def ratio_breakdown(records, scenario, num, den, metric='position_rmse_m'):
    """
    Explain the ratio of two controllers' ``metric`` over the cases both flew.

    The perturbation whose rank correlation with the per-case ratio ``num / den`` is the
    largest in magnitude is the *cause*; the cases are then grouped by it (each value of
    a parameter with at most four distinct values, terciles otherwise) and the medians
    of both controllers are given per group: where the goal holds and where it does not.

    Returns
    -------
    dict or None
        ``metric``, ``cause``, ``rho`` (its rank correlation with the ratio) and
        ``groups``: a list
        of ``dict(label, cases, num, den)`` (medians of ``metric``); ``None`` when fewer
        than three cases were flown by both without failure.

    """
    a = _cases_of(records, scenario, num)
    b = _cases_of(records, scenario, den)
    common = [c for c in sorted(a) if c in b and a[c]['status'] == b[c]['status'] == 'ok'
              and b[c][metric] > 0.0]
    if len(common) < 3:
        return None
    ratio = [a[c][metric] / b[c][metric] for c in common]
    rhos = {}
    for key in SPREAD_KEYS:
        rho = spearman([a[c]['params'][key] for c in common], ratio)
        if math.isfinite(rho):
            rhos[key] = rho
    if not rhos:
        return None
    cause = max(rhos, key=lambda k: abs(rhos[k]))
    x = np.array([a[c]['params'][cause] for c in common])
    values = np.unique(x)
    if len(values) <= 4:
        groups = [(f'{v:g}', x == v) for v in values]
    else:
        t1, t2 = np.quantile(x, [1.0 / 3.0, 2.0 / 3.0])
        groups = [(f'<= {t1:.3g}', x <= t1), (f'{t1:.3g} - {t2:.3g}', (x > t1) & (x <= t2)),
                  (f'> {t2:.3g}', x > t2)]
    out = []
    for label, mask in groups:
        idx = np.flatnonzero(mask)
        out.append({'label': label, 'cases': int(len(idx)),
                    'num': percentile([a[common[i]][metric] for i in idx], 50),
                    'den': percentile([b[common[i]][metric] for i in idx], 50)})
    return {'metric': metric, 'cause': cause, 'rho': rhos[cause], 'groups': out}


def goal_checks(records, summary):
    """
    Evaluate the goals of the study (issue 10) where their controllers were flown.

    Returns
    -------
    list of dict
        ``goal``, ``scenario``, ``value``, ``target``, ``met`` (bool), ``cause`` (for a
        comparison with another controller, the perturbation that best explains the
        per-case ratio, :func:`ratio_breakdown`; otherwise the one whose rank
        correlation with the smc error is largest) and, for comparisons, ``breakdown``
        (the :func:`ratio_breakdown` result or ``None``).

    """
    checks = []
    for scenario, by_ctrl in summary.items():
        if 'smc' not in by_ctrl:
            continue
        smc = by_ctrl['smc']
        sens = smc['sensitivity']
        cause = max(sens, key=lambda k: abs(sens[k])) if sens else ''
        med = smc['all']['position_rmse_m']['median']
        if 'pid' in by_ctrl:
            pid = by_ctrl['pid']['all']['position_rmse_m']['median']
            bd = ratio_breakdown(records, scenario, 'smc', 'pid')
            checks.append({'goal': 'smc median RMSE <= 0.5 x pid', 'scenario': scenario,
                           'value': med, 'target': 0.5 * pid, 'met': med <= 0.5 * pid,
                           'cause': bd['cause'] if bd else cause, 'breakdown': bd})
            a = _cases_of(records, scenario, 'smc')
            b = _cases_of(records, scenario, 'pid')
            common = [c for c in a if c in b and a[c]['status'] == b[c]['status'] == 'ok']
            cs = percentile([a[c]['chattering_mean'] for c in common], 50)
            cp = percentile([b[c]['chattering_mean'] for c in common], 50)
            ratio = cs / cp if cp > 0 else math.inf
            bd = ratio_breakdown(records, scenario, 'smc', 'pid', 'chattering_mean')
            checks.append({'goal': 'smc chattering <= 1.5 x pid (medians, same cases)',
                           'scenario': scenario, 'value': ratio, 'target': 1.5,
                           'met': ratio <= 1.5, 'cause': bd['cause'] if bd else '',
                           'breakdown': bd})
        if 'inverse_dynamics' in by_ctrl:
            inv = by_ctrl['inverse_dynamics']['all']['position_rmse_m']['median']
            bd = ratio_breakdown(records, scenario, 'smc', 'inverse_dynamics')
            checks.append({'goal': 'smc median RMSE < inverse_dynamics', 'scenario': scenario,
                           'value': med, 'target': inv, 'met': med < inv,
                           'cause': bd['cause'] if bd else cause, 'breakdown': bd})
        if scenario == 'helix':
            p95 = smc['followable']['position_max_m']['p95']
            checks.append({'goal': 'smc p95 max error < 0.15 m (followable cases)',
                           'scenario': scenario, 'value': p95, 'target': 0.15,
                           'met': p95 < 0.15, 'cause': cause})
    return checks
