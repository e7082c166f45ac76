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
``bag_recorder``: record topics to a rosbag2 directory without ``ros2 bag``.

Subscriptions are raw (``raw=True``): the serialized CDR bytes go straight into the bag
through the ``rosbags`` writer, with the ROS 2 Jazzy message definitions and type hashes
so ``ros2 bag info``/``play`` and the ``rosbags`` reader open the result. Each message is
stamped with its receive time on the node clock (simulated time with
``use_sim_time:=true``).

Message types come from a table for the contract's topics (matched by basename, so
``/bluerov2/odom`` is an Odometry) and from the ROS graph for any other topic (polled
until a publisher appears). The subscription QoS follows the publishers, as ``ros2 bag``
does: reliable unless a publisher is best effort, transient local (latched) when every
publisher is (the trajectory), so a recorder started late still gets the current plan.

On SIGINT/SIGTERM (:func:`uuv_smc.nodes.common.run_node`) the bag is closed and its
metadata written; every message received before that is in the bag.

Crash safety: ``metadata.yaml`` is written at the start and every ``flush_period``
seconds (wall clock) the recorder checkpoints the bag
(:meth:`uuv_smc.bag.writer.BagWriter.checkpoint`: MCAP chunk closed and ``fsync``-ed,
sqlite3 committed). After a SIGKILL or a power loss, ``bag_recorder --reindex DIR``
(:func:`uuv_smc.bag.recover.reindex`) rewrites the bag from its storage file: at most the
last ``flush_period`` of messages is lost.

