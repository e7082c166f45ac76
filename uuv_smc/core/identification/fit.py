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

See ``docs/identification.md`` for the method, its assumptions and the measured accuracy.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations_batch import quat_conjugate_many, quat_rotate_many
from uuv_smc.core.smoothing import continuous_quaternions

__all__ = ['IdentificationError', 'IdentificationResult', 'DOFS', 'PARAMETER_NAMES',
           'FIXABLE_NAMES', 'identify', 'applied_wrench', 'smooth', 'resample',
           'prior_values', 'simulate_velocity']

DOFS = ('surge', 'sway', 'heave', 'roll', 'pitch', 'yaw')
PARAMETER_NAMES = tuple(
    [f'added_mass.{d}' for d in DOFS] + [f'linear_damping.{d}' for d in DOFS]
    + [f'quadratic_damping.{d}' for d in DOFS]
    + ['net_weight', 'restoring_moment.x', 'restoring_moment.y', 'restoring_moment.z'])
#: Names ``--fix`` accepts besides :data:`PARAMETER_NAMES`.
FIXABLE_NAMES = ('mass', 'volume', 'current.north', 'current.east')

#: 95 % two-sided normal quantile: intervals are value +- Z95 * standard error.
Z95 = 1.959964
#: Smallest ratio of velocity RMS to velocity noise for a DOF to count as excited.
MIN_EXCITATION = 5.0
#: Largest condition number of a DOF's column-scaled (inertia, damping) regressor block.
MAX_CONDITION = 1.0e3


class IdentificationError(UuvSmcError):
    """The data cannot be identified (too short, non-finite, unknown names, ...)."""


# ---------------------------------------------------------------------------------------
# signals
# ---------------------------------------------------------------------------------------
def resample(t, dt, *series, quaternion=None):
    """
    Resample time series onto a uniform grid (linear interpolation).

    Parameters
    ----------
    t : array_like, shape (N,)
        Strictly increasing sample times (s).
    dt : float
        Grid spacing (s).
    *series : array_like, shape (N, k)
        Series to interpolate.
    quaternion : array_like, shape (N, 4), optional
        Unit quaternions: made sign-continuous, interpolated, renormalised.

    Returns
    -------
    tuple
        ``(t_grid, series..., [quaternion])``.

    """
    t = np.asarray(t, dtype=float)
    grid = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
    out = [grid]
    for s in series:
        s = np.asarray(s, dtype=float)
        out.append(np.column_stack([np.interp(grid, t, s[:, j]) for j in range(s.shape[1])]))
    if quaternion is not None:
        q = continuous_quaternions(quaternion)
        qi = np.column_stack([np.interp(grid, t, q[:, j]) for j in range(4)])
        out.append(qi / np.linalg.norm(qi, axis=1)[:, None])
    return tuple(out)


def smooth(x, dt, window, order=3, deriv=0):
    """
    Return the Savitzky-Golay smoothed signal or derivative along axis 0.

    Parameters
    ----------
    x : array_like, shape (N, k)
        Uniformly sampled signal.
    dt : float
        Sample spacing (s).
    window : float
        Filter window (s); rounded to an odd number of samples >= order + 2.
    order : int
        Polynomial order.
    deriv : int
        0 for the smoothed signal, 1 for its time derivative.

    Returns
    -------
    ndarray, shape (N, k)

    """
    from scipy.signal import savgol_filter
    n = max(order + 2, int(round(window / dt)))
    n += 1 - n % 2
    return savgol_filter(np.asarray(x, dtype=float), n, order, deriv=deriv, delta=dt,
                         axis=0, mode='interp')


def _savgol_gain(dt, window, order=3, deriv=0):
    """Return the white-noise gain ``sqrt(sum c_k^2)`` of :func:`smooth`'s filter."""
    from scipy.signal import savgol_coeffs
    n = max(order + 2, int(round(window / dt)))
    n += 1 - n % 2
    return float(np.linalg.norm(savgol_coeffs(n, order, deriv=deriv, delta=dt)))


