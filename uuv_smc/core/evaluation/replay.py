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
Shadow replay: the controller core run offline over recorded odometry.

:class:`Replay` (built by :func:`load_replay` from a ``smc_controller`` parameters file)
computes the wrench a controller commands at each answered odometry sample;
:func:`replay_inputs` prepares those samples as the controller saw them (station keeping
at the first pose until the first trajectory) and :func:`replay_metrics` compares the
replayed wrench with the recorded one.
"""

import numpy as np

from uuv_smc.core.config import read_ros_params
from uuv_smc.core.evaluation.metrics import chattering_index
from uuv_smc.core.evaluation.reference import DESIRED_KEYS


class Replay:
    """
    The controller core run offline over recorded odometry (shadow mode).

    Built from a ``smc_controller`` parameters file by the node's builder
    (:func:`uuv_smc.core.control.builder.build_controller`: ``controller_type``, the gains
    ``smc.*`` or ``pid.*``, the nominal model of ``vehicle_config`` with the
    ``vehicle.*`` overrides, and the wrench limits of that vehicle's thrusters). Call it
    with NED/FRD arrays; the integral states are reset when a new trajectory message
    jumps away from the reference in force, by the node's rule
    (:func:`uuv_smc.core.geometry.state.reference_continues`).

    Parameters
    ----------
    params_path : str or os.PathLike
        The parameters file.
    controller_type : str, optional
        Overrides the file's ``controller_type`` (``-p controller_type:=pid``).

    """

    def __init__(self, params_path, controller_type=None):
        from uuv_smc.core.control.builder import build_controller
        built = build_controller(read_ros_params(params_path), controller_type)
        self.controller_type = built.controller_type
        self.vehicle = built.vehicle
        self.wrench_limits = built.wrench_limits
        self.allocator = built.allocator
        self.controller = built.controller
        self.source = str(params_path)

    def __call__(self, t, p, q, nu, desired, index, trajectories=()):
        """
        Return the wrench the controller commands at each sample, (N, 6) FRD.

        Parameters
        ----------
        t : ndarray, shape (N,)
            Odometry stamps (s), increasing.
        p, q, nu : ndarray
            NED position, NED/FRD attitude and FRD twist, (N, 3), (N, 4), (N, 6).
        desired : dict
            NED arrays ``p``, ``q``, ``v``, ``w``, ``a``, ``alpha`` at the samples.
        index : ndarray, shape (N,)
            Trajectory message in force (``-1``: station keeping).
        trajectories : sequence of SampledTrajectory
            The messages ``index`` refers to; at a change, the new one is compared with
            the reference in force at the previous stamp (without them every change
            resets the integral states).

        """
        from uuv_smc.core.geometry.state import DesiredState
        from uuv_smc.core.geometry.state import reference_continues
        ctrl = self.controller
        ctrl.reset()
        n = t.size
        tau = np.empty((n, 6))
        last_t = None
        last_index = None
        last_des = None
        for k in range(n):
            des = DesiredState(*(desired[key][k] for key in DESIRED_KEYS))
            if last_index is not None and index[k] != last_index:
                new = trajectories[index[k]] if index[k] < len(trajectories) else None
                # an untimed path cannot be sampled in time: a new one resets
                if new is None or getattr(new, 'geometric', False) or not \
                        reference_continues(last_des, new, last_t):
                    ctrl.reset_integral()
            last_index = index[k]
            last_des = des
            dt = 0.0 if last_t is None else t[k] - last_t
            last_t = t[k]
            tau[k] = ctrl.update(t[k], p[k], q[k], nu[k], des, dt).tau
        return tau


def load_replay(params_path, controller_type=None):
    """
    Build the offline replay of a controller from a ROS parameters file.

    Parameters
    ----------
    params_path : str or os.PathLike
        A ``--params-file`` of ``smc_controller`` (``<node>: ros__parameters: ...``)
        naming ``controller_type``, the gains and ``vehicle_config`` (nominal model).
    controller_type : str, optional
        Replay this controller type instead of the file's.

    Returns
    -------
    Replay
        ``replay(t, p, q, nu, desired, index) -> tau (N, 6)``, NED/FRD arrays.

    Raises
    ------
    UuvSmcError
        If the file, the vehicle or a gain is invalid (the message names it).

    """
    return Replay(params_path, controller_type)


def replay_inputs(run, answered):
    """
    Return the answered samples as the controller saw them: the arguments of a replay.

    Before the first trajectory the controller station keeps at the first answered pose
    (zero velocities and accelerations).

    Parameters
    ----------
    run : uuv_smc.core.evaluation.recorded.RecordedRun
        The recorded run.
    answered : uuv_smc.core.evaluation.answered.AnsweredOdometry
        The answered odometry and the reference in force.

    Returns
    -------
    tuple
        ``(t, p, q, nu, desired, index)`` of the answered samples, NED/FRD.

    """
    sel = answered.answered
    p, q = run.p[sel], run.q[sel]
    des = {k: v[sel].copy() for k, v in answered.desired.items()}
    hold = answered.index[sel] < 0
    if np.any(hold):
        for key in ('v', 'w', 'a', 'alpha'):
            des[key][hold] = 0.0
        des['p'][hold] = p[0]
        des['q'][hold] = q[0]
    return run.t[sel], p, q, run.nu[sel], des, answered.index[sel]


def matched_commands(tau_t, t):
    """
    Align recorded commands with samples by stamp (a command carries its odometry's).

    Parameters
    ----------
    tau_t : ndarray, shape (K,)
        Command stamps, increasing (same origin as ``t``).
    t : ndarray, shape (N,)
        Sample stamps.

    Returns
    -------
    tuple
        ``(idx, match)``: for each sample the nearest-above command and whether it
        carries the sample's stamp (within 1 us).

    """
    idx = np.clip(np.searchsorted(tau_t, t), 0, tau_t.size - 1)
    return idx, np.abs(tau_t[idx] - t) < 1e-6


def replay_metrics(ev, tau_r):
    """
    Return the metrics of a replayed wrench and its difference to the recorded one.

    Parameters
    ----------
    ev : uuv_smc.core.evaluation.recorded.BagEvaluation
        The evaluation (``t``, and ``tau_t``/``tau`` when a command was recorded).
    tau_r : ndarray, shape (N, 6)
        The replayed wrench at the samples ``ev.t``.

    Returns
    -------
    dict
        ``replay_force_rms_N``, ``replay_torque_rms_Nm``, ``replay_chattering`` and,
        over the samples with a recorded command, the RMS differences and their count.

    """
    out = {'replay_force_rms_N': float(np.sqrt(np.mean(np.sum(tau_r[:, :3] ** 2, axis=1)))),
           'replay_torque_rms_Nm': float(np.sqrt(np.mean(np.sum(tau_r[:, 3:] ** 2, axis=1))))}
    out.update({f'replay_{k}': v for k, v in chattering_index(tau_r).items()
                if k == 'chattering'})
    if ev.tau is not None and ev.tau.shape[0] > 0:
        # unmatched samples are ignored
        idx, match = matched_commands(ev.tau_t, ev.t)
        if np.any(match):
            d = tau_r[match] - ev.tau[idx[match]]
            out['replay_force_rms_diff_N'] = float(
                np.sqrt(np.mean(np.sum(d[:, :3] ** 2, axis=1))))
            out['replay_torque_rms_diff_Nm'] = float(
                np.sqrt(np.mean(np.sum(d[:, 3:] ** 2, axis=1))))
            out['replay_matched'] = int(np.count_nonzero(match))
    return out