Health: ``/diagnostics`` at 1 Hz (:func:`uuv_smc.nodes.health.recorder_status`).
"""

import datetime
import functools
import importlib
import sys

from rcl_interfaces.msg import ParameterType
from rclpy.clock import Clock
from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy

from uuv_smc.bag.topics import DEFAULT_TOPICS
from uuv_smc.bag.topics import LATCHED_TOPICS
from uuv_smc.bag.topics import topic_basename
from uuv_smc.bag.topics import TOPIC_TYPES
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.writer import BagWriter
from uuv_smc.bag.writer import STORAGES
from uuv_smc.core.errors import BagError
from uuv_smc.nodes import health
from uuv_smc.nodes.common import add_parameter_callbacks
from uuv_smc.nodes.common import declare_numeric
from uuv_smc.nodes.common import descriptor
from uuv_smc.nodes.common import run_node
from uuv_smc.nodes.diagnostics import DiagnosticsPublisher

#: Queue depth of a best-effort subscription: room for bursts at 100 Hz while the bag is
#: written. Reliable topics are subscribed with KEEP_ALL: a sample is acknowledged only once
#: it is queued here, so a recorder that falls behind (a loaded machine) delays the
#: publisher's acknowledgements instead of losing messages (the lockstep plant paces on them).
DEPTH = 100


def _message_class(msgtype):
    """Import the rclpy message class of ``'pkg/msg/Name'``."""
    try:
        pkg, kind, name = msgtype.split('/')
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ValueError, ImportError, AttributeError) as exc:
        raise BagError(f'cannot import message type {msgtype!r}: {exc}') from None


def _qos(reliable, latched):
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST, depth=DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class _Topic:
    """State of one recorded topic."""

    __slots__ = ('name', 'msgtype', 'subscription', 'reliable', 'latched', 'count',
                 'hash_checked')

    def __init__(self, name, msgtype):
        self.name = name
        self.msgtype = msgtype
        self.subscription = None
        self.reliable = True
        self.latched = False
        self.count = 0
        self.hash_checked = False


class BagRecorder(Node):
    """
    Record a list of topics into a new rosbag2 directory.

    Parameters (all read-only)
    --------------------------
    output : str
        Bag directory to create (refused if it exists); empty: ``rosbag2_<date-time>``.
    topics : str[]
        Topics to record, relative names resolved in the node's namespace (default: the
        contract's topics and the controller's debug topics).
    storage : str
        ``mcap`` (default) or ``sqlite3``.
    record_clock : bool
        Also record ``/clock``.

    """

    DEFAULT_NAME = 'bag_recorder'
    #: More usage lines of ``--help`` (:func:`uuv_smc.nodes.declarations.node_usage`).
    EXTRA_USAGE = ('bag_recorder --reindex DIR   (recover the bag of a killed recorder)',)
    #: :func:`~uuv_smc.nodes.common.run_node` records what arrived before a signal.
    DRAIN_ON_SHUTDOWN = True

    def __init__(self, **kwargs):
        super().__init__(self.DEFAULT_NAME, **kwargs)
        self._writer = None
        output = self.declare_parameter(
            'output', '', descriptor(
                'Bag directory to create (must not exist); empty = rosbag2_<date-time> '
                'in the working directory', read_only=True)).value
        topics = self.declare_parameter(
            'topics', list(DEFAULT_TOPICS), descriptor(
                'Topics to record (relative names resolve in the node namespace)',
                read_only=True, type_=ParameterType.PARAMETER_STRING_ARRAY)).value
        storage = self.declare_parameter(
            'storage', 'mcap', descriptor(
                'Storage plugin of the bag', read_only=True,
                additional_constraints='one of: mcap, sqlite3')).value
        record_clock = self.declare_parameter(
            'record_clock', False, descriptor('Also record /clock', read_only=True)).value
        flush_period = declare_numeric(
            self, 'flush_period', 0.5, descriptor(
                'wall seconds between two checkpoints (chunk flushed and fsync-ed, '
                'metadata.yaml rewritten): the most a SIGKILL or power loss can lose',
                float_range=(0.01, 60.0), read_only=True))
        add_parameter_callbacks(self)
        if storage not in STORAGES:
            raise BagError(f'parameter storage must be one of {STORAGES}, '
                           f'got {storage!r}')
        if not topics:
            raise BagError('parameter topics is empty: nothing to record')
        if not output:
            output = datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        names = list(topics) + (['/clock'] if record_clock else [])
        self._topics = {}
        for name in names:
            if not isinstance(name, str) or not name.strip():
                raise BagError(f'parameter topics holds an invalid name {name!r}')
            try:
                resolved = self.resolve_topic_name(name.strip())
            except Exception as exc:  # noqa: B902 - rclpy raises several types here
                raise BagError(f'parameter topics: invalid topic name {name!r}: {exc}') \
                    from None
            msgtype = TOPIC_TYPES.get(topic_basename(resolved))
            self._topics.setdefault(resolved, _Topic(resolved, msgtype))
        self._writer = BagWriter(output, storage=storage)
        self.output = self._writer.path
        for topic in self._topics.values():
            if topic.msgtype is not None:
                topic.latched = topic_basename(topic.name) in LATCHED_TOPICS
                self._subscribe(topic)
        self._timer = self.create_timer(0.2, self._poll_graph)
        self._poll_graph()
        self._writer.write_metadata()   # a directory a reader recognises from the start
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._checkpoint_ns = self._steady.now().nanoseconds  # metadata written just now
        self._flush_timer = self.create_timer(flush_period, self._checkpoint,
                                              clock=self._steady)
        self._diagnostics = DiagnosticsPublisher(
            self, functools.partial(health.recorder_status, self), hardware_id=self.output)
        self.get_logger().info(
            f'recording {len(self._topics)} topics to {str(self.output)!r} ({storage})')

    @property
    def counts(self):
        """Messages written so far, per resolved topic name."""
        return {name: topic.count for name, topic in self._topics.items()}

    def _subscribe(self, topic):
        if topic.subscription is not None:
            self.destroy_subscription(topic.subscription)
        msg_class = _message_class(topic.msgtype)
        self._writer.add_topic(topic.name, topic.msgtype, latched=topic.latched)
        topic.subscription = self.create_subscription(
            msg_class, topic.name, lambda data, tp=topic: self._on_message(tp, data),
            _qos(topic.reliable, topic.latched), raw=True)

    def _on_message(self, topic, data):
        if self._writer is None or self._writer.closed:
            return
        self._writer.write_raw(topic.name, self.get_clock().now().nanoseconds, data)
        topic.count += 1

    def poll_graph(self):
        """
        Look at the graph now: subscribe to the topics whose publishers have appeared.

        The node does this on a 0.2 s timer of its clock; with simulated time that clock
        stands still until ``/clock`` moves, so a launcher that needs a subscription in
        place before the simulator starts calls this.
        """
        self._poll_graph()

    def _poll_graph(self):
        """Subscribe to topics whose type just appeared; adapt QoS to the publishers."""
        if self._writer is None or self._writer.closed:
            return
        graph = None
        for topic in self._topics.values():
            if topic.msgtype is None:
                if graph is None:
                    graph = dict(self.get_topic_names_and_types())
                types = graph.get(topic.name)
                if not types:
                    continue
                if len(types) > 1:
                    self.get_logger().warning(
                        f'{topic.name} has several types {types}; recording {types[0]}')
                topic.msgtype = types[0]
                if topic.msgtype not in typestore().types:
                    self.get_logger().error(
                        f'{topic.name}: type {topic.msgtype} unknown to the ROS 2 Jazzy '
                        'typestore; not recorded')
                    topic.msgtype = ''
                    continue
            if not topic.msgtype:
                continue
            infos = self.get_publishers_info_by_topic(topic.name)
            if not infos:
                if topic.subscription is None:
                    self._subscribe(topic)
                continue
            self._check_hash(topic, infos)
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                           for i in infos)
            latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                          for i in infos)
            if topic.subscription is None or (reliable, latched) != (topic.reliable,
                                                                     topic.latched):
                if topic.subscription is not None:
                    self.get_logger().info(
                        f'{topic.name}: publishers offer '
                        f'{"reliable" if reliable else "best effort"}'
                        f'{", transient local" if latched else ""}; re-subscribing')
                topic.reliable, topic.latched = reliable, latched
                self._subscribe(topic)

    def _check_hash(self, topic, infos):
        """Warn once if a publisher's type hash is not the Jazzy definition recorded."""
        if topic.hash_checked:
            return
        topic.hash_checked = True
        expected = typestore().hash_rihs01(topic.msgtype)
        offered = {str(i.topic_type_hash) for i in infos} - {expected}
        offered = {h for h in offered if h.startswith('RIHS01_')}
        if offered:
            self.get_logger().warning(
                f'{topic.name}: publisher type hash {sorted(offered)[0]} differs from the '
                f'ROS 2 Jazzy definition of {topic.msgtype} written to the bag ({expected})')

    def _checkpoint(self):
        if self._writer is not None and not self._writer.closed:
            self._writer.checkpoint()
            self._checkpoint_ns = self._steady.now().nanoseconds

    @property
    def checkpoint_age(self):
        """Return the wall seconds since the last checkpoint (or the start)."""
        return (self._steady.now().nanoseconds - self._checkpoint_ns) * 1e-9

    def close(self):
        """Close the bag (metadata written); later messages are ignored. Idempotent."""
        if self._writer is not None and not self._writer.closed:
            self._writer.close()
            total = sum(t.count for t in self._topics.values())
            self.get_logger().info(f'closed {str(self.output)!r}: {total} messages')

    def on_shutdown(self):
        """Close the bag before the node is destroyed (called by ``run_node``)."""
        self.close()

    def destroy_node(self):
        """Close the bag, then destroy the node."""
        self.close()
        return super().destroy_node()