def applied_wrench(t, t_cmd, cmd, thrusters, kind='wrench'):
    """
    Return the body wrench the thrusters delivered at the times ``t``.

    Each command is held until the next one (zero-order hold, as the vehicle applies it);
    a wrench command goes through the pseudo-inverse allocation with direction-preserving
    scaling, each thrust through its saturation and first-order lag
    (:class:`uuv_smc.core.model.thrusters.ThrusterBank`, exact discretisation).

    Parameters
    ----------
    t : array_like, shape (N,)
        Times at which the wrench is wanted (s), increasing.
    t_cmd : array_like, shape (K,)
        Command times (s), increasing.
    cmd : array_like, shape (K, 6) or (K, n)
        Commanded body wrench (FRD) or per-thruster thrusts (N).
    thrusters : sequence of Thruster
        The layout (limits and time constants).
    kind : str
        ``'wrench'`` or ``'thrust'``.

    Returns
    -------
    ndarray, shape (N, 6)
        The delivered wrench (N, N m).

    """
    from uuv_smc.core.model.thrusters import ThrusterAllocator, ThrusterBank
    alloc = ThrusterAllocator(thrusters)
    bank = ThrusterBank(thrusters)
    t = np.asarray(t, dtype=float)
    t_cmd = np.asarray(t_cmd, dtype=float)
    cmd = np.asarray(cmd, dtype=float)
    if kind == 'wrench':
        thrust_cmd = np.array([alloc.allocate(c) for c in cmd]) if len(cmd) else cmd
    elif kind == 'thrust':
        if cmd.shape[1] != alloc.n:
            raise IdentificationError(
                f'thruster_cmd: {cmd.shape[1]} values per message, the layout has '
                f'{alloc.n} thrusters')
        thrust_cmd = cmd
    else:
        raise IdentificationError(f'kind: expected wrench or thrust, got {kind!r}')
    # event times: command changes and output samples, processed in time order
    out = np.zeros((len(t), 6))
    k = 0
    u = np.zeros(alloc.n)
    t_now = t[0] if len(t) else 0.0
    for i, ti in enumerate(t):
        while k < len(t_cmd) and t_cmd[k] <= ti + 1e-9:
            if t_cmd[k] > t_now:
                bank.step(u, t_cmd[k] - t_now)
                t_now = t_cmd[k]
            u = thrust_cmd[k]
            k += 1
        if ti > t_now:
            bank.step(u, ti - t_now)
            t_now = ti
        out[i] = alloc.wrench(bank.state)
    return out


# ---------------------------------------------------------------------------------------
# model terms (batched)
# ---------------------------------------------------------------------------------------
def _kirchhoff(M, nu):
    """Return ``C(nu) nu`` for mass matrix ``M`` (Fossen eq. 6.43), batched (N, 6)."""
    a = nu @ np.asarray(M).T
    v, w = nu[:, :3], nu[:, 3:]
    return np.hstack([np.cross(w, a[:, :3]), np.cross(v, a[:, :3]) + np.cross(w, a[:, 3:])])


def _gravity_axis(q):
    """Return ``k = R(q)^T e_z`` per sample (N, 3)."""
    return quat_rotate_many(quat_conjugate_many(q), np.array([0.0, 0.0, 1.0]))


def _body_current(q, v_c):
    """Return ``R(q)^T V_c`` per sample (N, 3) for a world current (3,)."""
    return quat_rotate_many(quat_conjugate_many(q), np.asarray(v_c, dtype=float))


def prior_values(prior):
    """
    Return the prior's value of every name in :data:`PARAMETER_NAMES` (dict).

    Parameters
    ----------
    prior : uuv_smc.core.model.vehicle.VehicleParams
        The prior vehicle.

    """
    vals = {}
    for i, d in enumerate(DOFS):
        vals[f'added_mass.{d}'] = float(prior.added_mass[i, i])
        vals[f'linear_damping.{d}'] = float(prior.linear_damping[i, i])
        vals[f'quadratic_damping.{d}'] = float(prior.quadratic_damping[i])
    vals['net_weight'] = float(prior.weight - prior.buoyancy)
    m = prior.weight * np.asarray(prior.r_g) - prior.buoyancy * np.asarray(prior.r_b)
    for j, a in enumerate('xyz'):
        vals[f'restoring_moment.{a}'] = float(m[j])
    return vals


