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
Files written from an identification: the vehicle file and the controller's bounds.

:func:`vehicle_yaml` writes a vehicle file in the schema of ``config/*.yaml`` (body FRD)
that :func:`uuv_smc.core.model.vehicle_file.load_vehicle` reads unchanged; every value carries a
source tag in its comment: ``[ID]`` identified (with its 95 % interval), ``[FIX]`` given
by the user, ``[PRIOR]`` taken from the prior (with the reason it was not identified).
:func:`uncertainty_bounds` derives the relative bounds of ``smc.rho_mode: bounds``
(docs/theory.md, eq. 5.3) from the intervals, :func:`bounds_yaml` writes them as an
``smc_controller`` parameters file.
"""

import math

import numpy as np

from uuv_smc.core.identification.result import DOFS

__all__ = ['vehicle_yaml', 'bounds_yaml', 'uncertainty_bounds', 'BOUND_FLOOR',
           'DEFAULT_BOUNDS']

#: Smallest relative bound written: the model structure (diagonal inertia and damping)
#: is itself an approximation, whatever the data say.
BOUND_FLOOR = 0.05
#: Bounds of the values that kept the prior (no data): the controller's defaults.
DEFAULT_BOUNDS = {'mass_uncertainty': 0.3, 'damping_uncertainty': 0.5,
                  'restoring_uncertainty': 0.5}


def _num(x):
    """Format a float so that YAML reads it back as a float (6 significant digits)."""
    s = f'{float(x):.6g}'
    mant, e, exp = s.partition('e')
    if '.' not in mant:
        mant += '.0'
    return mant + e + exp


def _list(values):
    return '[' + ', '.join(_num(v) for v in values) + ']'


def _tag(result, name):
    src = result.source[name]
    if src == 'identified':
        return f'{_num(result.values[name])} +- {_num(result.interval(name))} [ID]'
    if src == 'fixed':
        return f'{_num(result.values[name])} [FIX]'
    dof = name.split('.')[-1]
    reason = result.dof_status.get(dof, {}).get('reason', '') or 'interval too wide'
    return f'{_num(result.values[name])} [PRIOR: {reason}]'


def vehicle_yaml(result, prior, name, bags, date, prior_label=None, notes=()):
    """
    Return the text of the identified vehicle file.

    Parameters
    ----------
    result : uuv_smc.core.identification.IdentificationResult
        The identification.
    prior : VehicleParams
        The prior vehicle (rigid-body data, thrusters).
    name : str
        Vehicle name written to the file.
    bags : sequence of str
        Names of the bags the values were identified from.
    date : str
        Date of the identification (ISO 8601).
    prior_label : str, optional
        How to name the prior in the comments (default its source).
    notes : sequence of str
        Further lines for the header (how the applied wrench was obtained, ...).

    Returns
    -------
    str
        YAML text.

    """
    v = result.vehicle
    label = prior_label or prior.source
    fixed_mass = 'mass' in result.fixed
    lines = [
        f'# {name}: vehicle model identified by identify_vehicle on {date}',
        f'# from {", ".join(bags)} (prior: {label}).',
        '# Plain vehicle description file (not a ros__parameters file). SI units, body FRD.',
        '# Source tags: [ID] identified from the bags, value +- 95 % interval;',
        "# [FIX] given with --fix; [PRIOR] the prior's value (the reason it was not",
        '# identified follows).',
    ]
    lines += [f'# {n}' for n in notes]
    lines += [
        f'name: {name}',
        'body_frame: frd',
        f'description: identified by identify_vehicle from {", ".join(bags)}',
        '',
        f'rho: {_num(v.rho)}  # kg/m^3 [PRIOR]',
        f'gravity: {_num(v.gravity)}  # m/s^2 [PRIOR]',
        f'mass: {_num(v.mass)}  # kg [{"FIX" if fixed_mass else "PRIOR"}]',
        f'volume: {_num(v.volume)}  # m^3 from W - B = {_tag(result, "net_weight")} N',
        f'r_g: {_list(v.r_g)}  # m [PRIOR]',
        f'r_b: {_list(v.r_b)}  # m, from W r_g - B r_b (N m): '
        + ', '.join(f'{a} {_tag(result, "restoring_moment." + a)}' for a in 'xyz'),
    ]
    inertia = np.asarray(v.inertia)
    if np.count_nonzero(inertia - np.diag(np.diag(inertia))):
        lines.append('inertia:  # kg m^2 about the CG [PRIOR] (rigid body; the identified '
                     'effective inertia is M_RB + added_mass)')
        lines += [f'  - {_list(row)}' for row in inertia]
    else:
        lines.append(f'inertia: {_list(np.diag(inertia))}  # kg m^2 about the CG [PRIOR] '
                     '(rigid body)')
    for field, key in (('added_mass', 'added_mass'), ('linear_damping', 'linear_damping')):
        mat = np.asarray(getattr(v, field))
        lines.append(f'# {field} per DOF: ' + '; '.join(
            f'{d} {_tag(result, key + "." + d)}' for d in DOFS))
        if field == 'added_mass':
            lines.append('#   effective inertia M_RB + M_A: ' + ', '.join(
                f'{d} {_num(result.effective_inertia[d])}' for d in DOFS))
        if np.count_nonzero(mat - np.diag(np.diag(mat))):
            lines.append(f'# off-diagonal {field} terms: [PRIOR] (not identified)')
            lines.append(f'{field}:')
            lines += [f'  - {_list(row)}' for row in mat]
        else:
            lines.append(f'{field}: {_list(np.diag(mat))}')
    lines.append('# quadratic_damping per DOF: ' + '; '.join(
        f'{d} {_tag(result, "quadratic_damping." + d)}' for d in DOFS))
    lines.append(f'quadratic_damping: {_list(v.quadratic_damping)}')
    if v.thrusters:
        lines += ['', '# Thrusters: [PRIOR] (layout, limits and lag of the prior).',
                  'thrusters:']
        for t in v.thrusters:
            lines.append(
                f'  - {{name: {t.name}, position: {_list(t.position)}, '
                f'direction: {_list(t.direction)}, min_thrust: {_num(t.min_thrust)}, '
                f'max_thrust: {_num(t.max_thrust)}, time_constant: {_num(t.time_constant)}}}')
    return '\n'.join(lines) + '\n'


def uncertainty_bounds(result):
    """
    Return the relative bounds and the disturbance bound for ``smc.rho_mode: bounds``.

    ``mass_uncertainty`` is the largest relative 95 % half-width of an identified
    effective inertia, ``damping_uncertainty`` that of an identified damping force at
    the DOF's RMS speed, ``restoring_uncertainty`` that of the net weight and of the
    roll/pitch restoring moment (capped at 1); each at least :data:`BOUND_FLOOR`, and the
    controller's default where a DOF kept its prior (no data bound it).
    ``disturbance_bound`` is three times the RMS equation residual per DOF (N, N m).

    Returns
    -------
    dict
        ``mass_uncertainty``, ``damping_uncertainty``, ``restoring_uncertainty``
        (floats), ``disturbance_bound`` (list of 6).

    """
    mass, damp = [], []
    for i, d in enumerate(DOFS):
        if result.dof_status[d]['identified']:
            mass.append(result.interval(f'added_mass.{d}') / result.effective_inertia[d])
            damp.append(result.damping_rel[d])
        else:
            mass.append(DEFAULT_BOUNDS['mass_uncertainty'])
            damp.append(DEFAULT_BOUNDS['damping_uncertainty'])
    rest = []
    for name in ('net_weight', 'restoring_moment.z'):
        if result.source[name] == 'identified':
            val = abs(result.values[name])
            rest.append(min(1.0, result.interval(name) / val) if val > 0 else 1.0)
        elif result.source[name] == 'prior':
            rest.append(DEFAULT_BOUNDS['restoring_uncertainty'])

    def bound(xs):
        xs = [x for x in xs if math.isfinite(x)]
        return float(max([BOUND_FLOOR] + xs))
    return {'mass_uncertainty': bound(mass), 'damping_uncertainty': bound(damp),
            'restoring_uncertainty': bound(rest),
            'disturbance_bound': [float(3.0 * r) for r in result.residual_rms]}


def bounds_yaml(result, vehicle_path, bags, date):
    """
    Return the text of the ``smc_controller`` parameters file with the bounds.

    Parameters
    ----------
    result : IdentificationResult
        The identification.
    vehicle_path : str
        Path of the identified vehicle file (written as ``vehicle_config``).
    bags : sequence of str
        Bag names.
    date : str
        Date of the identification.

    Returns
    -------
    str
        A ROS 2 parameters file (``/**:`` key) for ``smc_controller``.

    """
    b = uncertainty_bounds(result)
    return '\n'.join([
        '# smc_controller: nominal model and uncertainty bounds identified by',
        f'# identify_vehicle on {date} from {", ".join(bags)}.',
        '# Give it after the gains file: --params-file <gains>.yaml --params-file <this file>.',
        '# The bounds act with smc.rho_mode: bounds (docs/theory.md, eq. 5.3): relative',
        '# 95 % intervals of the identified values (at least '
        f'{BOUND_FLOOR:g}; the controller default where a DOF',
        '# was not identified), disturbance bound = 3 x the RMS equation residual per DOF.',
        '/**:',
        '  ros__parameters:',
        f'    vehicle_config: {vehicle_path}',
        '    smc:',
        f'      mass_uncertainty: {_num(b["mass_uncertainty"])}',
        f'      damping_uncertainty: {_num(b["damping_uncertainty"])}',
        f'      restoring_uncertainty: {_num(b["restoring_uncertainty"])}',
        f'      disturbance_bound: {_list(b["disturbance_bound"])}  # N, N m',
    ]) + '\n'
