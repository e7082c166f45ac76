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
Controller killed and restarted mid-run: the time from the restart to its first answer.

``plant_simulator`` (realtime, 50 Hz) runs as a process; this process watches ``odom``
and ``cmd_wrench``. The ``smc_controller`` console script is started, answers, and is
killed (SIGKILL by default, ``--signal int`` for a clean stop) ``--restarts`` times;
each restart is timed from the spawn to

* ``constructed``: the node's start-up log line (imports, parameters, core objects),
* ``first answer``: the first ``cmd_wrench`` carrying the stamp of an odometry message
  (an answer, not a zero wrench), i.e. the constructed time plus DDS discovery and
  matching plus at most one odometry period.

``--dds-profile PATH`` runs every process with ``FASTRTPS_DEFAULT_PROFILES_FILE=PATH``
(``--dds-profile none`` disables the profile that the uuv_smc nodes load by default,
``config/fastdds_profile.xml``; the probe uses the same profile as the nodes). All
processes use Fast DDS over UDPv4 only, so a SIGKILLed node leaves no shared-memory
files behind.

Usage: ``.venv/bin/python bench/bench_restart.py [--restarts 6] [--signal kill|int]``.
"""

import argparse
import os
import re
import signal
import subprocess
import sys
import time

from bench_node_latency import _spin_until
from benchlib import bench_env
from benchlib import run_on_domain
from benchlib import stop_processes
import numpy as np

BIN = os.path.dirname(sys.executable)
_CONSTRUCTED = re.compile(r'\[INFO\] \[(\d+\.\d+)\] \[smc_controller\]: \w+ controller for')


def main():
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--restarts', type=int, default=6)
    parser.add_argument('--signal', choices=('kill', 'int'), default='kill')
    parser.add_argument('--down', type=float, default=1.0,
                        help='seconds between the stop and the restart')
    parser.add_argument('--dds-profile', default=None,
                        help="FASTRTPS_DEFAULT_PROFILES_FILE of every process; 'none' = "
                             'no profile (the Fast DDS defaults)')
    parser.add_argument('--domain', type=int, default=None)
    args, _ = parser.parse_known_args()
    return run_on_domain(run, args)


def run(args):
    """Run the benchmark on ``args.domain``."""
    env = bench_env(args.domain)
    env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
    if args.dds_profile is not None:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = (
            '' if args.dds_profile == 'none' else os.path.abspath(args.dds_profile))
    os.environ.update(env)
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry

    from uuv_smc.nodes.common import make_executor
    from uuv_smc.nodes.common import use_default_dds_profile

    use_default_dds_profile()  # the probe stands in for the plant: same DDS settings
    plant = subprocess.Popen([os.path.join(BIN, 'plant_simulator'), '--ros-args',
                              '--log-level', 'warn'], env=env)
    rclpy.init()
    node = Node('bench_restart_probe')
    executor = make_executor('single_threaded')
    executor.add_node(node)
    odom_stamps = set()
    answers = []

    def stamp_ns(msg):
        return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    node.create_subscription(Odometry, 'odom', lambda m: odom_stamps.add(stamp_ns(m)),
                             QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(
        WrenchStamped, 'cmd_wrench',
        lambda m: answers.append(time.time()) if stamp_ns(m) in odom_stamps else None,
        QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    stop = signal.SIGKILL if args.signal == 'kill' else signal.SIGINT
    constructed, first = [], []
    try:
        if not _spin_until(executor, lambda: len(odom_stamps) > 10, 30.0):
            print('no odometry from the plant', file=sys.stderr)
            return 1
        for k in range(args.restarts + 1):
            answers.clear()
            t0 = time.time()
            ctrl = subprocess.Popen([os.path.join(BIN, 'smc_controller')], env=env,
                                    stderr=subprocess.PIPE, text=True)
            ok = _spin_until(executor, lambda: bool(answers), 30.0)
            t_answer = answers[0] if ok else float('nan')
            ctrl.send_signal(stop)
            err = ctrl.communicate(timeout=15)[1]
            m = _CONSTRUCTED.search(err)
            t_built = float(m.group(1)) if m else float('nan')
            if k > 0:  # the first start is not a restart (cold file caches)
                constructed.append(t_built - t0)
                first.append(t_answer - t0)
                print(f'  restart {k}: constructed {t_built - t0:.3f} s, first answer '
                      f'{t_answer - t0:.3f} s after the spawn (discovery + first odometry '
                      f'{t_answer - t_built:.3f} s)')
            _spin_until(executor, lambda: False, args.down)
        c, f = np.array(constructed), np.array(first)
        profile = os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') or '(node default)'
        if args.dds_profile == 'none':
            profile = 'none (Fast DDS defaults)'
        print(f'restart -> first answer after SIG{args.signal.upper()}, DDS profile {profile}: '
              f'median {np.median(f):.3f} s, max {f.max():.3f} s; of which constructed '
              f'median {np.median(c):.3f} s, discovery + first odometry median '
              f'{np.median(f - c):.3f} s, max {(f - c).max():.3f} s (n = {f.size}); load '
              f'average {os.getloadavg()[0]:.1f}')
    finally:
        stop_processes([plant])
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