class _Model:
    """Regressor of the identification model for one prior (see the module docstring)."""

    def __init__(self, prior):
        self.prior = prior
        self.M_RB = np.array(prior.M_RB)
        self.MA_off = np.array(prior.added_mass) - np.diag(np.diag(prior.added_mass))
        self.Dl_off = np.array(prior.linear_damping) - np.diag(np.diag(prior.linear_damping))

    def regressor(self, q, nu, nu_dot, v_c):
        """
        Return ``(y, Phi)``: ``y = Phi theta`` row-wise, ``y`` (N, 6), ``Phi`` (N, 6, 22).

        ``v_c`` is the horizontal world current, (2,) or one per row (N, 2).

        ``y`` holds everything known: the wrench minus the rigid-body and the prior's
        off-diagonal terms.
        """
        n = len(nu)
        v_c = np.asarray(v_c, dtype=float).reshape(-1, 2)
        vc_b = _body_current(q, np.column_stack([v_c, np.zeros(len(v_c))]))
        nu_r = nu.copy()
        nu_r[:, :3] -= vc_b
        nuc_dot = np.zeros((n, 6))
        nuc_dot[:, :3] = -np.cross(nu[:, 3:], vc_b)
        Phi = np.zeros((n, 6, 22))
        for j in range(6):
            # C_A(nu_r) nu_r is linear in diag(a): the Kirchhoff form of a_j e_j e_j^T
            Phi[:, :, j] = self._coriolis_col(nu_r, j)
            Phi[:, j, j] += nu_dot[:, j] - nuc_dot[:, j]
            Phi[:, j, 6 + j] = nu_r[:, j]
            Phi[:, j, 12 + j] = np.abs(nu_r[:, j]) * nu_r[:, j]
        k = _gravity_axis(q)
        Phi[:, :3, 18] = -k
        for j in range(3):
            ej = np.zeros(3)
            ej[j] = 1.0
            Phi[:, 3:, 19 + j] = -np.cross(ej, k)
        y = np.zeros((n, 6))
        y -= nu_dot @ self.M_RB.T + _kirchhoff(self.M_RB, nu)
        y -= (nu_dot - nuc_dot) @ self.MA_off.T + _kirchhoff(self.MA_off, nu_r)
        y -= nu_r @ self.Dl_off.T
        return y, Phi

    @staticmethod
    def _coriolis_col(nu_r, j):
        """Return ``d(C_A(nu_r) nu_r)/d a_j`` for ``M_A = diag(a)`` (N, 6)."""
        pi = np.zeros_like(nu_r)
        pi[:, j] = nu_r[:, j]
        v, w = nu_r[:, :3], nu_r[:, 3:]
        return np.hstack([np.cross(w, pi[:, :3]),
                          np.cross(v, pi[:, :3]) + np.cross(w, pi[:, 3:])])


