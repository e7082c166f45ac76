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
The honesty rules of :func:`uuv_smc.core.identification.identify` that judge the data.

What a fit can return is not always what the data support. These checks refuse:

* a smoothing window too short for the velocity noise (:func:`check_window`): the
  smoothed acceleration is then mostly noise, and the inertia comes out far too low;
* a physically impossible value (:func:`physical_reason`): an effective inertia below
  the rigid-body mass or inertia (a negative added mass) or a damping force that is not
  positive;
* a model that predicts the held-out data worse than their mean (:func:`heldout`, the
  NRMSE above :data:`MAX_NRMSE`);
* a command mostly beyond what the prior's thrusters deliver (:func:`command_saturation`:
  a unit error or a wrong thruster model);
* ``--fix`` values that are physically impossible (:func:`check_fixed_values`) and current
  blocks below :data:`MIN_CURRENT_BLOCK` (their cost grows with their number, their
  information does not).

See ``docs/identification.md`` ("Honesty rules").
"""

import math

import numpy as np

from uuv_smc.core.identification.lsq import _damping_rel
from uuv_smc.core.identification.model import simulate_velocity
from uuv_smc.core.identification.result import DOFS, IdentificationError, Z95
from uuv_smc.core.identification.signals import smooth

__all__ = ['MAX_ACCEL_NOISE', 'MAX_NRMSE', 'MIN_CURRENT_BLOCK', 'MAX_SATURATED',
           'WARN_SATURATED', 'check_window', 'check_fixed_values', 'check_current_block',
           'physical_reason', 'heldout', 'command_saturation', 'judge']

#: Largest ratio of the noise in the smoothed acceleration to its RMS, per excited DOF.
MAX_ACCEL_NOISE = 0.5
#: Largest held-out NRMSE of an identified DOF (1: no better than the mean).
MAX_NRMSE = 1.0
#: Shortest current block (s).
MIN_CURRENT_BLOCK = 10.0
#: Largest fraction of commands beyond the prior's thruster limits (above: refused).
MAX_SATURATED = 0.5
#: Fraction of commands beyond the limits above which a warning is given.
WARN_SATURATED = 0.1


def _savgol_gain(dt, window, deriv=0, order=3):
    from scipy.signal import savgol_coeffs
    n = max(order + 2, int(round(window / dt)))
    n += 1 - n % 2
    return float(np.linalg.norm(savgol_coeffs(n, order, deriv=deriv, delta=dt)))


def _accel_noise_ratio(velocities, dt, window):
    """Return per DOF (noise of the smoothed acceleration) / (its RMS) over the runs."""
    g = _savgol_gain(dt, window)
    g_d = _savgol_gain(dt, window, deriv=1)
    n, noise2, acc2 = 0, np.zeros(6), np.zeros(6)
    for nu in velocities:
        residual = nu - smooth(nu, dt, window)
        noise2 += np.sum(residual ** 2, axis=0)
        acc2 += np.sum(smooth(nu, dt, window, deriv=1) ** 2, axis=0)
        n += len(nu)
    # the residual of a smoother misses the part of the noise it follows (gain g)
    sigma = np.sqrt(noise2 / n / max(1.0 - g * g, 1e-6))
    return sigma * g_d / (np.sqrt(acc2 / n) + 1e-300)


def check_window(velocities, dt, window, excited):
    """
    Judge the smoothing window against the velocity noise, per excited DOF.

    The Savitzky-Golay derivative of white velocity noise ``sigma`` has the standard
    deviation ``sigma * g_d`` (``g_d`` the filter's white-noise gain, which grows as
    ``window**-1.5``). Where it exceeds :data:`MAX_ACCEL_NOISE` times the RMS of the
    smoothed acceleration of an excited DOF, the acceleration regressor is mostly noise:
    the errors-in-variables bias then exceeds what the bias compensation corrects, and
    the inertia comes out several times too low. When that holds for most of the excited
    DOFs the window is refused; otherwise the DOFs it fails are returned (they are not
    identified).

    Parameters
    ----------
    velocities : sequence of ndarray, shape (N, 6)
        Uniformly resampled velocity of each run.
    dt : float
        Sample spacing (s).
    window : float
        The window (s).
    excited : sequence of bool, shape (6,)
        The DOFs the check applies to (those excited beyond their noise).

    Returns
    -------
    dict
        DOF -> reason, for the excited DOFs the window fails (when they are a minority).

    Raises
    ------
    IdentificationError
        Message starting ``--window``, with the shortest window that passes.

    """
    excited = np.asarray(excited, dtype=bool)
    ratio = _accel_noise_ratio(velocities, dt, window)
    bad = excited & (ratio > MAX_ACCEL_NOISE)
    if not np.any(bad):
        return {}
    hint = {}
    for w in np.geomspace(max(window, 5 * dt) * 1.25, 10.0, 24):
        r = _accel_noise_ratio(velocities, dt, w)
        for i in np.flatnonzero(bad & (r <= MAX_ACCEL_NOISE)):
            hint.setdefault(int(i), f'--window {math.ceil(w * 10.0) / 10.0:g} or longer')
        if len(hint) == int(bad.sum()):
            break
    if 2 * int(bad.sum()) <= int(excited.sum()):
        return {DOFS[i]: (f'window too short for its noise (acceleration noise '
                          f'{ratio[i]:.2f} of its RMS > {MAX_ACCEL_NOISE:g}; needs '
                          f'{hint.get(i, "a longer window")})') for i in np.flatnonzero(bad)}
    worst = int(np.argmax(np.where(bad, ratio, -1.0)))
    need = [hint[i] for i in np.flatnonzero(bad) if i in hint]
    n = max(5, int(round(window / dt)))
    raise IdentificationError(
        f'--window {window:g}: too short for the velocity noise ({n + 1 - n % 2} samples) in '
        f'{int(bad.sum())} of the {int(excited.sum())} excited DOFs: the noise of the '
        f'smoothed {DOFS[worst]} acceleration is {ratio[worst]:.2f} of its RMS (at most '
        f'{MAX_ACCEL_NOISE:g}), which biases the inertia low; '
        + (f'use {max(need, key=lambda h: float(h.split()[1]))}' if need else
           'no window up to 10 s is long enough'))


def check_fixed_values(fixed):
    """Refuse ``--fix`` values that are physically impossible (negative damping or added mass)."""
    for name, value in fixed.items():
        kind = name.split('.')[0]
        if kind in ('linear_damping', 'quadratic_damping', 'added_mass') and value < 0.0:
            raise IdentificationError(
                f'--fix {name}={value:g}: must be >= 0 (a {kind.replace("_", " ")} '
                'coefficient is not negative)')
        if name == 'volume' and not value > 0.0:
            raise IdentificationError(f'--fix volume={value:g}: must be positive')


def check_current_block(current_block):
    """Refuse current blocks shorter than :data:`MIN_CURRENT_BLOCK` (``--current-block``)."""
    if not current_block >= MIN_CURRENT_BLOCK:
        raise IdentificationError(
            f'--current-block {current_block:g}: below the minimum of {MIN_CURRENT_BLOCK:g} s '
            '(every block adds two unknowns to the nonlinear fit, and over short blocks the '
            'current cannot be told from the damping)')


def physical_reason(m_rb, added, added_half, force):
    """
    Return why a DOF's identified values are physically impossible ('' when they are not).

    Parameters
    ----------
    m_rb : float
        Rigid-body mass or inertia of the DOF (the prior's, or ``--fix mass``).
    added : float
        Identified added mass.
    added_half : float
        Its 95 % half-width.
    force : float
        Identified damping force at the DOF's RMS speed.

    """
    if added + added_half < 0.0:
        return (f'effective inertia {m_rb + added:.4g} below the rigid-body {m_rb:.4g} '
                f'(added mass {added:.3g} +- {added_half:.2g} < 0: noise or a window too '
                'short)')
    if not force > 0.0:
        return 'damping force at the RMS speed not positive'
    return ''


def heldout(prep, segment, rate, used, vc_blocks, vehicle, smoothed_noise):
    """
    Simulate the identified model on the held-out segments; return ``(nrmse, holdout)``.

    The NRMSE of a DOF is NaN where the held-out data do not move it beyond 3 times its
    smoothed noise. See :class:`uuv_smc.core.identification.IdentificationResult`.
    """
    nrmse = {d: math.nan for d in DOFS}
    hold = {'t': np.zeros(0), 'measured': np.zeros((0, 6)), 'smoothed': np.zeros((0, 6)),
            'simulated': np.zeros((0, 6)), 'segments': 0}
    length = int(math.floor(segment * rate + 1e-9))
    segs = [(r, ix) for r in prep for ix in r['segments'] if len(ix) == length]
    if not segs:
        return nrmse, hold
    tg, qg, taug, nu_s, nu_dot, nug, blk = (
        np.array([r[key][ix] for r, ix in segs])
        for key in ('t', 'q', 'tau', 'nu_s', 'nu_dot', 'nu', 'block'))
    # a held-out segment takes the current of its block (or of the nearest one)
    idx = np.clip(np.searchsorted(used, blk), 0, len(used) - 1)
    seg_current = np.concatenate([vc_blocks[idx], np.zeros(idx.shape + (1,))], axis=-1)
    sim = simulate_velocity(vehicle, tg, qg, taug, nu_s, nu_dot, seg_current)
    hold = {'t': tg.reshape(-1), 'measured': nug.reshape(-1, 6),
            'smoothed': nu_s.reshape(-1, 6), 'simulated': sim.reshape(-1, 6),
            'segments': len(segs)}
    err = hold['simulated'] - hold['smoothed']
    spread = np.std(hold['smoothed'], axis=0)
    for i, d in enumerate(DOFS):
        if spread[i] > 3.0 * smoothed_noise[i]:
            e = float(np.sqrt(np.mean(err[:, i] ** 2)) / spread[i])
            nrmse[d] = e if math.isfinite(e) else math.inf   # a diverged simulation
    return nrmse, hold


def command_saturation(cmd, thrusters, kind='wrench'):
    """
    Return the fraction of commands the thrusters cannot deliver, and the largest ratio.

    A wrench command needs the thrusts ``T^+ tau`` (the allocator's pseudo-inverse); a
    command is beyond the limits when one of them exceeds its thruster's limit by more
    than 1 %.

    Parameters
    ----------
    cmd : array_like, shape (K, 6) or (K, n)
        Commanded wrench (FRD) or thrusts.
    thrusters : sequence of Thruster
        The prior's layout.
    kind : str
        ``'wrench'`` or ``'thrust'``.

    Returns
    -------
    tuple
        ``(fraction, ratio)``: fraction of the commands beyond the limits, and the
        largest demanded thrust over its limit (1: at the limit).

    """
    from uuv_smc.core.model.thrusters import ThrusterAllocator
    cmd = np.asarray(cmd, dtype=float)
    if not len(cmd) or not thrusters:
        return 0.0, 0.0
    alloc = ThrusterAllocator(thrusters)
    f = cmd @ np.asarray(alloc.T_pinv).T if kind == 'wrench' else cmd
    hi = np.where(alloc.f_max > 0.0, alloc.f_max, math.inf)
    lo = np.where(alloc.f_min < 0.0, alloc.f_min, -math.inf)
    with np.errstate(invalid='ignore', divide='ignore'):
        ratio = np.max(np.maximum(f / hi, f / lo), axis=1)
    ratio = np.nan_to_num(ratio, nan=0.0)
    return float(np.mean(ratio > 1.01)), float(np.max(ratio))


#: The DOF whose forces a restoring value is judged against.
_RESTORING_DOF = {'net_weight': 2, 'restoring_moment.x': 4, 'restoring_moment.y': 3,
                  'restoring_moment.z': 3}


def judge(sol, status, m_rb, speed_rms, tau_rms, frozen, pvals, refuse):
    """
    Apply the interval and physical rules to a fit; refuse and freeze what fails.

    Parameters
    ----------
    sol : dict
        The fit (``theta``, ``se`` by name; see ``_Fit.solve``).
    status : dict
        DOF -> status dict; only identified DOFs are judged.
    m_rb : array_like, shape (6,)
        Rigid-body diagonal (kg, kg m^2).
    speed_rms : array_like, shape (6,)
        RMS speed per DOF at which the damping force is judged.
    tau_rms : array_like, shape (6,)
        RMS wrench per DOF.
    frozen : dict
        Name -> value held fixed; restoring values that fail get the prior's.
    pvals : dict
        The prior's values.
    refuse : callable
        ``refuse(dof, reason)``: marks a DOF not identified and freezes its values.

    """
    for i, d in enumerate(DOFS):
        if not status[d]['identified']:
            continue
        name, u = f'added_mass.{d}', speed_rms[i]
        half = Z95 * sol['se'][name]
        physical = physical_reason(
            m_rb[i], sol['theta'][name], half if math.isfinite(half) else 0.0,
            sol['theta'][f'linear_damping.{d}'] * u
            + sol['theta'][f'quadratic_damping.{d}'] * u * u)
        if half > abs(m_rb[i] + sol['theta'][name]):
            refuse(d, 'effective inertia interval wider than its value')
        elif physical:
            refuse(d, physical)
        elif not _damping_rel(sol, d, u) < 1.0:
            refuse(d, 'damping interval wider than the damping force')
    # the restoring values whose interval is wider than themselves (and than 5 % of the
    # forces of their DOF)
    for name, i in _RESTORING_DOF.items():
        if name not in frozen and not Z95 * sol['se'][name] < max(
                abs(sol['theta'][name]), 0.05 * tau_rms[i]):
            frozen[name] = pvals[name]
