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
The sensor topics of ``plant_simulator``: its ``sensors.*`` parameters and publishers.

With ``sensors.enabled`` the node runs a :class:`uuv_smc.core.model.sensor_suite.SensorSuite`
on the true state after every odometry it publishes, and publishes what it returns on
``imu``, ``dvl``, ``depth`` and ``position_fix``, and on ``water_track`` (the DVL's
velocity through the water, ``TwistWithCovarianceStamped`` like ``dvl``) when
``sensors.water_track.enabled`` (message layout:
:mod:`uuv_smc.nodes.sensor_conversions`). Each message is stamped with the time its
measurement describes: in lockstep that is the step's time t, except a ``position_fix``
(or any sensor given a ``latency``), stamped with the earlier time it describes; ``imu``
is published last. In realtime the suite runs at each tick on plant time, so each
sensor publishes at its own rate (at most one message per tick), stamped on the node
clock. Scheduled ``dropouts`` windows are in plant time (s since the start).
"""

from geometry_msgs.msg import PoseWithCovarianceStamped
from geometry_msgs.msg import TwistWithCovarianceStamped
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import Imu

from uuv_smc.core.errors import SensorConfigError
from uuv_smc.core.model.measurements import DepthMeasurement
from uuv_smc.core.model.measurements import DvlMeasurement
from uuv_smc.core.model.measurements import ImuMeasurement
from uuv_smc.core.model.measurements import PositionFix
from uuv_smc.core.model.measurements import WaterTrackMeasurement
from uuv_smc.core.model.sensor_config import FIELDS
from uuv_smc.core.model.sensor_config import SensorConfig
from uuv_smc.core.model.sensor_suite import SensorSuite
from uuv_smc.nodes import common
from uuv_smc.nodes import sensor_conversions
from uuv_smc.nodes.plant_params import PlantSimulatorError

#: Sensor topics: reliable, keep last 10 (a best-effort subscriber connects too).
SENSOR_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)

_OUTPUTS = {
    DvlMeasurement: ('dvl', TwistWithCovarianceStamped, sensor_conversions.fill_dvl),
    WaterTrackMeasurement: ('water_track', TwistWithCovarianceStamped,
                            sensor_conversions.fill_dvl),
    DepthMeasurement: ('depth', PoseWithCovarianceStamped, sensor_conversions.fill_depth),
    PositionFix: ('position_fix', PoseWithCovarianceStamped,
                  sensor_conversions.fill_position_fix),
    ImuMeasurement: ('imu', Imu, sensor_conversions.fill_imu),
}


def declare_parameters(node):
    """
    Declare ``sensors.enabled`` and every ``sensors.<sensor>.<field>`` of ``node``.

    Parameters
    ----------
    node : rclpy.node.Node
        The node (or the stand-in of :mod:`uuv_smc.nodes.declarations`).

    Returns
    -------
    tuple
        ``(enabled, values)``: the master switch and the nested dict for
        :class:`SensorConfig` (without ``gravity``, which is the vehicle's).

    """
    enabled = node.declare_parameter('sensors.enabled', False, common.descriptor(
        'publish the simulated sensors on imu, dvl, depth and position_fix, and on '
        'water_track if sensors.water_track.enabled (each with its own rate, noise, bias, '
        'latency and dropouts; sensors.<sensor>.*); odom stays the true state plus '
        'noise.*', read_only=True)).value
    values = {}
    for sensor, fields in FIELDS.items():
        values[sensor] = {}
        for field in fields:
            name = f'sensors.{sensor}.{field.name}'
            if field.kind == 'windows':
                value = node.declare_parameter(name, None, common.descriptor(
                    f'{sensor}: {field.text}; unset = none (double array)', read_only=True,
                    dynamic_typing=True)).value
            elif field.kind == 'bool':
                value = node.declare_parameter(name, field.default, common.descriptor(
                    f'{sensor}: {field.text}', read_only=True)).value
            else:
                hi = field.hi if field.hi is not None else 1e12
                lo = field.lo if field.lo is not None else -1e12
                desc = f'{sensor}: {field.text}' + (
                    f' (> {lo:g})' if field.lo_open else '')
                value = common.declare_numeric(node, name, float(field.default),
                                               common.descriptor(desc, read_only=True,
                                                                 float_range=(lo, hi)))
            values[sensor][field.name] = value
    return bool(enabled), values


def sensor_config(values, gravity):
    """Return the validated :class:`SensorConfig` of the declared ``values``."""
    try:
        return SensorConfig(dict(values, gravity=float(gravity)))
    except SensorConfigError as exc:
        raise PlantSimulatorError(f'parameter sensors.{exc}') from None


class SensorPublishers:
    """
    The sensor suite of a ``plant_simulator`` and its publishers (one per enabled sensor).

    Parameters
    ----------
    node : rclpy.node.Node
        The node that owns the publishers.
    config : SensorConfig
        The sensors (a disabled sensor gets no publisher).
    seed : int
        Seed of the suite (its streams are keyed, independent of the node's other
        generators seeded with the same number).
    frame_config : uuv_smc.nodes.common.FrameConfig
        Convention and frame ids of the messages.

    """

    def __init__(self, node, config, seed, frame_config):
        self.suite = SensorSuite(config, seed)
        self._frames = frame_config
        self._pubs = {}
        for kind, (topic, msg_type, writer) in _OUTPUTS.items():
            if topic in self.suite.enabled:
                self._pubs[kind] = (node.create_publisher(msg_type, topic, SENSOR_QOS),
                                    msg_type, writer)
        self.published = dict.fromkeys(self.suite.enabled, 0)

    def publish(self, stamp_ns, t, x, nu_dot, current=None):
        """
        Publish the measurements due at suite time ``t`` (imu last).

        Parameters
        ----------
        stamp_ns : int
            The stamp of suite time ``t`` (the step's odometry stamp).
        t : float
            Suite time (s): simulated time in lockstep, plant time in realtime.
        x, nu_dot : ndarray
            True state (13,) and body acceleration (6,), NED/FRD.
        current : ndarray, optional
            The current at the vehicle (3,), world NED (m/s), for the water track.

        Returns
        -------
        list
            The measurements published, in order.

        """
        out = self.suite.measure(t, x, nu_dot, current)
        for meas in out:
            pub, msg_type, writer = self._pubs[type(meas)]
            msg_stamp = stamp_ns - int(round((t - meas.t) * 1e9))
            pub.publish(writer(msg_type(), msg_stamp, meas, self._frames))
            self.published[_OUTPUTS[type(meas)][0]] += 1
        return out

    def has_subscribers(self):
        """Return True if some sensor topic has a subscription."""
        return any(pub.get_subscription_count() > 0 for pub, _, _ in self._pubs.values())

    def wait_for_all_acked(self, timeout_s):
        """Wait until every reliable subscriber acknowledged every sensor message."""
        ok = True
        for pub, _, _ in self._pubs.values():
            ok = pub.wait_for_all_acked(Duration(seconds=timeout_s)) and ok
        return ok

    def diagnostic_values(self):
        """Return ``(key, text)`` pairs per sensor and the names of those in dropout."""
        values = []
        dropped = []
        for name, st in self.suite.status().items():
            if not st.enabled:
                values.append((f'sensor {name}', 'disabled'))
                continue
            state = f'dropout ({st.reason})' if st.in_dropout else 'live'
            last = 'none' if st.last_sample is None else f'{st.last_sample:.3f} s'
            values.append((f'sensor {name}', f'{state}, last sample {last}, '
                                             f'{st.delivered} delivered, {st.dropped} lost'))
            if st.in_dropout:
                dropped.append(f'{name} ({st.reason})')
        return values, dropped