# ---------------------------------------------------------------------------------------
# result
# ---------------------------------------------------------------------------------------
@dataclass
class IdentificationResult:
    """
    What :func:`identify` found.

    Attributes
    ----------
    values : dict
        Name (:data:`PARAMETER_NAMES`) -> value written to the vehicle (identified, fixed
        or the prior's).
    stderr : dict
        Name -> standard error (NaN where not estimated).
    source : dict
        Name -> ``'identified'``, ``'fixed'`` or ``'prior'`` (not identified).
    effective_inertia : dict
        DOF -> ``M_RB,ii + a_i`` (kg, kg m^2).
    dof_status : dict
        DOF -> dict(identified=bool, reason=str, excitation=float, condition=float).
    current : ndarray, shape (3,)
        Estimated world current (NED, m/s; vertical assumed zero), the mean over the
        blocks.
    current_stderr : ndarray, shape (3,)
    current_blocks : ndarray, shape (B, 2)
        The current (north, east) of each block of about ``current_block`` s.
    current_runs : ndarray, shape (R, 2)
        The mean current (north, east) of each run.
    residual_rms : ndarray, shape (6,)
        RMS equation residual per DOF on the fit data (N, N m).
    nrmse : dict
        DOF -> RMS error of the simulated velocity on the held-out segments divided by
        the standard deviation of the measured (smoothed) velocity there (NaN where
        the held-out data do not move that DOF beyond its noise).
    holdout : dict
        ``t`` (N,), ``measured``, ``smoothed``, ``simulated`` (N, 6) of the held-out
        segments (for plots), ``segments`` (their number).
    vehicle : VehicleParams
        The identified vehicle.
    speed_rms : ndarray, shape (6,)
        RMS velocity through the water per DOF on the fit data where the DOF moves
        beyond 3 times its noise (m/s, rad/s): the speed at which the damping force is
        judged.
    damping_rel : dict
        DOF -> relative 95 % half-width of the damping force at ``speed_rms``.
    mass : float
        Rigid-body mass used (kg, prior or fixed).
    samples : int
        Samples used for the fit.
    fixed : dict
        The ``fixed`` argument (name -> value).
    notes : list of str
        Remarks for the report.
    current_reason : str
        Why the current is not identified ('' when it is, or when it was not estimated);
        ``current`` is then NaN.

    """

    values: dict
    stderr: dict
    source: dict
    effective_inertia: dict
    dof_status: dict
    current: np.ndarray
    current_stderr: np.ndarray
    current_blocks: np.ndarray
    current_runs: np.ndarray
    residual_rms: np.ndarray
    nrmse: dict
    holdout: dict
    vehicle: object
    speed_rms: np.ndarray
    damping_rel: dict
    mass: float
    samples: int
    fixed: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    current_reason: str = ''

    def interval(self, name):
        """Return the 95 % half-width of a value (NaN where not estimated)."""
        return Z95 * self.stderr.get(name, math.nan)

    def to_dict(self):
        """Return a JSON-serialisable summary."""
        return {
            'values': {k: float(v) for k, v in self.values.items()},
            'stderr': {k: _jnum(v) for k, v in self.stderr.items()},
            'interval95': {k: _jnum(self.interval(k)) for k in self.values},
            'source': dict(self.source),
            'effective_inertia': {k: float(v) for k, v in self.effective_inertia.items()},
            'dof_status': {k: {kk: (_jnum(vv) if isinstance(vv, float) else vv)
                               for kk, vv in s.items()} for k, s in self.dof_status.items()},
            'current_ned_mps': [_jnum(v) for v in self.current],
            'current_not_identified': self.current_reason or None,
            'current_stderr_mps': [_jnum(v) for v in self.current_stderr],
            'current_blocks_ned_mps': [[float(x) for x in b] for b in self.current_blocks],
            'current_runs_ned_mps': [[_jnum(x) for x in b] for b in self.current_runs],
            'residual_rms': [float(v) for v in self.residual_rms],
            'heldout_nrmse': {k: _jnum(v) for k, v in self.nrmse.items()},
            'speed_rms': [float(v) for v in self.speed_rms],
            'damping_rel95': {k: _jnum(v) for k, v in self.damping_rel.items()},
            'mass_kg': float(self.mass),
            'fixed': dict(self.fixed),
            'samples': int(self.samples),
            'notes': list(self.notes),
        }


def _jnum(v):
    v = float(v)
    return v if math.isfinite(v) else None


# ---------------------------------------------------------------------------------------
# identification
# ---------------------------------------------------------------------------------------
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


def _long_run_factor(r, lags):
    """Return the Bartlett long-run variance over variance ratio of a residual (>= 1)."""
    r = r - r.mean()
    var = float(r @ r) / len(r)
    if var <= 0.0:
        return 1.0
    f = 1.0
    for k in range(1, min(lags, len(r) - 1) + 1):
        rho = float(r[k:] @ r[:-k]) / len(r) / var
        f += 2.0 * (1.0 - k / (lags + 1.0)) * rho
    return max(1.0, f)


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


def _damping_rel(sol, d, u):
    """Relative 95 % half-width of ``d_l u + d_q u^2`` at the speed ``u``."""
    a, b = f'linear_damping.{d}', f'quadratic_damping.{d}'
    val = sol['theta'][a] * u + sol['theta'][b] * u * u
    ia, ib = sol['index'].get(a), sol['index'].get(b)
    g = np.zeros(len(sol['cov']))
    if ia is not None:
        g[ia] = u
    if ib is not None:
        g[ib] = u * u
    var = float(g @ sol['cov'] @ g) if len(g) else 0.0
    return Z95 * math.sqrt(max(var, 0.0)) / val if val > 0.0 else math.inf


