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
Helpers of the hostile-input tests: feed a node's subscriptions, capture what it publishes.

:func:`deliver` hands a message to the subscription's callback the way the executor
does (serialized first for a ``raw=True`` subscription), so a test drives a node
in-process, deterministically, without DDS. :class:`Capture` replaces every publisher's
``publish`` of a node with a recorder, and :func:`floats` lists every float of a message
(nested fields and arrays, bytes deserialized with the publisher's type), so a test can
assert that nothing non-finite ever left the node.
"""

import math

from rclpy.serialization import deserialize_message
from rclpy.serialization import serialize_message


def subscription(node, topic):
    """Return the node's subscription on ``topic`` (relative names resolved)."""
    name = node.resolve_topic_name(topic)
    (sub,) = [s for s in node.subscriptions if s.topic_name == name]
    return sub


def deliver(node, topic, msg):
    """Run the callback of ``node``'s subscription on ``topic`` with ``msg``."""
    sub = subscription(node, topic)
    sub.callback(serialize_message(msg) if sub.raw else msg)


class Capture:
    """Record every message the node publishes, per topic, instead of sending it."""

    def __init__(self, node):
        self.messages = []
        for pub in node.publishers:
            pub.publish = self._recorder(pub)

    def _recorder(self, pub):
        def publish(msg):
            if isinstance(msg, bytes):
                msg = deserialize_message(msg, pub.msg_type)
            self.messages.append((pub.topic_name, msg))
        return publish

    def on(self, suffix):
        """Return the messages published on topics whose name ends with ``suffix``."""
        return [m for topic, m in self.messages if topic.endswith(suffix)]

    def clear(self):
        """Forget what was recorded."""
        self.messages.clear()


def floats(msg):
    """Return every float field and array element of a message, recursively."""
    out = []
    if isinstance(msg, float):
        return [msg]
    if isinstance(msg, (list, tuple)) or hasattr(msg, 'tolist'):
        for item in (msg.tolist() if hasattr(msg, 'tolist') else msg):
            out.extend(floats(item))
        return out
    if hasattr(msg, 'get_fields_and_field_types'):
        for name in msg.get_fields_and_field_types():
            out.extend(floats(getattr(msg, name)))
    return out


def all_finite(messages):
    """Return True if every float of every message is finite."""
    return all(math.isfinite(x) for m in messages for x in floats(m))
