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
Vehicle model identification from a recorded run (least squares on Fossen's model).

The model is the one the simulator and the controller use (Fossen 2021, eq. 6.3 with a
current, eq. 10.138 form)::

    M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(q) = tau + M_A nu_c_dot

with ``nu_r = nu - [R(q)^T V_c; 0]`` for a constant horizontal world current ``V_c`` and
``nu_c_dot = [-omega x v_c; 0]``. The rigid-body part ``M_RB`` (mass, inertia, CG) and
every off-diagonal term come from the prior vehicle; the unknowns are, per DOF, the
diagonal added mass ``a_i`` (so the effective inertia ``M_RB,ii + a_i``), the linear and
quadratic damping ``d_l,i``, ``d_q,i``, and for the restoring forces (eq. 4.6) the net
weight ``W - B`` and the restoring moment vector ``W r_g - B r_b`` (whose z component is
the roll/pitch stiffness ``W z_g - B z_b``). The equation is linear in those 22 numbers
for a given current, so the current (2 numbers) is estimated by variable projection: an
outer nonlinear least squares over ``V_c`` whose residual is the inner linear fit's
(Golub & Pereyra 1973).

Derivatives come from a Savitzky-Golay filter (zero phase, ``scipy.signal.savgol_filter``)
on a uniform grid; the wrench is smoothed by the same filter so both sides see the same
frequency response. Rows are weighted per DOF by the inverse residual standard deviation
(two passes). Standard errors come from the least-squares covariance, inflated per DOF by
the residual autocorrelation (the filtered residual is coloured; a Bartlett-window
long-run variance, Newey & West 1987). Model quality is the normalised RMS error of the
velocity *simulated* from the identified model over held-out segments of the run, which
the fit never saw (an output-error check of an equation-error fit, Ljung 1999 ch. 16).

The parts: :mod:`~uuv_smc.core.identification.signals` (resampling, smoothing, the
wrench), :mod:`~uuv_smc.core.identification.model` (the batched model terms, the
simulation), :mod:`~uuv_smc.core.identification.lsq` (the weighted fit, its standard
errors), :mod:`~uuv_smc.core.identification.checks` (the honesty rules) and
:mod:`~uuv_smc.core.identification.result`. See ``docs/identification.md`` for the
method, its assumptions and the measured accuracy.
"""

import math

import numpy as np

from uuv_smc.core.identification.lsq import _damping_rel
from uuv_smc.core.identification.lsq import _Fit
from uuv_smc.core.identification.model import _body_current
from uuv_smc.core.identification.model import _Model
from uuv_smc.core.identification.model import build_vehicle
from uuv_smc.core.identification.model import prior_values
from uuv_smc.core.identification.result import DOFS
from uuv_smc.core.identification.result import FIXABLE_NAMES
from uuv_smc.core.identification.result import IdentificationError
from uuv_smc.core.identification.result import IdentificationResult
from uuv_smc.core.identification.result import PARAMETER_NAMES
from uuv_smc.core.identification.signals import _savgol_gain
from uuv_smc.core.identification.signals import resample
from uuv_smc.core.identification.signals import smooth

__all__ = ['identify', 'MIN_EXCITATION', 'MAX_CONDITION']

#: Smallest ratio of velocity RMS to velocity noise for a DOF to count as excited.
MIN_EXCITATION = 5.0
#: Largest condition number of a DOF's column-scaled (inertia, damping) regressor block.
MAX_CONDITION = 1.0e3


def _check_fixed(fixed):
    fixed = dict(fixed or {})
    for name, value in fixed.items():
        if name not in PARAMETER_NAMES and name not in FIXABLE_NAMES:
            raise IdentificationError(
                f'--fix {name}: unknown name; known: {", ".join(FIXABLE_NAMES)}, '
                f'{", ".join(PARAMETER_NAMES)}')
        try:
            fixed[name] = float(value)
        except (TypeError, ValueError):
            raise IdentificationError(f'--fix {name}: expected a number, got {value!r}')
        if not math.isfinite(fixed[name]):
            raise IdentificationError(f'--fix {name}: must be finite')
    if 'mass' in fixed and fixed['mass'] <= 0.0:
        raise IdentificationError('--fix mass: must be positive')
    return fixed


def _segments(t, t0, segment, holdout_every):
    """Return a boolean mask of held-out samples: every n-th segment of ``segment`` s."""
    if holdout_every <= 0:
        return np.zeros(len(t), dtype=bool)
    idx = np.floor((t - t0) / segment).astype(int)
    return (idx % holdout_every) == holdout_every - 1


def _check_run(i, t, q, nu, tau, window):
    """Validate one run's arrays; return them sorted by time without repeated stamps."""
    where = f'run {i}: ' if i else ''
    t = np.asarray(t, dtype=float).reshape(-1)
    q = np.asarray(q, dtype=float)
    nu = np.asarray(nu, dtype=float)
    tau = np.asarray(tau, dtype=float)
    for name, arr, k in (('t', t, None), ('q', q, 4), ('nu', nu, 6), ('tau', tau, 6)):
        if k is not None and (arr.ndim != 2 or arr.shape[1] != k or len(arr) != len(t)):
            raise IdentificationError(f'{where}{name}: expected shape ({len(t)}, {k}), '
                                      f'got {arr.shape}')
        if not np.all(np.isfinite(arr)):
            raise IdentificationError(f'{where}{name}: holds non-finite values')
    order = np.argsort(t, kind='stable')
    t, q, nu, tau = t[order], q[order], nu[order], tau[order]
    keep = np.concatenate(([True], np.diff(t) > 1e-9))
    t, q, nu, tau = t[keep], q[keep], nu[keep], tau[keep]
    if len(t) < 50 or t[-1] - t[0] < 10.0 * window:
        raise IdentificationError(
            f'{where}too short: {len(t)} samples over '
            f'{t[-1] - t[0] if len(t) else 0:.1f} s (need at least 50 samples and '
            f'{10 * window:.0f} s)')
    return t, q, nu, tau


def _prepare(run, dt, window, segment, holdout_every, step, edge, current_block):
    """Resample and smooth one run; choose its fit rows and held-out segments."""
    t, q, nu, tau = run
    tg, nug, taug, qg = resample(t, dt, nu, tau, quaternion=q)
    # current blocks of about current_block s (a short last block joins the one before)
    n_blocks = max(1, int(round((tg[-1] - tg[0]) / current_block)))
    block = np.minimum(((tg - tg[0]) / (tg[-1] - tg[0] + dt) * n_blocks).astype(int),
                       n_blocks - 1)
    nu_s = smooth(nug, dt, window)
    held = _segments(tg, tg[0], segment, holdout_every)
    inner = (np.arange(len(tg)) >= edge) & (np.arange(len(tg)) < len(tg) - edge)
    seg_id = np.floor((tg - tg[0]) / segment).astype(int)
    segments = [np.flatnonzero((seg_id == k) & inner) for k in np.unique(seg_id[held])]
    return {'t': tg, 'q': qg, 'nu': nug, 'tau': taug, 'nu_s': nu_s,
            'nu_dot': smooth(nug, dt, window, deriv=1), 'tau_s': smooth(taug, dt, window),
            'noise': np.std(nug - nu_s, axis=0), 'block': block, 'n_blocks': n_blocks,
            'fit': np.flatnonzero(~held & inner)[::step], 'segments': segments}


def identify(t, q, nu, tau, prior, fixed=None, estimate_current=True, window=1.0,
             rate=None, segment=10.0, holdout_every=4, fit_rate=10.0,
             min_excitation=MIN_EXCITATION, max_condition=MAX_CONDITION, compensate=True,
             current_block=60.0, progress=None):
    """
    Identify a vehicle model from measured attitude, velocity and applied wrench.

    Parameters
    ----------
    t : array_like, shape (N,), or a list of them
        Sample times (s) (repeated stamps are dropped); a list gives several runs (bags),
        each smoothed on its own; ``q``, ``nu`` and ``tau`` are then lists too.
    q : array_like, shape (N, 4)
        Attitude, unit quaternions ``[w, x, y, z]`` body FRD to world NED.
    nu : array_like, shape (N, 6)
        Body velocity (FRD).
    tau : array_like, shape (N, 6)
        Wrench applied at those times (FRD; see :func:`applied_wrench`).
    prior : uuv_smc.core.model.vehicle.VehicleParams
        Prior vehicle: rigid-body data, off-diagonal terms, thrusters, and the values of
        whatever the data cannot identify.
    fixed : dict, optional
        Name -> known value (:data:`PARAMETER_NAMES`, :data:`FIXABLE_NAMES`).
    estimate_current : bool
        Estimate a constant horizontal current (False: calm water, zero current).
    window : float
        Savitzky-Golay window (s).
    rate : float, optional
        Resampling rate (Hz); default the median rate of ``t``.
    segment : float
        Length of the held-out segments (s).
    holdout_every : int
        Every n-th segment is held out of the fit (0: none, no validation).
    fit_rate : float
        Rate (Hz) of the rows of the fit after smoothing (decimation).
    min_excitation : float
        A DOF with RMS velocity below this multiple of its noise is not identified.
    max_condition : float
        A DOF whose column-scaled regressor block is worse conditioned is not identified.
    compensate : bool
        Compensate the bias of the velocity noise in the regressors (bias-compensated
        least squares; see ``_Fit._compensated``).
    current_block : float
        The current is estimated as constant over blocks of about this length (s): a
        slowly varying current (a Gauss-Markov process, a tide) is followed instead of
        being averaged into the damping (at least ``identification_checks.MIN_CURRENT_BLOCK``).
    progress : callable, optional
        ``progress(evaluations, unknowns)``, called at every model evaluation of the
        current's nonlinear fit (``unknowns``: its number of unknowns).

    Returns
    -------
    IdentificationResult

    Raises
    ------
    IdentificationError
        Too few samples, non-finite values, an unknown name, :mod:`.identification_checks`.

    """
    from uuv_smc.core.identification import checks
    fixed = _check_fixed(fixed)
    checks.check_fixed_values(fixed)
    if estimate_current:
        checks.check_current_block(current_block)
    user_fixed = dict(fixed)
    if isinstance(t, (list, tuple)):
        runs = list(zip(t, q, nu, tau))
    else:
        runs = [(t, q, nu, tau)]
    runs = [_check_run(i, *run, window=window) for i, run in enumerate(runs)]
    if rate is None:
        rate = 1.0 / float(np.median(np.diff(runs[0][0])))
    dt = 1.0 / rate
    step = max(1, int(round(rate / fit_rate)))
    edge = int(round(window / dt))
    gain = _savgol_gain(dt, window)
    prep = [_prepare(run, dt, window, segment, holdout_every, step, edge, current_block)
            for run in runs]
    offset = 0
    for r in prep:      # blocks numbered across the runs
        r['block'] = r['block'] + offset
        offset += r['n_blocks']
    fit_rows = sum(len(r['fit']) for r in prep)
    if fit_rows < 60:
        raise IdentificationError(f'too short: {fit_rows} usable samples after '
                                  'smoothing and hold-out')
    n_all = sum(len(r['t']) for r in prep)
    noise = np.sqrt(sum(len(r['t']) * r['noise'] ** 2 for r in prep) / n_all) + 1e-12
    # standard deviation of the noise left in the smoothed velocity (white noise in)
    smoothed_noise = noise * gain

    prior_m = prior
    if 'mass' in fixed:
        prior_m = prior.replace(mass=fixed['mass'])
    if 'volume' in fixed:
        prior_m = prior_m.replace(volume=fixed['volume'])
        fixed['net_weight'] = prior_m.weight - prior_m.buoyancy
    pvals = prior_values(prior_m)
    model = _Model(prior_m)
    qf, nuf, nudf, tauf = (np.vstack([r[key][r['fit']] for r in prep])
                           for key in ('q', 'nu_s', 'nu_dot', 'tau_s'))
    blocks = np.concatenate([r['block'][r['fit']] for r in prep])
    used = np.unique(blocks)                 # renumber: blocks with fit rows only
    blocks = np.searchsorted(used, blocks)

    def relative_speeds(vc):
        # RMS speed through the water per DOF, over the samples where the DOF moves
        # (beyond 3 x its noise): the speed at which the damping force is judged
        rows = np.asarray(vc, dtype=float).reshape(-1, 2)[blocks]
        nu_r = nuf.copy()
        nu_r[:, :3] -= _body_current(qf, np.column_stack([rows, np.zeros(len(rows))]))
        moving = np.abs(nuf) > 3.0 * smoothed_noise
        return np.array([
            math.sqrt(float(np.mean(nu_r[moving[:, i], i] ** 2))) if moving[:, i].sum() > 10
            else math.sqrt(float(np.mean(nu_r[:, i] ** 2))) for i in range(6)])

    vc_fixed = None
    if not estimate_current:
        vc_fixed = (0.0, 0.0) * len(used)
    if 'current.north' in fixed or 'current.east' in fixed:
        vc_fixed = ((fixed.get('current.north', 0.0), fixed.get('current.east', 0.0))
                    * len(used))

    # excitation and conditioning per DOF
    status = {}
    for i, d in enumerate(DOFS):
        exc = float(np.std(nuf[:, i]) / smoothed_noise[i])
        block = np.column_stack([nudf[:, i], nuf[:, i], np.abs(nuf[:, i]) * nuf[:, i]])
        scale = np.linalg.norm(block, axis=0)
        cond = float(np.linalg.cond(block / np.where(scale > 0, scale, 1.0))) \
            if np.all(scale > 0) else math.inf
        ok = exc >= min_excitation and cond <= max_condition
        reason = '' if ok else (
            f'not excited (velocity RMS {exc:.1f}x its noise < {min_excitation:g})'
            if exc < min_excitation else
            f'poorly conditioned (condition number {cond:.3g} > {max_condition:g})')
        status[d] = {'identified': ok, 'reason': reason, 'excitation': exc,
                     'condition': cond}
    for d, why in checks.check_window([r['nu'] for r in prep], dt, window,
                                      [status[d]['identified'] for d in DOFS]).items():
        status[d].update(identified=False, reason=why)

    dof_params = {d: (f'added_mass.{d}', f'linear_damping.{d}', f'quadratic_damping.{d}')
                  for d in DOFS}
    frozen = {k: v for k, v in fixed.items() if k in PARAMETER_NAMES}
    for d in DOFS:
        if not status[d]['identified']:
            for name in dof_params[d]:
                frozen.setdefault(name, pvals[name])
    _freeze_restoring(status, frozen, pvals)

    lags = max(2, int(round(2.0 * window * rate / step)))
    fit = _Fit(model, qf, nuf, nudf, tauf, pvals, prior_m, lags,
               (noise / math.sqrt(max(1.0 - gain * gain, 1e-6)), gain,
                _savgol_gain(dt, window, deriv=1)) if compensate else None, blocks, progress)
    tau_rms = np.sqrt(np.mean(tauf ** 2, axis=0)) + 1e-9
    current_reason = ''

    def refuse(d, reason):
        status[d].update(identified=False, reason=reason)
        for name in dof_params[d]:
            frozen.setdefault(name, pvals[name])

    # judge, refuse (keep the prior), refit; every refit freezes more, so this ends
    changed = True
    while True:
        if changed:
            sol = fit.solve(frozen, vc_fixed)
            speed_rms = relative_speeds(sol['vc'])
        n_frozen, had_current = len(frozen), vc_fixed is None
        checks.judge(sol, status, np.diag(prior_m.M_RB), speed_rms, tau_rms, frozen, pvals,
                     refuse)
        _freeze_restoring(status, frozen, pvals)
        # a horizontal current is told from the damping by surge and sway together
        if vc_fixed is None and not (status['surge']['identified']
                                     and status['sway']['identified']):
            current_reason = ('surge and sway not both identified: the run cannot tell a '
                              'current from their damping')
            vc_fixed = (0.0, 0.0) * len(used)
        changed = len(frozen) > n_frozen or had_current != (vc_fixed is None)
        if changed:
            continue
        values, stderr, source = {}, {}, {}
        for name in PARAMETER_NAMES:
            values[name] = float(sol['theta'][name])
            stderr[name] = float(sol['se'][name]) if name not in frozen else math.nan
            source[name] = ('fixed' if name in fixed else 'prior' if name in frozen
                            else 'identified')
        vehicle = build_vehicle(prior_m, values)
        vc_blocks = np.asarray(sol['vc'], dtype=float).reshape(-1, 2)
        nrmse, hold = checks.heldout(prep, segment, rate, used, vc_blocks, vehicle,
                                     smoothed_noise)
        # held-out validation: a model that predicts worse than the mean is refused
        for d in DOFS:
            if status[d]['identified'] and nrmse[d] > checks.MAX_NRMSE:
                refuse(d, f'held-out NRMSE {nrmse[d]:.3g} > {checks.MAX_NRMSE:g}: the model '
                       'predicts the held-out velocity worse than its mean')
                changed = True
        if not changed:
            break
        _freeze_restoring(status, frozen, pvals)

    eff = {d: float(vehicle.M[i, i]) for i, d in enumerate(DOFS)}
    damping_rel = {d: (_damping_rel(sol, d, speed_rms[i]) if status[d]['identified']
                       else math.nan) for i, d in enumerate(DOFS)}
    vc_block_se = np.asarray(sol['vc_se'], dtype=float).reshape(-1, 2)
    weights = np.bincount(blocks, minlength=len(vc_blocks)) / len(blocks)
    v_c = np.r_[weights @ vc_blocks, 0.0]
    vc_se = np.r_[np.sqrt(weights ** 2 @ vc_block_se ** 2), math.nan]
    # mean current of each run (its blocks, weighted by their fit rows)
    counts = np.bincount(blocks, minlength=len(vc_blocks)).astype(float)
    run_of = np.concatenate([np.full(r['n_blocks'], k) for k, r in enumerate(prep)])[used]
    vc_runs = np.array([counts[run_of == k] @ vc_blocks[run_of == k]
                        / max(counts[run_of == k].sum(), 1.0) for k in range(len(prep))])
    notes = []
    if current_reason:
        v_c, vc_runs = np.full(3, math.nan), np.full_like(vc_runs, math.nan)
        notes.append(f'current not identified ({current_reason}); fitted as zero')
    elif vc_fixed is None:
        notes.append('constant horizontal current estimated as a parameter')
    return IdentificationResult(
        values=values, stderr=stderr, source=source, effective_inertia=eff,
        dof_status=status, current=v_c, current_stderr=vc_se, current_blocks=vc_blocks,
        current_runs=vc_runs,
        residual_rms=sol['residual_rms'], nrmse=nrmse, holdout=hold, vehicle=vehicle,
        speed_rms=speed_rms, damping_rel=damping_rel, mass=float(prior_m.mass),
        samples=int(fit_rows), fixed=dict(user_fixed), notes=notes,
        current_reason=current_reason)


def _freeze_restoring(status, frozen, pvals):
    """
    Keep the prior's restoring values that act only in DOFs that are not identified.

    ``W r_g - B r_b`` acts in roll (its y and z components) and pitch (x and z), ``W - B``
    in heave: estimated beside the prior's wrong inertia and damping of those DOFs they
    would absorb their error.
    """
    if not status['heave']['identified']:
        frozen.setdefault('net_weight', pvals['net_weight'])
    if not status['roll']['identified']:
        frozen.setdefault('restoring_moment.y', pvals['restoring_moment.y'])
    if not status['pitch']['identified']:
        frozen.setdefault('restoring_moment.x', pvals['restoring_moment.x'])
    if not (status['roll']['identified'] or status['pitch']['identified']):
        frozen.setdefault('restoring_moment.z', pvals['restoring_moment.z'])