class _Fit:
    """Weighted, bounded linear least squares with the current by variable projection."""

    def __init__(self, model, q, nu, nu_dot, tau, pvals, prior, lags, noise=None,
                 blocks=None, progress=None):
        self.model = model
        self.progress, self.evaluations = progress, 0
        self.lags = lags
        #: current block of each row (the current is constant within a block)
        self.blocks = np.zeros(len(nu), dtype=int) if blocks is None else blocks
        self.n_blocks = int(self.blocks.max()) + 1
        #: (velocity noise std (6,), smoothing gain, derivative gain) for the bias
        #: compensation, or None
        self.noise = noise
        self.q, self.nu, self.nu_dot, self.tau = q, nu, nu_dot, tau
        self.pvals = pvals
        self.lower = np.full(22, -np.inf)
        self.lower[:6] = -np.diag(prior.M_RB) * 0.95   # effective inertia > 0
        self.lower[6:18] = 0.0                          # damping magnitudes >= 0

    def _system(self, vc, frozen):
        vc = np.asarray(vc, dtype=float).reshape(-1, 2)
        rows = vc[self.blocks] if len(vc) > 1 else vc[0]
        y, Phi = self.model.regressor(self.q, self.nu, self.nu_dot, rows)
        y = self.tau + y
        free = [j for j, n in enumerate(PARAMETER_NAMES) if n not in frozen]
        for j, n in enumerate(PARAMETER_NAMES):
            if n in frozen:
                y = y - Phi[:, :, j] * frozen[n]
        return y, Phi[:, :, free], free

    def _compensated(self, A, b, w, free, col):
        """
        Return ``(L, c)`` whose least squares is the bias-compensated one.

        The smoothed velocity and its derivative carry noise, which biases ordinary least
        squares towards zero (errors in variables). Bias-compensated least squares
        (Soderstrom 2018, ch. 6) solves ``(A'A - N Sigma) theta = A'b`` with ``Sigma``
        the noise covariance of the regressors: per DOF, of the acceleration column
        (white velocity noise through the derivative filter) and of the linear and
        quadratic damping columns (through the smoothing filter, to first order in the
        noise). ``L' L = A'A - N Sigma`` (Cholesky) and ``c = L^-T A'b`` give the same
        minimiser under the bounds; without noise data, or when the compensated matrix is
        not positive definite, ``(A, b)`` is returned unchanged.
        """
        if self.noise is None:
            return A, b
        sigma, g_s, g_d = self.noise
        pos = {j: k for k, j in enumerate(free)}
        S = np.zeros((len(free), len(free)))
        n = len(self.nu)
        for i in range(6):
            u = np.abs(self.nu[:, i])
            var_d = n * (w[i] * sigma[i] * g_d) ** 2
            var_v = (w[i] * sigma[i] * g_s) ** 2
            cols = [pos.get(i), pos.get(6 + i), pos.get(12 + i)]
            block = np.array([[var_d, 0.0, 0.0],
                              [0.0, n * var_v, var_v * float(np.sum(2.0 * u))],
                              [0.0, var_v * float(np.sum(2.0 * u)),
                               var_v * float(np.sum(4.0 * u * u))]])
            for a, ca in enumerate(cols):
                for c, cc in enumerate(cols):
                    if ca is not None and cc is not None:
                        S[ca, cc] += block[a, c]
        S = S / np.outer(col, col)
        N = A.T @ A - S
        try:
            L = np.linalg.cholesky(N).T
        except np.linalg.LinAlgError:
            return A, b
        return L, np.linalg.solve(L.T, A.T @ b)

    def _weighted(self, y, Phi, w):
        n = len(y)
        A = (Phi * w[None, :, None]).reshape(n * 6, -1)
        b = (y * w[None, :]).reshape(n * 6)
        return A, b

    def _inner(self, vc, frozen, w):
        y, Phi, free = self._system(vc, frozen)
        A, b = self._weighted(y, Phi, w)
        theta, *_ = np.linalg.lstsq(A, b, rcond=None)
        return A, b, theta, y, Phi, free

    def solve(self, frozen, vc_fixed):
        from scipy.optimize import least_squares, lsq_linear
        w = np.ones(6)
        vc = (np.zeros(2 * self.n_blocks) if vc_fixed is None
              else np.asarray(vc_fixed, dtype=float))
        for _ in range(2):
            if vc_fixed is None:
                def resid(v, w=w):
                    self.evaluations += 1
                    if self.progress is not None:
                        self.progress(self.evaluations, len(v))
                    A, b, theta, *_ = self._inner(v, frozen, w)
                    return b - A @ theta
                vc = least_squares(resid, vc, x_scale=0.1, diff_step=1e-3).x
            y, Phi, free = self._system(vc, frozen)
            r = y - Phi @ np.linalg.lstsq(
                *self._weighted(y, Phi, w), rcond=None)[0]
            w = 1.0 / (np.std(r, axis=0) + 1e-9)
        y, Phi, free = self._system(vc, frozen)
        A, b = self._weighted(y, Phi, w)
        col = np.linalg.norm(A, axis=0)
        col[col == 0.0] = 1.0
        lo = self.lower[free] * col
        As, bs = self._compensated(A / col, b, w, free, col)
        res = lsq_linear(As, bs, bounds=(lo, np.full(len(free), np.inf)),
                         method='bvls', lsmr_tol='auto')
        theta = res.x / col
        r = y - Phi @ theta
        infl = np.array([_long_run_factor(r[:, i], self.lags) for i in range(6)])
        sigma = np.std(r, axis=0) + 1e-12
        wc = 1.0 / (sigma * np.sqrt(infl))
        Ac = (Phi * wc[None, :, None]).reshape(len(y) * 6, -1)
        active = np.abs(res.x - lo) < 1e-12 * np.maximum(1.0, np.abs(lo))
        J = Ac
        if vc_fixed is None:
            # Jacobian of the model output w.r.t. the current, by finite differences
            cols = []
            for k in range(len(vc)):
                dv = np.zeros(len(vc))
                dv[k] = 1e-3
                y2, Phi2, _ = self._system(vc + dv, frozen)
                cols.append((((y2 - Phi2 @ theta) - r) / 1e-3 * wc).reshape(-1))
            J = np.column_stack([Ac] + cols)
        JtJ = J.T @ J
        keep = np.concatenate([~active, np.ones(J.shape[1] - len(free), dtype=bool)])
        cov_full = np.full(JtJ.shape, 0.0)
        idx = np.flatnonzero(keep)
        cov_full[np.ix_(idx, idx)] = np.linalg.pinv(JtJ[np.ix_(idx, idx)])
        # a parameter at its bound has a one-sided interval: use its unconstrained se
        for j in np.flatnonzero(~keep):
            cov_full[j, j] = 1.0 / max(JtJ[j, j], 1e-300)
        names = [PARAMETER_NAMES[j] for j in free]
        theta_d = dict(self.pvals)
        theta_d.update(frozen)
        theta_d.update({n: float(v) for n, v in zip(names, theta)})
        se = {n: math.nan for n in PARAMETER_NAMES}
        se.update({n: math.sqrt(max(cov_full[j, j], 0.0)) for j, n in enumerate(names)})
        vc_se = (np.sqrt(np.maximum(np.diag(cov_full)[len(free):], 0.0))
                 if vc_fixed is None else np.full(len(vc), math.nan))
        return {'theta': theta_d, 'se': se, 'cov': cov_full[:len(free), :len(free)],
                'index': {n: j for j, n in enumerate(names)}, 'vc': vc, 'vc_se': vc_se,
                'residual_rms': np.sqrt(np.mean(r ** 2, axis=0))}


