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
A node's health on ``/diagnostics`` (``diagnostic_msgs/msg/DiagnosticArray``), at 1 Hz.

``diagnostic_updater`` has no Python wheel here, so this is the small publisher every node
of the package shares: a node creates one :class:`DiagnosticsPublisher` (after
:func:`uuv_smc.nodes.common.add_parameter_callbacks`, so ``--help`` never reaches it) with
a callback ``callback(window) -> (level, message, values)``; once per second of steady (wall) time
it publishes one :class:`~diagnostic_msgs.msg.DiagnosticStatus` named after the node
(its fully qualified name, ``/smc_controller``), on the absolute topic ``/diagnostics``
with the QoS the ROS diagnostic tools use (reliable, keep last 10). The timer runs on the
steady clock, not the node clock: a simulator that stalled (its ``/clock`` stops) is
exactly when its health is wanted; the header is stamped with the node clock.

Values are strings, as ``diagnostic_msgs/KeyValue`` requires: numbers are formatted by
:func:`value_text`, and a non-finite number is written ``n/a``, never ``nan``/``inf``.
The thresholds of each node are in :mod:`uuv_smc.nodes.health` and the README.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}

TOPIC = '/diagnostics'
#: The profile of ``diagnostic_updater`` and ``diagnostic_aggregator``.
DIAGNOSTICS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE)
#: Publishing period (s, steady clock).
PERIOD_S = 1.0


def value_text(value):
    """
    Return ``value`` as the text of a ``KeyValue``; a non-finite number becomes ``n/a``.

    Parameters
    ----------
    value : object
        A bool (``true``/``false``), an int, a float (6 significant digits), None
        (``none``), a list or tuple (its items' texts, comma-separated) or anything else
        (``str``).

    Returns
    -------
    str
        The text.

    """
    if value is None:
        return 'none'
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float) or hasattr(value, 'dtype'):
        value = float(value)
        return f'{value:.6g}' if math.isfinite(value) else 'n/a'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(value_text(v) for v in value) + ']'
    return str(value)


class Window:
    """
    Increases of counters over the last diagnostics period (the "last second").

    :meth:`delta` returns how much a counter grew since the previous call with the same
    key (a counter seen for the first time counts from 0: counters start at 0 with the
    node, less than a period before its first report; a rate, from the window's creation),
    and :meth:`rate` that increase per second of steady time. Nothing runs on the
    node's data path: the counters the node keeps anyway are read once per period.
    """

    def __init__(self):
        self._clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._created_ns = self._clock.now().nanoseconds
        self._last = {}

    def delta(self, key, value):
        """Return ``value`` minus its value at the previous call (the counter: first call)."""
        previous = self._last.get(key)
        self._last[key] = (value, self._clock.now().nanoseconds)
        return value if previous is None else value - previous[0]

    def rate(self, key, value):
        """Return the increase of ``value`` per second since the previous call."""
        now = self._clock.now().nanoseconds
        previous = self._last.get(key, (0, self._created_ns))
        self._last[key] = (value, now)
        if now <= previous[1]:
            return 0.0
        return (value - previous[0]) / ((now - previous[1]) * 1e-9)


class DiagnosticsPublisher:
    """
    Publish one node's status on ``/diagnostics`` once per :data:`PERIOD_S`.

    Parameters
    ----------
    node : rclpy.node.Node
        The node; its fully qualified name names the status.
    callback : callable
        ``callback(window) -> (level, message, values)``, ``window`` being the
        publisher's :class:`Window` (counter increases since the last report): a level
        of :data:`LEVEL_NAMES`, a one-line summary and a dict (or list of pairs) of
        key/values (any type, formatted by :func:`value_text`). An exception in it
        publishes ERROR with its text: the node's health report never takes the node
        down.
    hardware_id : str
        ``hardware_id`` of the status (the vehicle, or the bag for the recorder).
    period : float
        Publishing period (s, steady clock).

    """

    def __init__(self, node, callback, hardware_id='', period=PERIOD_S):
        self._node = node
        self._callback = callback
        self._window = Window()
        self._msg = DiagnosticArray()
        self._status = DiagnosticStatus(name=node.get_fully_qualified_name(),
                                        hardware_id=str(hardware_id))
        self.published = 0
        self._pub = node.create_publisher(DiagnosticArray, TOPIC, DIAGNOSTICS_QOS)
        self._timer = node.create_timer(period, self.publish,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    @property
    def name(self):
        """Return the node's fully qualified name, which names its status."""
        return self._status.name

    def status(self):
        """Return the current ``(level, message, values)`` with values as text pairs."""
        try:
            level, message, values = self._callback(self._window)
        except Exception as exc:  # noqa: B902 - a health report must not kill the node
            return ERROR, f'diagnostics failed: {type(exc).__name__}: {exc}', []
        items = values.items() if hasattr(values, 'items') else values
        return level, str(message), [(str(k), value_text(v)) for k, v in items]

    def publish(self):
        """Publish the status now (the timer calls this once per period)."""
        level, message, values = self.status()
        status = self._status
        status.level = level
        status.message = message
        status.values = [KeyValue(key=k, value=v) for k, v in values]
        self._msg.header.stamp = self._node.get_clock().now().to_msg()
        self._msg.status = [status]
        self._pub.publish(self._msg)
        self.published += 1

    def destroy(self):
        """Destroy the timer and the publisher."""
        self._node.destroy_timer(self._timer)
        self._node.destroy_publisher(self._pub)
