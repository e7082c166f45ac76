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
The plan in force as a ``nav_msgs/Path`` (``trajectory_generator``'s ``~/path``).

For visualisation (RViz) and bags: the poses of the published trajectory, decimated
evenly to at most :data:`MAX_POSES` (first and last kept), each stamped with the time it
applies, in the world frame and the node's frame convention (the conversions of the
trajectory output, :mod:`uuv_smc.nodes.conversions`).
"""

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np

from uuv_smc.core.geometry import frames
from uuv_smc.nodes import conversions

#: Most poses in one ``~/path`` message.
MAX_POSES = 1000


def decimate(n, max_n=MAX_POSES):
    """
    Return at most ``max_n`` evenly spread indices into ``n`` items, first and last kept.

    Parameters
    ----------
    n : int
        Number of items (>= 0).
    max_n : int
        Largest number of indices (>= 2).

    Returns
    -------
    ndarray of int
        Strictly increasing indices; all of ``range(n)`` when ``n <= max_n``.

    """
    if max_n < 2:
        raise ValueError(f'max_n must be >= 2, got {max_n}')
    if n <= max_n:
        return np.arange(n)
    # Spacing (n - 1) / (max_n - 1) >= 1: rounding keeps the indices distinct.
    return np.round(np.linspace(0, n - 1, max_n)).astype(np.int64)


def make_path(t0_ns, t, p, q, frame_config, max_poses=MAX_POSES):
    """
    Build the ``nav_msgs/Path`` of a sampled plan.

    Parameters
    ----------
    t0_ns : int
        ``header.stamp`` of the path (the plan's t0, as the trajectory's), ns.
    t : ndarray, shape (N,)
        Absolute times of the samples (s): each pose's ``header.stamp``.
    p, q : ndarray, shape (N, 3), (N, 4)
        Desired positions and attitudes ``[w, x, y, z]`` in world NED.
    frame_config : uuv_smc.nodes.common.FrameConfig
        Convention and world frame id of the message.
    max_poses : int
        Most poses kept (:func:`decimate`).

    Returns
    -------
    nav_msgs.msg.Path
        The path.

    """
    keep = decimate(len(t), max_poses)
    p_out, q_out = frames.pose_from_ned_frd(np.asarray(p)[keep], np.asarray(q)[keep],
                                            frame_config.convention)
    stamps = np.round(np.asarray(t, dtype=float)[keep] * conversions.NS_PER_S)
    msg = Path()
    conversions.fill_stamp(msg.header.stamp, int(t0_ns))
    msg.header.frame_id = frame_config.world_frame
    poses = []
    for i in range(len(keep)):
        stamped = PoseStamped()
        conversions.fill_stamp(stamped.header.stamp, int(stamps[i]))
        stamped.header.frame_id = frame_config.world_frame
        conversions.fill_pose(stamped.pose, p_out[i], q_out[i])
        poses.append(stamped)
    msg.poses = poses
    return msg