def build_vehicle(prior, values):
    """
    Return the prior vehicle with the identified values (a :class:`VehicleParams`).

    The diagonal added mass, linear and quadratic damping replace the prior's diagonal;
    the net weight sets the volume (``B = W - (W - B)``, the mass stays the prior's),
    the restoring moment ``W r_g - B r_b`` sets ``r_b`` (``r_g`` stays the prior's).
    """
    added = np.array(prior.added_mass)
    lin = np.array(prior.linear_damping)
    quad = np.array(prior.quadratic_damping)
    for i, d in enumerate(DOFS):
        added[i, i] = values[f'added_mass.{d}']
        lin[i, i] = values[f'linear_damping.{d}']
        quad[i] = values[f'quadratic_damping.{d}']
    W = prior.weight
    B = W - values['net_weight']
    if B <= 0.0:
        raise IdentificationError(f'net_weight {values["net_weight"]:.4g} N exceeds the '
                                  f'weight {W:.4g} N: check the mass')
    m = np.array([values[f'restoring_moment.{a}'] for a in 'xyz'])
    r_b = (W * np.asarray(prior.r_g) - m) / B
    return prior.replace(added_mass=added, linear_damping=lin, quadratic_damping=quad,
                         volume=B / (prior.rho * prior.gravity), r_b=r_b)


