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
The input and the output of an offline evaluation, as plain NED/FRD arrays.

:class:`RecordedRun` is what the evaluation reads: a recording (a rosbag2 bag, converted
once by :mod:`uuv_smc.tools.bag_input`) in the core's frames, world NED and body FRD.
:class:`BagEvaluation` is what it returns: the metrics and the series of the evaluated
samples (for the table, the JSON and the plots).
"""

from dataclasses import dataclass
from dataclasses import field

import numpy as np


@dataclass
class CommandSeries:
    """Commanded body wrench of a recording, FRD (one row per message)."""

    t: np.ndarray            #: (K,) stamps (s); log times when not ``stamped``
    log_t: np.ndarray        #: (K,) receive (log) times (s)
    tau: np.ndarray          #: (K, 6) [force; moment] FRD (N, N m)
    #: False for commands without a header: each then answers the odometry received last
    #: before it (:func:`uuv_smc.core.evaluation.answered.answered_commands`)
    stamped: bool = True


@dataclass
class RecordedRun:
    """
    A recorded closed-loop run in the core's frames.

    Rows of the odometry arrays are the recorded messages in log order, invalid ones
    included (the evaluation drops them as the controller does): ``q`` is NaN where the
    recorded quaternion is unusable (its norm ``q_norm`` non-finite or below 1e-6).
    """

    path: str                #: the recording (named in messages)
    convention: str          #: frame convention of the recording
    convention_source: str   #: how it was chosen (given, inferred from which frame ids)
    t: np.ndarray            #: (N,) odometry stamps (s)
    log_t: np.ndarray        #: (N,) odometry receive (log) times (s)
    p: np.ndarray            #: (N, 3) NED position (m)
    q: np.ndarray            #: (N, 4) NED/FRD unit attitude ``[w, x, y, z]``
    nu: np.ndarray           #: (N, 6) FRD body twist ``[v; omega]``
    q_norm: np.ndarray       #: (N,) norm of each recorded quaternion
    #: ``(log_t, trajectory)`` of each reference in force, log-time order: a
    #: :class:`~uuv_smc.core.trajectory.sampled.SampledTrajectory` (world NED) or an untimed
    #: :class:`~uuv_smc.core.trajectory.polyline.PolylineReference`
    trajectories: list
    rejected: list = field(default_factory=list)  #: reference messages refused, reasons
    trajectory_messages: int = 0                   #: reference messages recorded
    wrench: CommandSeries = None                   #: the recorded command, if any
    sliding_log_t: np.ndarray = None               #: (L,) sliding variable log times (s)
    sliding: np.ndarray = None                     #: (L, 6) sliding variable
    info: dict = field(default_factory=dict)       #: descriptive entries of the metrics
    notes: list = field(default_factory=list)      #: notes on the input, in order


@dataclass
class BagEvaluation:
    """Metrics and the NED/FRD time series of one evaluated recording (used by the plots)."""

    label: str
    path: str
    convention: str
    convention_source: str
    metrics: dict
    t: np.ndarray                  #: (N,) time since the first evaluated sample (s)
    p: np.ndarray                  #: (N, 3) NED position (m)
    q: np.ndarray                  #: (N, 4) attitude (NED/FRD)
    p_d: np.ndarray                #: (N, 3) reference position
    q_d: np.ndarray                #: (N, 4) reference attitude
    e_p: np.ndarray                #: (N, 3) position error (m)
    e_att: np.ndarray              #: (N,) attitude error (rad)
    tau_t: np.ndarray = None       #: (K,) command times, same origin as ``t``
    tau: np.ndarray = None         #: (K, 6) recorded wrench, FRD
    tau_replay: np.ndarray = None  #: (N, 6) replayed wrench, FRD (``--replay``)
    s_t: np.ndarray = None         #: (L,) sliding variable times (log time, same origin)
    s: np.ndarray = None           #: (L, 6) sliding variable
    notes: list = field(default_factory=list)
