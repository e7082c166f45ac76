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
The search space of ``uuv_smc_tune``: a few physical coordinates per controller.

Instead of the forty numbers of a gains file, a controller is tuned along a handful of
physical quantities per block (translation ``X, Y, Z`` and rotation ``K, M, N``), each
searched in log space (so that a step is a factor, whatever the vehicle's size):

``smc`` (and its variants; docs/theory.md sec. 3-6)
    ``lambda`` the surface bandwidth (1/s) and ``k_ratio`` = K / lambda per block; the
    boundary layer (one factor on all six, its value shown in m/s); the super-twisting
    term as ``sta_L`` = k1^2 per block (the Lipschitz-like constant the STA gains scale
    with: k1 ~ sqrt(L), k2 ~ L, Moreno and Osorio 2012) and ``sta_k2_ratio`` = k2 / k1^2;
    or, for a unit-vector or saturation term, ``rho`` per block. ``inverse_dynamics``
    has the surface coordinates only.
``pid``
    the closed-loop bandwidth ``omega`` (rad/s) and damping ratio ``zeta`` per block, and
    ``integral_ratio`` = ki / (kp omega), mapped through the nominal inertia ``m`` (rigid
    body plus added mass, per DOF): kp = m omega^2, kd = 2 zeta m omega, ki = kp omega r.

A coordinate moves the gains it drives as a power law around BASE's gains: gain =
base x (value / base value)^power (lambda drives k with power 1, since K = ratio x
lambda; omega drives kp, kd, ki with powers 2, 1, 3). So the per-DOF shape of BASE's
gains is kept, BASE itself is the point ``x0``, and :meth:`GainSpace.encode` inverts
:meth:`GainSpace.decode` by least squares. The box is BASE x [1/8, 8] per coordinate;
the decoded gains are rounded to four significant digits (the gains evaluated are the
gains written) and clipped into their :data:`~uuv_smc.core.control.gains.GAIN_SCHEMAS`
ranges.
"""

import math

import numpy as np

from uuv_smc.core.control.gains import GAIN_SCHEMAS
from uuv_smc.core.control.gains import schema_prefix
from uuv_smc.core.control.gains import validate_gains
from uuv_smc.core.simulation.study import variant_params
from uuv_smc.core.simulation.study import VARIANTS
from uuv_smc.core.simulation.study_limits import StudyError

__all__ = ['GainSpace', 'BOX_FACTOR', 'SIGNIFICANT', 'gain_section', 'round_sig']

#: Half-width of the search box, as a factor on BASE's value of every coordinate.
BOX_FACTOR = 8.0
#: Significant digits of a tuned gain (what the params file holds).
SIGNIFICANT = 4
_LIN = (0, 1, 2)
_ROT = (3, 4, 5)
_BLOCKS = (('translation', _LIN), ('rotation', _ROT))


def round_sig(value, digits=SIGNIFICANT):
    """Return ``value`` rounded to ``digits`` significant digits (0 stays 0)."""
    if value == 0.0 or not math.isfinite(value):
        return float(value)
    return float(round(value, digits - 1 - int(math.floor(math.log10(abs(value))))))


def _geomean(values):
    vals = [v for v in values if v > 0.0]
    return math.exp(sum(map(math.log, vals)) / len(vals)) if vals else 0.0


def gain_section(variant):
    """Return ``'smc'`` or ``'pid'``: the gains section of the params file ``variant`` tunes."""
    if variant not in VARIANTS:
        raise StudyError(f'unknown controller {variant!r} (known: {", ".join(VARIANTS)})')
    return schema_prefix(VARIANTS[variant][0])


def _inertia(nominal):
    from uuv_smc.core.model.dynamics import VehicleModel
    return np.diag(np.asarray(VehicleModel(nominal).M, dtype=float)).copy()


class GainSpace:
    """
    The physical coordinates of one controller variant around BASE's gains.

    Parameters
    ----------
    flat : dict
        BASE's ``smc_controller`` parameters (dotted names).
    variant : str
        A name of :data:`~uuv_smc.core.simulation.study.VARIANTS`.
    nominal : VehicleParams
        The controller's nominal vehicle (its inertia scales the PID coordinates).

    Attributes
    ----------
    names : tuple of str
        Coordinate names.
    units : tuple of str
        Their units.
    x0, lower, upper : ndarray
        BASE's point and the box (natural log of the coordinate values).

    """

    def __init__(self, flat, variant, nominal):
        self.variant = variant
        self.section = gain_section(variant)
        self.base_flat = variant_params(flat, variant)
        ctype = self.base_flat['controller_type']
        prefix = self.section + '.'
        self.base = validate_gains(ctype, {k[len(prefix):]: v for k, v in self.base_flat.items()
                                           if k.startswith(prefix)})
        coords = self._pid(nominal) if self.section == 'pid' else self._smc(ctype)
        # drop the coordinates that drive only zero gains (nothing to scale)
        coords = [c for c in coords if any(self.base[g][i] > 0.0 for g, i, _ in c[3])]
        if not coords:
            raise StudyError(f'controller {variant}: no non-zero gain to tune')
        self.names = tuple(c[0] for c in coords)
        self.units = tuple(c[1] for c in coords)
        self.x0 = np.array([math.log(c[2]) for c in coords])
        half = math.log(BOX_FACTOR)
        self.lower = self.x0 - half
        self.upper = self.x0 + half
        # the entries (gain, dof) driven and the power matrix P: log(g / g0) = P (x - x0)
        self.entries = sorted({(g, i) for c in coords for g, i, _ in c[3]
                               if self.base[g][i] > 0.0})
        row = {e: r for r, e in enumerate(self.entries)}
        self.P = np.zeros((len(self.entries), len(coords)))
        for j, c in enumerate(coords):
            for g, i, power in c[3]:
                if (g, i) in row:
                    self.P[row[(g, i)], j] += power

    # -- the coordinates: (name, unit, BASE value, [(gain, dof, power), ...]) --------------
    def _smc(self, ctype):
        g = self.base
        out = []
        for block, dofs in _BLOCKS:
            unit = '1/s'
            out.append((f'lambda_{block}', unit, _geomean(g['lambda'][i] for i in dofs),
                        [('lambda', i, 1.0) for i in dofs] + [('k', i, 1.0) for i in dofs]))
            ratio = _geomean(g['k'][i] / g['lambda'][i] for i in dofs)
            out.append((f'k_ratio_{block}', '-', ratio, [('k', i, 1.0) for i in dofs]))
        out.append(('boundary_layer', 'm/s', _geomean(g['boundary_layer'][i] for i in _LIN)
                    or _geomean(g['boundary_layer']),
                    [('boundary_layer', i, 1.0) for i in range(6)]))
        if ctype == 'inverse_dynamics':
            return out
        if g['robust_term'] == 'super_twisting':
            for block, dofs in _BLOCKS:
                unit = 'm/s^3' if block == 'translation' else 'rad/s^3'
                out.append((f'sta_L_{block}', unit,
                            _geomean(g['sta_k1'][i] for i in dofs) ** 2,
                            [('sta_k1', i, 0.5) for i in dofs]
                            + [('sta_k2', i, 1.0) for i in dofs]))
            out.append(('sta_k2_ratio', '-',
                        _geomean(g['sta_k2'][i] / g['sta_k1'][i] ** 2 for i in range(6)
                                 if g['sta_k1'][i] > 0.0),
                        [('sta_k2', i, 1.0) for i in range(6)]))
        else:
            for block, dofs in _BLOCKS:
                unit = 'm/s^2' if block == 'translation' else 'rad/s^2'
                out.append((f'rho_{block}', unit, _geomean(g['rho'][i] for i in dofs),
                            [('rho', i, 1.0) for i in dofs]))
        return out

    def _pid(self, nominal):
        g = self.base
        m = _inertia(nominal)
        omega = [math.sqrt(g['kp'][i] / m[i]) if g['kp'][i] > 0.0 else 0.0 for i in range(6)]
        out = []
        for block, dofs in _BLOCKS:
            out.append((f'omega_{block}', 'rad/s', _geomean(omega[i] for i in dofs),
                        [('kp', i, 2.0) for i in dofs] + [('kd', i, 1.0) for i in dofs]
                        + [('ki', i, 3.0) for i in dofs]))
            out.append((f'zeta_{block}', '-',
                        _geomean(g['kd'][i] / (2.0 * m[i] * omega[i]) for i in dofs
                                 if omega[i] > 0.0),
                        [('kd', i, 1.0) for i in dofs]))
        out.append(('integral_ratio', '-',
                    _geomean(g['ki'][i] / (g['kp'][i] * omega[i]) for i in range(6)
                             if omega[i] > 0.0),
                    [('ki', i, 1.0) for i in range(6)]))
        return out

    # -- maps ---------------------------------------------------------------------------------
    def gains(self, x):
        """
        Return the gains that ``x`` sets (name -> 6 values), rounded and in range.

        Raises
        ------
        StudyError
            ``x`` of the wrong length or not finite.

        """
        x = np.asarray(x, dtype=float)
        if x.shape != self.x0.shape or not np.all(np.isfinite(x)):
            raise StudyError(f'controller {self.variant}: expected {self.x0.size} finite '
                             f'coordinates, got {x!r}')
        factors = np.exp(self.P @ (x - self.x0))
        out = {name: list(self.base[name]) for name in {g for g, _ in self.entries}}
        spec = GAIN_SCHEMAS[self.section]
        for (g, i), f in zip(self.entries, factors):
            value = round_sig(self.base[g][i] * float(f))
            out[g][i] = min(max(value, spec[g].min), spec[g].max)
        return out

    def decode(self, x):
        """Return the flat controller parameters (BASE's, with the gains of ``x``)."""
        flat = dict(self.base_flat)
        for name, value in self.gains(x).items():
            flat[f'{self.section}.{name}'] = value
        return flat

    def encode(self, flat):
        """
        Return the coordinates of the gains in ``flat`` (least squares on the log gains).

        Exact (up to the rounding) for gains :meth:`decode` produced.
        """
        prefix = self.section + '.'
        ctype = self.base_flat['controller_type']
        g = validate_gains(ctype, {k[len(prefix):]: v for k, v in flat.items()
                                   if k.startswith(prefix)}, self.base)
        y = np.empty(len(self.entries))
        for r, (name, i) in enumerate(self.entries):
            if not g[name][i] > 0.0:
                raise StudyError(f'{prefix}{name}[{i}]: zero, where BASE has '
                                 f'{self.base[name][i]:g}: not in the search space')
            y[r] = math.log(g[name][i] / self.base[name][i])
        return self.x0 + np.linalg.lstsq(self.P, y, rcond=None)[0]

    def physical(self, x):
        """Return the coordinate values of ``x`` (name -> value in its unit)."""
        return {n: float(math.exp(v)) for n, v in zip(self.names, np.asarray(x, dtype=float))}
