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
The contract's topics and message types, and the ROS 2 Jazzy type store of ``rosbags``.

Shared by :mod:`uuv_smc.bag.writer` and :mod:`uuv_smc.bag.reader`; needs neither rclpy nor
a ROS install.
"""

ODOMETRY = 'nav_msgs/msg/Odometry'
TRAJECTORY = 'trajectory_msgs/msg/MultiDOFJointTrajectory'
WRENCH = 'geometry_msgs/msg/WrenchStamped'
WRENCH_PLAIN = 'geometry_msgs/msg/Wrench'
FLOAT_ARRAY = 'std_msgs/msg/Float64MultiArray'
PATH = 'nav_msgs/msg/Path'
POSE_STAMPED = 'geometry_msgs/msg/PoseStamped'
POSE_COVARIANCE = 'geometry_msgs/msg/PoseWithCovarianceStamped'
TWIST_STAMPED = 'geometry_msgs/msg/TwistStamped'
TWIST_COVARIANCE = 'geometry_msgs/msg/TwistWithCovarianceStamped'
CLOCK = 'rosgraph_msgs/msg/Clock'
#: ``--trajectory-topic none`` / ``read_bag(trajectory_topic='none')``: no reference
#: topic; the state is evaluated against its first pose held (``BagData.reference_type``)
NO_REFERENCE = 'none'
DIAGNOSTICS = 'diagnostic_msgs/msg/DiagnosticArray'

#: Message type of each contract topic, by basename.
TOPIC_TYPES = {
    'odom': ODOMETRY,
    'trajectory': TRAJECTORY,
    'cmd_wrench': WRENCH,
    'thruster_cmd': FLOAT_ARRAY,
    'waypoints': PATH,
    'goal_pose': POSE_STAMPED,
    'clock': CLOCK,
    'sliding_surface': FLOAT_ARRAY,
    'tracking_error': FLOAT_ARRAY,
    'control_terms': FLOAT_ARRAY,
    'path': PATH,
    'desired_pose': POSE_STAMPED,
    'diagnostics': DIAGNOSTICS,
}

#: Message types :func:`uuv_smc.bag.reader.read_bag` accepts for each stream it reads
#: (first: the contract's): the measured state, the reference, the commands.
STREAM_TYPES = {
    'odom': (ODOMETRY, POSE_STAMPED, POSE_COVARIANCE),
    'trajectory': (TRAJECTORY, PATH, POSE_STAMPED, POSE_COVARIANCE, ODOMETRY),
    'velocity': (TWIST_COVARIANCE, TWIST_STAMPED),
    'cmd_wrench': (WRENCH, WRENCH_PLAIN),
    'thruster_cmd': (FLOAT_ARRAY,),
    'sliding_surface': (FLOAT_ARRAY,),
    'tracking_error': (FLOAT_ARRAY,),
}

#: What each stream :func:`uuv_smc.bag.reader.read_bag` reads is, in its error messages.
STREAM_ROLES = {'odom': 'state', 'trajectory': 'reference', 'cmd_wrench': 'commands',
                'thruster_cmd': 'thrust commands', 'sliding_surface': 'sliding surface',
                'tracking_error': 'tracking error', 'velocity': 'measured velocity'}


def check_not_taken(path, role, name, taken, flags):
    """
    Refuse a topic picked for a second stream (``--trajectory-topic /odom``).

    Parameters
    ----------
    path : str or os.PathLike
        The bag, for the message.
    role : str
        The stream being picked (a key of :data:`STREAM_TYPES`).
    name : str
        The topic picked for it.
    taken : dict
        The topics of the streams picked before, by role.
    flags : dict
        The command-line flag naming each stream's topic, by role.

    Raises
    ------
    uuv_smc.core.errors.BagError
        If ``name`` is already the topic of another stream: says which, and the types the
        stream accepts.

    """
    from uuv_smc.core.errors import BagError

    for other, topic in taken.items():
        if topic == name:
            raise BagError(
                f'{path}: topic {name!r} is the {STREAM_ROLES[other]} '
                f'({flags.get(other, "by its name")}); it cannot also be the '
                f'{STREAM_ROLES[role]} ({flags.get(role, "by its name")}), which is a topic '
                f'of its own, of type {" or ".join(STREAM_TYPES[role])}')


#: Topics recorded by default (relative names, so a node namespace applies).
DEFAULT_TOPICS = (
    'odom', 'trajectory', 'cmd_wrench', 'thruster_cmd', 'waypoints', 'goal_pose',
    'smc_controller/sliding_surface', 'smc_controller/tracking_error',
    'smc_controller/control_terms',
)

#: Topics the recorder subscribes to as transient local (latched) so a late start works.
LATCHED_TOPICS = frozenset({'trajectory', 'waypoints', 'path'})

_TYPESTORE = None


def typestore():
    """
    Return the ROS 2 Jazzy message type store, created on first use.

    Returns
    -------
    rosbags.typesys.store.Typestore
        Message classes, (de)serializers, definitions and hashes of ROS 2 Jazzy.

    """
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import get_typestore
        from rosbags.typesys import Stores
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def topic_basename(topic):
    """Return the last component of a topic name (``'/bluerov2/odom'`` -> ``'odom'``)."""
    return str(topic).rstrip('/').rsplit('/', 1)[-1]
