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
Two "hosts" on one machine: a pair of network namespaces joined by one veth link.

:class:`TwoHosts` creates two namespaces with unique names, a veth pair between them
(nothing else: no route out, only the loopback and the link) and the addresses
``192.0.2.1/24`` and ``192.0.2.2/24`` of the RFC 5737 documentation range. Processes
started with :meth:`TwoHosts.popen` run inside one namespace with an environment that
confines DDS discovery to the link: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (no
multicast discovery) plus ``ROS_STATIC_PEERS`` naming the other end, and
``FASTDDS_BUILTIN_TRANSPORTS=UDPv4`` so that data cannot bypass the link through Fast
DDS shared memory (namespaces do not separate ``/dev/shm``). :meth:`TwoHosts.cut` and
:meth:`TwoHosts.restore` take the link down and up (a cable pulled and plugged back).
Leaving the ``with`` block kills the processes it started and deletes the namespaces,
also when the body raised; :func:`remove_stale` deletes namespaces a killed run left.

Run as a script (``python test/two_hosts.py probe OUT.json``) it is the probe node of
the tests and the benchmark: it records the monotonic arrival time and stamp of every
``odom`` and ``cmd_wrench`` on its host until SIGINT/SIGTERM, then writes them as JSON.
Needs root (``ip netns``).
"""

import json
import os
import signal
import subprocess
import sys
import time

PREFIX = 'uuvsmc'
ADDRESSES = ('192.0.2.1', '192.0.2.2')


def _ip(*args, check=True):
    return subprocess.run(['ip', *args], check=check, capture_output=True, text=True)


def available():
    """Return ``(True, '')`` if ``ip netns`` works here, else ``(False, reason)``."""
    try:
        name = f'{PREFIX}probe{os.getpid()}'
        _ip('netns', 'add', name)
        _ip('netns', 'del', name)
    except (OSError, subprocess.CalledProcessError) as exc:
        return False, str(getattr(exc, 'stderr', '') or exc).strip()
    return True, ''


def remove_stale():
    """Delete the namespaces of this harness whose creating process is gone."""
    out = _ip('netns', 'list', check=False).stdout
    for line in out.splitlines():
        name = line.split()[0] if line.split() else ''
        if not name.startswith(PREFIX) or name.startswith(PREFIX + 'probe'):
            continue
        pid = name[len(PREFIX):].split('x')[0]
        if pid.isdigit() and not os.path.exists(f'/proc/{pid}'):
            _ip('netns', 'del', name, check=False)


class TwoHosts:
    """
    Two network namespaces ``a`` and ``b`` joined by one veth link (a context manager).

    Parameters
    ----------
    env : dict
        Base environment of the processes (ROS_DOMAIN_ID, ROS_LOG_DIR ...).

    """

    def __init__(self, env):
        tag = f'{os.getpid()}x{int(time.monotonic() * 1000) % 100000}'
        self.names = {'a': f'{PREFIX}{tag}a', 'b': f'{PREFIX}{tag}b'}
        self.links = {'a': f'us{tag}a'[-15:], 'b': f'us{tag}b'[-15:]}
        self.addresses = dict(zip('ab', ADDRESSES))
        self._env = dict(env)
        self._procs = []
        self.events = []

    def __enter__(self):
        """Create the namespaces and the link; delete what was made if a step fails."""
        remove_stale()
        try:
            for host in 'ab':
                _ip('netns', 'add', self.names[host])
            _ip('link', 'add', self.links['a'], 'type', 'veth', 'peer', 'name',
                self.links['b'])
            for host in 'ab':
                ns, dev = self.names[host], self.links[host]
                _ip('link', 'set', dev, 'netns', ns)
                _ip('-n', ns, 'addr', 'add', self.addresses[host] + '/24', 'dev', dev)
                _ip('-n', ns, 'link', 'set', 'lo', 'up')
                _ip('-n', ns, 'link', 'set', dev, 'up')
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc):
        """Stop the processes and delete the namespaces (also after an exception)."""
        self.close()
        return False

    def env(self, host):
        """Return the environment of a process on ``host`` ('a' or 'b')."""
        other = 'b' if host == 'a' else 'a'
        env = dict(self._env)
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        env['ROS_STATIC_PEERS'] = self.addresses[other]
        env['FASTDDS_BUILTIN_TRANSPORTS'] = 'UDPv4'
        env['PYTHONUNBUFFERED'] = '1'
        return env

    def popen(self, host, argv, **kwargs):
        """Start ``argv`` inside the namespace of ``host``; it is stopped on exit."""
        proc = subprocess.Popen(['ip', 'netns', 'exec', self.names[host], *argv],
                                env=self.env(host), **kwargs)
        self._procs.append(proc)
        return proc

    def cut(self):
        """Take the link down on both ends; return the monotonic time (s)."""
        for host in 'ab':
            _ip('-n', self.names[host], 'link', 'set', self.links[host], 'down')
        t = time.monotonic()
        self.events.append(('cut', t))
        return t

    def restore(self):
        """Bring the link back up on both ends; return the monotonic time (s)."""
        for host in 'ab':
            _ip('-n', self.names[host], 'link', 'set', self.links[host], 'up')
        t = time.monotonic()
        self.events.append(('restore', t))
        return t

    @staticmethod
    def stop(proc, timeout=10.0):
        """SIGINT ``proc`` and wait; SIGKILL if it does not exit within ``timeout``."""
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        return proc.returncode

    def close(self):
        """Stop every process started here and delete both namespaces (idempotent)."""
        for proc in self._procs:
            self.stop(proc)
        self._procs = []
        for host in 'ab':
            _ip('netns', 'del', self.names[host], check=False)  # removes the veth too


def probe(out_path):
    """Record odom and cmd_wrench arrivals until SIGINT/SIGTERM; write JSON to a file."""
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from rclpy.qos import ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *a: stop.append(1))
    node = Node('two_hosts_probe')
    record = {'odom': [], 'cmd_wrench': []}

    def on(topic):
        def callback(msg):
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            record[topic].append((time.monotonic(), stamp))
        return callback

    node.create_subscription(Odometry, 'odom', on('odom'), QoSProfile(
        depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(WrenchStamped, 'cmd_wrench', on('cmd_wrench'), QoSProfile(
        depth=100, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    with open(out_path + '.ready', 'w'):
        pass
    while not stop:
        executor.spin_once(timeout_sec=0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    with open(out_path, 'w') as f:
        json.dump(record, f)


if __name__ == '__main__':
    if len(sys.argv) != 3 or sys.argv[1] != 'probe':
        print('usage: two_hosts.py probe OUT.json', file=sys.stderr)
        sys.exit(2)
    probe(sys.argv[2])
