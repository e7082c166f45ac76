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
What the controller answered in a recorded run: the odometry it used, the commands' stamps.

The controller drops odometry with non-finite values or a (near) zero quaternion, and
odometry whose stamp is not newer than the last accepted one; it station keeps until the
first trajectory message. :func:`answered_odometry` reproduces that selection on the
recorded arrays and picks the samples to evaluate, :func:`check_dropped` refuses a run
whose stamps are mostly out of order, :func:`answered_commands` (with
:func:`answering_stamps`) stamps commands without a header with the odometry they answer,
and :func:`held_command` holds a command between its stamps, as the vehicle applies it.
"""

from dataclasses import dataclass
from dataclasses import replace
import math

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.evaluation.reference import reference_at

#: Refuse a run when more than this fraction of its odometry is out of order: the stamps
#: are shuffled or merged, and a score on the rest would describe another run.
MAX_OUT_OF_ORDER = 0.1
#: ... and more than this many (a few late messages in a short bag are only warned about).
MIN_OUT_OF_ORDER = 10
#: Smallest usable quaternion norm (the controller's, :mod:`uuv_smc.nodes.conversions`).
MIN_QUAT_NORM = 1e-6


@dataclass
class AnsweredOdometry:
    """The odometry as the controller answered it, and the reference in force (masks (N,))."""

    qn: np.ndarray        #: attitude quaternion norms
    valid: np.ndarray     #: finite values and a usable quaternion
    answered: np.ndarray  #: valid and newer than the last accepted stamp
    index: np.ndarray     #: trajectory message in force (-1 before the first)
    desired: dict         #: NED reference arrays sampled at the stamps (:func:`reference_at`)
    window: np.ndarray    #: answered, tracked and past the settle time: what is evaluated


def answered_odometry(run, settle_time):
    """
    Select the odometry the controller answered and the samples to evaluate.

    The evaluation window starts ``settle_time`` after the first tracked sample.

    Parameters
    ----------
    run : uuv_smc.core.evaluation.recorded.RecordedRun
        The recorded run (odometry arrays and the trajectories in force).
    settle_time : float
        Seconds left out at the start of tracking (s).

    Returns
    -------
    AnsweredOdometry
        The masks, the trajectory index and the reference of every message.

    Raises
    ------
    UuvSmcError
        If no message follows the first trajectory, the settle time is invalid, or no
        tracked sample remains after it.

    """
    path, t, qn = run.path, run.t, run.q_norm
    valid = (np.all(np.isfinite(run.p), axis=1) & np.all(np.isfinite(run.nu), axis=1)
             & np.isfinite(qn) & (qn >= MIN_QUAT_NORM))
    newest = np.maximum.accumulate(np.where(valid, t, -np.inf))
    answered = valid.copy()
    answered[1:] &= t[1:] > newest[:-1]
    untimed = any(getattr(traj, 'geometric', False) for _, traj in run.trajectories)
    index, desired = reference_at(run.trajectories, t, run.log_t, run.p if untimed else None)
    tracked = answered & (index >= 0)
    if not np.any(tracked):
        raise UuvSmcError(f'{path}: no odometry message after the first trajectory '
                          'message; nothing to evaluate')
    t_first = float(t[tracked][0])
    if settle_time < 0.0 or not math.isfinite(settle_time):
        raise UuvSmcError(f'settle time must be a finite value >= 0, got {settle_time}')
    window = tracked & (t >= t_first + settle_time)
    if not np.any(window):
        tracked_s = float(t[tracked][-1]) - t_first
        raise UuvSmcError(f'{path}: no tracked sample after the settle time of '
                          f'{settle_time:g} s (tracked for {tracked_s:.3g} s)')
    return AnsweredOdometry(qn=qn, valid=valid, answered=answered, index=index,
                            desired=desired, window=window)


def check_dropped(path, answered, notes):
    """
    Warn about dropped odometry; refuse a run whose stamps are mostly out of order.

    Parameters
    ----------
    path : str
        The recording (for messages).
    answered : AnsweredOdometry
        From :func:`answered_odometry`.
    notes : list of str
        Gets a ``'warning: '`` note when messages were dropped.

    Raises
    ------
    UuvSmcError
        If more than :data:`MAX_OUT_OF_ORDER` of the messages (and more than
        :data:`MIN_OUT_OF_ORDER`) are out of order.

    """
    n = answered.valid.size
    invalid = int(np.count_nonzero(~answered.valid))
    late = int(np.count_nonzero(answered.valid & ~answered.answered))
    if late > max(MAX_OUT_OF_ORDER * n, MIN_OUT_OF_ORDER):
        raise UuvSmcError(
            f'{path}: {late} of {n} odometry messages have a stamp not newer than an '
            f'earlier one (shuffled or merged recording?); not evaluated')
    if invalid or late:
        notes.append(f'warning: {invalid} invalid and {late} out-of-order odometry '
                     f'message(s) of {n} dropped as the controller would')


def answered_commands(wrench, t, log_t, notes):
    """
    Stamp unstamped commands (``geometry_msgs/Wrench``) with the odometry they answer.

    Each command gets the stamp of the last odometry message received (log time) up to
    it; commands before the first odometry are dropped. Stamped commands are returned
    as they are.

    Parameters
    ----------
    wrench : uuv_smc.core.evaluation.recorded.CommandSeries or None
        The recorded commands.
    t, log_t : ndarray, shape (N,)
        Odometry stamps and log times (s).
    notes : list of str
        Gets a note when commands were stamped.

    Returns
    -------
    uuv_smc.core.evaluation.recorded.CommandSeries or None
        Commands with ``t`` the stamp of the odometry they answer.

    """
    if wrench is None or wrench.stamped:
        return wrench
    stamps, keep = answering_stamps(t, log_t, wrench.log_t)
    notes.append(f'unstamped wrench (geometry_msgs/Wrench): each of {int(keep.sum())} '
                 'commands stamped with the last odometry received before it')
    return replace(wrench, t=stamps, log_t=wrench.log_t[keep], tau=wrench.tau[keep],
                   stamped=True)


def answering_stamps(t, log_t, cmd_log_t):
    """
    Return the stamp of the odometry each unstamped command answers.

    A command answers the last odometry message received (log time) up to it.

    Parameters
    ----------
    t, log_t : ndarray, shape (N,)
        Odometry stamps and log times (s), log times increasing.
    cmd_log_t : ndarray, shape (K,)
        Log times of the commands (s).

    Returns
    -------
    tuple
        ``(stamps, keep)``: the stamps of the commands kept, and the mask (K,) of the
        commands received after the first odometry (the others answer none).

    """
    idx = np.searchsorted(log_t, cmd_log_t, side='right') - 1
    keep = idx >= 0
    return t[idx[keep]], keep


def held_command(t, t_cmd, cmd, allocation=None):
    """
    Return the command in force at each time: each held until the next (zero-order hold).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times (s).
    t_cmd : ndarray, shape (K,)
        Command stamps (s), increasing, K >= 1.
    cmd : ndarray, shape (K, 6) or (K, n)
        Body wrench commands (FRD), or per-thruster thrusts with ``allocation``.
    allocation : ndarray, shape (6, n), optional
        Allocation matrix mapping thrusts to the body wrench (``tau = B u``).

    Returns
    -------
    ndarray, shape (N, 6)
        The commanded wrench at the samples, zero before the first command.

    """
    if allocation is not None:
        cmd = cmd @ np.asarray(allocation).T
    k = np.clip(np.searchsorted(t_cmd, t + 1e-9, side='right') - 1, 0, None)
    return np.where((t >= t_cmd[0])[:, None], cmd[k], 0.0)