def reindex_main(directory):
    """
    Recover a bag left by a killed recorder (``bag_recorder --reindex DIR``).

    Returns
    -------
    int
        0 once rewritten (a summary on stdout), 2 with a one-line reason on stderr.

    """
    from uuv_smc.bag.recover import reindex

    try:
        result = reindex(directory)
    except (BagError, OSError) as exc:
        print(f'bag_recorder --reindex: {exc}', file=sys.stderr)
        return 2
    topics = ', '.join(f'{name} {n}' for name, n in result['topics'].items())
    print(f'{directory}: {result["messages"]} messages recovered ({topics}); '
          f'{result["skipped"]} skipped; original kept as {result["original"].name}')
    return 0


def main(args=None):
    """Run ``bag_recorder`` until SIGINT/SIGTERM, or ``--reindex DIR``; the exit code."""
    argv = sys.argv[1:] if args is None else list(args)
    if argv and argv[0] == '--reindex':
        if len(argv) != 2:
            print('usage: bag_recorder --reindex DIR', file=sys.stderr)
            return 2
        return reindex_main(argv[1])
    # The EventsExecutor runs callbacks in arrival order, across topics (and /clock): a
    # recorder that falls behind on a loaded machine still logs every message in the order
    # and at the (sim) time it arrived, which the evaluator's "trajectory in force" relies
    # on. The SingleThreadedExecutor would take a late backlog in wait-set order.
    return run_node(BagRecorder, args=args, executor='events')


if __name__ == '__main__':  # pragma: no cover
    raise SystemExit(main())
