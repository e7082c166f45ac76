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
What an identification produces: the parameter names, the result and its error.

:data:`PARAMETER_NAMES` are the 22 numbers :func:`~uuv_smc.core.identification.fit.identify`
fits (per DOF the added mass, the linear and quadratic damping, and the restoring terms);
:class:`IdentificationResult` holds their values, standard errors and the verdict per DOF.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError

__all__ = ['IdentificationError', 'IdentificationResult', 'DOFS', 'PARAMETER_NAMES',
           'FIXABLE_NAMES', 'Z95']

DOFS = ('surge', 'sway', 'heave', 'roll', 'pitch', 'yaw')
PARAMETER_NAMES = tuple(
    [f'added_mass.{d}' for d in DOFS] + [f'linear_damping.{d}' for d in DOFS]
    + [f'quadratic_damping.{d}' for d in DOFS]
    + ['net_weight', 'restoring_moment.x', 'restoring_moment.y', 'restoring_moment.z'])
#: Names ``--fix`` accepts besides :data:`PARAMETER_NAMES`.
FIXABLE_NAMES = ('mass', 'volume', 'current.north', 'current.east')
#: 95 % two-sided normal quantile: intervals are value +- Z95 * standard error.
Z95 = 1.959964


class IdentificationError(UuvSmcError):
    """The data cannot be identified (too short, non-finite, unknown names, ...)."""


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
