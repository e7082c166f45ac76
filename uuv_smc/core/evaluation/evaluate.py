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
Evaluate a recorded run: tracking, command and replay metrics from NED/FRD arrays.

:func:`evaluate_run` composes the steps on a
:class:`~uuv_smc.core.evaluation.recorded.RecordedRun`: the odometry the controller
answered and the reference in force (:mod:`~uuv_smc.core.evaluation.answered`), the
tracking metrics over the evaluation window (:func:`tracking_evaluation`), the recorded
command (:func:`add_wrench`), the sliding variable (:func:`add_sliding`) and, with a
:class:`~uuv_smc.core.evaluation.replay.Replay`, the shadow replay (:func:`add_replay`).
Metrics are those of :mod:`uuv_smc.core.evaluation.metrics`.
"""

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.evaluation.answered import answered_commands
from uuv_smc.core.evaluation.answered import answered_odometry
from uuv_smc.core.evaluation.answered import check_dropped
from uuv_smc.core.evaluation.metrics import attitude_errors
from uuv_smc.core.evaluation.metrics import tracking_metrics
from uuv_smc.core.evaluation.metrics import wrench_metrics
from uuv_smc.core.evaluation.recorded import BagEvaluation
from uuv_smc.core.evaluation.replay import replay_inputs
from uuv_smc.core.evaluation.replay import replay_metrics
from uuv_smc.core.evaluation.replay_checks import replay_saturation_warnings


def evaluate_run(run, settle_time=0.0, wrench_limits=None, replay=None, label='',
                 allocator=None):
    """
    Evaluate one recorded run.

    Parameters
    ----------
    run : uuv_smc.core.evaluation.recorded.RecordedRun
        The run in NED/FRD (its ``notes`` start the evaluation's notes).
    settle_time : float
        Seconds at the start of the tracked run left out of every metric (s).
    wrench_limits : array_like, shape (6,), optional
        Per-axis wrench limits for the time at saturation (detected when omitted).
    replay : callable, optional
        ``replay(t, p, q, nu, desired, index, trajectories) -> tau (N, 6)``, NED/FRD,
        over the odometry the controller answered (``index``: trajectory message in
        force, -1 while station keeping); see
        :class:`uuv_smc.core.evaluation.replay.Replay`.
    allocator : uuv_smc.core.model.thrusters.ThrusterAllocator, optional
        The thrusters behind ``wrench_limits``: a command with a thrust at its limit
        also counts as saturated (the controller's roll/pitch-first cut).
    label : str
        Column name in the table.

    Returns
    -------
    BagEvaluation
        The metrics and series.

    Raises
    ------
    UuvSmcError
        If no reference is valid, or no odometry sample can be evaluated (all before the
        trajectory, or all inside the settle time), or the stamps are mostly out of order.

    """
    notes = list(run.notes)
    if not run.trajectories:
        raise UuvSmcError(f'{run.path}: no valid trajectory message ({run.rejected[0]})')
    answered = answered_odometry(run, settle_time)
    check_dropped(run.path, answered, notes)
    ev = tracking_evaluation(run, answered, settle_time, label, notes)
    ev.metrics.update(run.info)
    add_wrench(ev, answered_commands(run.wrench, run.t, run.log_t, ev.notes),
               run.t[answered.window], wrench_limits, allocator)
    add_sliding(ev, run.sliding_log_t, run.sliding, run.log_t[answered.window])
    if replay is not None:
        add_replay(ev, replay, run, answered)
    return ev


def tracking_evaluation(run, answered, settle_time, label, notes):
    """
    Compute the tracking metrics over the evaluation window.

    Parameters
    ----------
    run : uuv_smc.core.evaluation.recorded.RecordedRun
        The recorded run.
    answered : uuv_smc.core.evaluation.answered.AnsweredOdometry
        From :func:`~uuv_smc.core.evaluation.answered.answered_odometry`.
    settle_time : float
        The settle time (s), reported.
    label : str
        Column name in the table.
    notes : list of str
        Notes of the evaluation (kept by reference, later steps append to it).

    Returns
    -------
    BagEvaluation
        Message counts and tracking metrics, the NED/FRD series of the window.

    """
    window = answered.window
    t = run.t
    p, q = run.p[window], run.q[window]
    des = {k: v[window] for k, v in answered.desired.items()}
    tw = t[window]
    res = {
        'odom_messages': int(t.size),
        'trajectory_messages': int(run.trajectory_messages),
        'trajectories_rejected': len(run.rejected),
        'dropped_invalid': int(np.count_nonzero(~answered.valid)),
        'dropped_out_of_order': int(np.count_nonzero(answered.valid & ~answered.answered)),
        'before_trajectory': int(np.count_nonzero(answered.answered & (answered.index < 0))),
        'transient_skipped_s': float(settle_time),
        'start_time_s': float(tw[0]),
    }
    res.update(tracking_metrics(tw, p, q, des['p'], des['q']))
    return BagEvaluation(label=label, path=run.path, convention=run.convention,
                         convention_source=run.convention_source, metrics=res,
                         t=tw - tw[0], p=p, q=q, p_d=des['p'], q_d=des['q'],
                         e_p=p - des['p'], e_att=attitude_errors(q, des['q']), notes=notes)


def add_wrench(ev, wrench, t_window, wrench_limits=None, allocator=None):
    """
    Add the recorded wrench and its metrics (effort, chattering, saturation) to ``ev``.

    Parameters
    ----------
    ev : BagEvaluation
        Updated in place (``tau_t``, ``tau``, metrics, notes).
    wrench : uuv_smc.core.evaluation.recorded.CommandSeries or None
        The recorded command (FRD), stamped.
    t_window : ndarray
        Stamps of the evaluated odometry (s); commands stamped inside count.
    wrench_limits : array_like, shape (6,), optional
        Per-axis limits for the time at saturation (detected when omitted).
    allocator : uuv_smc.core.model.thrusters.ThrusterAllocator, optional
        The thrusters behind ``wrench_limits``
        (:func:`uuv_smc.core.evaluation.metrics.saturation`).

    """
    if wrench is None:
        ev.notes.append('no cmd_wrench topic: effort, chattering and saturation not computed')
        return
    finite = np.all(np.isfinite(wrench.tau), axis=1)
    if not np.all(finite):
        ev.notes.append(f'{int(np.count_nonzero(~finite))} non-finite cmd_wrench '
                        'message(s) ignored')
    order = np.argsort(wrench.t[finite], kind='stable')
    wt = wrench.t[finite][order]
    tau = wrench.tau[finite][order]
    sel = (wt >= t_window[0]) & (wt <= t_window[-1])
    if not np.any(sel):
        ev.notes.append('no cmd_wrench inside the evaluated time window')
        return
    ev.metrics.update(wrench_metrics(wt[sel], tau[sel], wrench_limits, allocator))
    ev.tau_t = wt[sel] - t_window[0]
    ev.tau = tau[sel]


def add_sliding(ev, log_t, values, log_window):
    """
    Add the recorded sliding variable and its RMS to ``ev``.

    Parameters
    ----------
    ev : BagEvaluation
        Updated in place (``s_t``, ``s``, ``sliding_rms``).
    log_t, values : ndarray or None
        Log times (L,) and values (L, 6) of the controller's ``sliding_surface``.
    log_window : ndarray
        Log times of the evaluated odometry (s); values logged inside count.

    """
    if log_t is None:
        return
    log0, log1 = float(log_window[0]), float(log_window[-1])
    sel = (log_t >= log0) & (log_t <= log1)
    if np.any(sel):
        ev.s_t = log_t[sel] - log0
        ev.s = values[sel]
        sn = np.linalg.norm(np.nan_to_num(ev.s), axis=1)
        ev.metrics['sliding_rms'] = float(np.sqrt(np.mean(sn * sn)))


def add_replay(ev, replay, run, answered):
    """
    Replay a controller over the answered odometry and compare it with the recording.

    The replay runs over every odometry message the controller answered (the settle time
    only trims the comparison), station keeping at the first pose until the first
    trajectory as the controller does, so its states evolve as they did live.

    Parameters
    ----------
    ev : BagEvaluation
        Updated in place (``tau_replay``, ``replay_*`` metrics, a note, warnings).
    replay : callable
        ``replay(t, p, q, nu, desired, index, trajectories) -> tau (N, 6)``, NED/FRD.
    run : uuv_smc.core.evaluation.recorded.RecordedRun
        The recorded run.
    answered : uuv_smc.core.evaluation.answered.AnsweredOdometry
        From :func:`~uuv_smc.core.evaluation.answered.answered_odometry`.

    """
    tau_r = np.asarray(replay(*replay_inputs(run, answered),
                              [traj for _, traj in run.trajectories]),
                       dtype=float)[answered.window[answered.answered]]
    ev.tau_replay = tau_r
    ev.notes.append(f'replay: {getattr(replay, "controller_type", "?")} controller from '
                    f'{getattr(replay, "source", "?")}')
    ev.metrics.update(replay_metrics(ev, tau_r))
    ev.notes += replay_saturation_warnings(ev, replay)
