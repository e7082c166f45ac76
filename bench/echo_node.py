#!/usr/bin/env python3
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
A bare rclpy echo controller: the baseline of the DDS benchmarks.

Answers every ``odom`` message with a zero ``cmd_wrench`` carrying its stamp, with no
control computation, until SIGINT/SIGTERM. ``--depth`` sets the odometry queue depth
(best effort; 10 as smc_controller, 1 for lockstep). Standard ``--ros-args`` apply.

Usage: ``python bench/echo_node.py [--depth N] [--ros-args ...]``.
"""

import argparse
import signal
import sys

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args


def main():
    """Run the echo node until SIGINT/SIGTERM."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--depth', type=int, default=10, help='odometry queue depth')
    args = parser.parse_args(remove_ros_args(sys.argv)[1:])
    rclpy.init(args=sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    signal.signal(signal.SIGINT, lambda *a: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
    node = Node('echo_controller')
    pub = node.create_publisher(WrenchStamped, 'cmd_wrench',
                                QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    out = WrenchStamped()
    out.header.frame_id = 'base_link'

    def on_odom(msg):
        out.header.stamp = msg.header.stamp
        pub.publish(out)

    node.create_subscription(Odometry, 'odom', on_odom, QoSProfile(
        depth=args.depth, reliability=ReliabilityPolicy.BEST_EFFORT))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stop:
        executor.spin_once(timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