def simulate_velocity(vehicle, t, q, tau, nu, nu_dot, current=(0.0, 0.0, 0.0)):
    """
    Simulate each velocity component of a model over measured segments (RK4).

    For DOF ``i`` the model's equation ``i`` is integrated from the measured initial
    velocity while the other components (and their accelerations, through the
    off-diagonal inertia) are the measured ones: a per-DOF output-error prediction, so
    that a DOF the data did not identify does not spoil the prediction of the others.
    Attitude and wrench are held over each step.

    Parameters
    ----------
    vehicle : VehicleParams
        The model.
    t : array_like, shape (S, L)
        Uniform times of ``S`` segments of ``L`` samples (s).
    q : array_like, shape (S, L, 4)
        Measured attitude.
    tau : array_like, shape (S, L, 6)
        Applied wrench.
    nu, nu_dot : array_like, shape (S, L, 6)
        Measured (smoothed) velocity and its derivative.
    current : array_like, shape (3,) or (S, L, 3)
        World current (NED, m/s), constant or per sample.

    Returns
    -------
    ndarray, shape (S, L, 6)
        Simulated velocity (NaN after a divergence).

    """
    t = np.asarray(t, dtype=float)
    S, L = t.shape
    M = np.array(vehicle.M)
    M_RB = np.array(vehicle.M_RB)
    M_A = np.array(vehicle.added_mass)
    Dl = np.array(vehicle.linear_damping)
    dq = np.array(vehicle.quadratic_damping)
    W, B = vehicle.weight, vehicle.buoyancy
    mvec = W * np.asarray(vehicle.r_g) - B * np.asarray(vehicle.r_b)
    eye = np.eye(6, dtype=bool)
    cur = np.broadcast_to(np.asarray(current, dtype=float), (S, L, 3))
    out = np.full((S, L, 6), math.nan)
    X = np.array(nu[:, 0, :], dtype=float)       # (S, 6): run i integrates component i
    out[:, 0] = X
    Moff = M - np.diag(np.diag(M))
    Mdiag = np.diag(M)

    def accel(X, k, s):
        num = (1.0 - s) * nu[:, k] + s * nu[:, min(k + 1, L - 1)]           # (S, 6)
        ndm = (1.0 - s) * nu_dot[:, k] + s * nu_dot[:, min(k + 1, L - 1)]
        NU = np.repeat(num[:, None, :], 6, axis=1)                          # (S, 6, 6)
        NU[:, eye] = X
        qk = q[:, k]
        vc_b = _body_current(qk, cur[:, k])                                 # (S, 3)
        flat = NU.reshape(-1, 6)
        NUr = flat.copy()
        NUr[:, :3] -= np.repeat(vc_b, 6, axis=0)
        kz = np.repeat(_gravity_axis(qk), 6, axis=0)
        g = -np.hstack([(W - B) * kz, np.cross(mvec, kz)])
        nuc = np.zeros_like(flat)
        nuc[:, :3] = -np.cross(flat[:, 3:], NUr[:, :3] * 0.0 + np.repeat(vc_b, 6, axis=0))
        f = (_kirchhoff(M_RB, flat) + _kirchhoff(M_A, NUr) + NUr @ Dl.T
             + dq * np.abs(NUr) * NUr + g - nuc @ M_A.T)
        f = f.reshape(S, 6, 6)[:, eye]                                      # (S, 6)
        rhs = tau[:, k] - f - ndm @ Moff.T
        return rhs / Mdiag

    for k in range(L - 1):
        h = t[:, k + 1] - t[:, k]
        h = h[:, None]
        k1 = accel(X, k, 0.0)
        k2 = accel(X + 0.5 * h * k1, k, 0.5)
        k3 = accel(X + 0.5 * h * k2, k, 0.5)
        k4 = accel(X + h * k3, k, 1.0)
        X = X + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        X[~np.isfinite(X) | (np.abs(X) > 1e3)] = math.nan
        out[:, k + 1] = X
    return out
