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
A measured velocity for a pose-only state (``--velocity-topic``).

A ``PoseStamped`` / ``PoseWithCovarianceStamped`` state carries no twist; without a
velocity topic :func:`uuv_smc.bag.reader.read_bag` derives one from the poses
(:func:`uuv_smc.core.smoothing.pose_velocities`). With one, :func:`twist_at_poses`
interpolates the measured ``TwistStamped`` / ``TwistWithCovarianceStamped`` linearly at
the pose stamps instead (header stamps both); a pose outside the span of the valid
twists gets no velocity (NaN: the evaluator drops and counts it, as the controller
would drop odometry without a twist). The twist stays in the frame of its messages (the
body frame by default; ``--twist-frame world`` rotates it like an odometry twist).
"""

import numpy as np

from uuv_smc.bag.topics import topic_basename
from uuv_smc.bag.topics import TWIST_COVARIANCE
from uuv_smc.bag.topics import typestore
from uuv_smc.core.errors import BagError

#: Prefix of ``OdometrySeries.twist_source`` for a twist interpolated from a velocity
#: topic (a recorded twist: ``--twist-frame`` applies to it).
MEASURED = 'measured: '


def twist_decoder(msgtype):
    """
    Return a decoder of twist messages: ``raws -> (t, twist (N, 6), [(frame_id, '')])``.

    Parameters
    ----------
    msgtype : str
        ``TwistStamped`` or ``TwistWithCovarianceStamped``.

    Returns
    -------
    callable
        The decoder of one chunk of serialized messages.

    """
    def decode(raws):
        ts = typestore()
        t = np.empty(len(raws))
        twist = np.empty((len(raws), 6))
        frames = {}
        for i, raw in enumerate(raws):
            m = ts.deserialize_cdr(raw, msgtype)
            tw = m.twist.twist if msgtype == TWIST_COVARIANCE else m.twist
            t[i] = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
            twist[i] = (tw.linear.x, tw.linear.y, tw.linear.z,
                        tw.angular.x, tw.angular.y, tw.angular.z)
            frames.setdefault((m.header.frame_id, ''))
        return t, twist, list(frames)
    return decode


def twist_at_poses(odom, t_twist, twist, topic, msgtype, path):
    """
    Fill ``odom.nu`` with the measured twist interpolated at the pose stamps.

    Parameters
    ----------
    odom : uuv_smc.bag.reader.OdometrySeries
        The pose-only state (``nu`` NaN); updated in place (``nu``, ``twist_source``).
    t_twist : ndarray, shape (K,)
        Header stamps of the twist messages (s).
    twist : ndarray, shape (K, 6)
        The twists ``[v; omega]`` in the frame of their messages.
    topic, msgtype : str
        The velocity topic and its type (for the report).
    path : str or os.PathLike
        The bag, for the messages.

    Returns
    -------
    int
        The number of poses outside the span of the twists (left without a velocity).

    Raises
    ------
    BagError
        If fewer than 2 twist messages with distinct stamps are valid.

    """
    good = np.isfinite(t_twist) & np.all(np.isfinite(twist), axis=1)
    stamps, first = np.unique(t_twist[good], return_index=True)
    if stamps.size < 2:
        raise BagError(f'{path}: velocity topic {topic!r} needs at least 2 valid twists '
                       f'with distinct stamps, got {stamps.size}')
    values = twist[good][first]
    t = odom.t
    inside = np.isfinite(t) & (t >= stamps[0]) & (t <= stamps[-1])
    nu = np.full((t.size, 6), np.nan)
    for k in range(6):
        nu[inside, k] = np.interp(t[inside], stamps, values[:, k])
    odom.nu = nu
    outside = int(np.count_nonzero(~inside))
    odom.twist_source = (f'{MEASURED}{topic} ({topic_basename(msgtype)}) interpolated '
                         'linearly at the pose stamps'
                         + (f'; {outside} pose(s) outside its span have no velocity'
                            if outside else ''))
    return outside
