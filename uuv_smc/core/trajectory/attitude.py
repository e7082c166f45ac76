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
The planner's attitude decomposition ``q = Qz(psi) * A`` (yaw times tilt).

Built on the quaternion algebra of :mod:`uuv_smc.core.geometry.rotations`.
"""

import math

import numpy as np

from uuv_smc.core.geometry.rotations import quat_yaw
from uuv_smc.core.geometry.rotations import wrap_angle
from uuv_smc.core.geometry.rotations_batch import quat_conjugate_many
from uuv_smc.core.geometry.rotations_batch import quat_exp_many
from uuv_smc.core.geometry.rotations_batch import quat_from_yaw_many
from uuv_smc.core.geometry.rotations_batch import quat_log_many
from uuv_smc.core.geometry.rotations_batch import quat_multiply_many


def split_attitude(q, psi_hint=None):
    """
    Split ``q = Qz(psi) * A`` with ``A`` a roll/pitch part having ``A[0] >= 0``.

    ``psi`` is the ZYX yaw, moved by multiples of 2 pi towards ``psi_hint``; the exact
    sign of ``q`` is kept (``Qz(psi) * A == q``, not ``-q``).
    """
    q = np.asarray(q, dtype=float)
    psi = quat_yaw(q)
    if psi_hint is not None:
        psi = psi_hint + float(wrap_angle(psi - psi_hint))
    tilt = quat_multiply_many(quat_conjugate_many(quat_from_yaw_many(psi)), q)
    if tilt[0] < 0.0:
        psi += 2.0 * math.pi if (psi_hint is None or psi <= psi_hint) else -2.0 * math.pi
        tilt = quat_multiply_many(quat_conjugate_many(quat_from_yaw_many(psi)), q)
    return psi, tilt


def chain_tilts(A):
    """
    Chain the tilt rotations between consecutive knot tilts.

    Segment ``k`` turns from its start tilt about the fixed body axis ``r_k / |r_k|`` by
    ``|r_k|``; the start of segment ``k + 1`` is the end of segment ``k``, so rounding does
    not accumulate.

    Parameters
    ----------
    A : array_like, shape (K + 1, 4)
        Knot tilt quaternions.

    Returns
    -------
    starts : ndarray, shape (K, 4)
        Tilt ``A_k`` at the start of every segment.
    rvec : ndarray, shape (K, 3)
        Rotation vectors ``r_k = log(conj(A_k) * A_{k+1})`` (zero for a yaw-only plan).
    end : ndarray, shape (4,)
        Tilt at the end of the last segment.

    """
    A = np.array(A, dtype=float)
    if np.all(A == np.array([1.0, 0.0, 0.0, 0.0])):   # yaw only: no tilt anywhere
        return A[:-1].copy(), np.zeros((len(A) - 1, 3)), A[-1].copy()
    starts = np.empty((len(A) - 1, 4))
    rvec = np.empty((len(A) - 1, 3))
    cur = A[0]
    for k in range(len(A) - 1):
        starts[k] = cur
        rvec[k] = quat_log_many(quat_multiply_many(quat_conjugate_many(cur), A[k + 1]))
        cur = quat_multiply_many(cur, quat_exp_many(rvec[k]))
    return starts, rvec, cur
