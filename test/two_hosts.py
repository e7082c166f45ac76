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
``odom`` and ``cmd_wrench`` on its host (and the wrench's largest component) until
SIGINT/SIGTERM, then writes them as JSON (and, while running, their counts to
``OUT.json.status``). ``python test/two_hosts.py plant OUT.json --ros-args ...`` runs the
plant_simulator node recording the input of each plant step (:func:`plant`).
:func:`link_cut` runs the whole experiment (plant and a probe on host a, controller and a
probe on host b, the link cut and restored) and returns its measurements, taken from the
commands and the plant's input, not from log lines. Needs root (``ip netns``).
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
        env['RCUTILS_LOGGING_BUFFERED_STREAM'] = '0'  # the logs are read while running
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
            entry = (time.monotonic(), stamp)
            if topic == 'cmd_wrench':     # and the largest |force or torque| component
                w = msg.wrench
                entry += (max(abs(v) for v in (w.force.x, w.force.y, w.force.z, w.torque.x,
                                               w.torque.y, w.torque.z)),)
            record[topic].append(entry)
        return callback

    node.create_subscription(Odometry, 'odom', on('odom'), QoSProfile(
        depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(WrenchStamped, 'cmd_wrench', on('cmd_wrench'), QoSProfile(
        depth=100, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    next_status = 0.0
    while not stop:
        executor.spin_once(timeout_sec=0.05)
        if time.monotonic() >= next_status:  # counts for the waiting side
            next_status = time.monotonic() + 0.1
            tmp = out_path + '.status.tmp'
            with open(tmp, 'w') as f:
                json.dump({k: len(v) for k, v in record.items()}, f)
            os.replace(tmp, out_path + '.status')
    node.destroy_node()
    rclpy.try_shutdown()
    with open(out_path, 'w') as f:
        json.dump(record, f)


def plant(out_path, ros_args):
    """
    Run the plant_simulator node, recording the input of every plant step; write JSON.

    The node is the console script's (:func:`uuv_smc.nodes.common.run_node`), with its
    :class:`~uuv_smc.core.model.plant.Plant`'s ``step`` wrapped: each step appends its
    monotonic time and the largest |component| of the input it integrates (0 for the
    zero input of a timed-out command) to ``steps``, written to ``out_path`` on exit.
    """
    from uuv_smc.nodes import common
    from uuv_smc.nodes.plant_simulator import PlantSimulator

    steps = []

    def make():
        node = PlantSimulator()
        model = node.plant
        step = model.step

        def recording_step(dt, tau=None, thrust=None):
            u = tau if tau is not None else thrust
            steps.append((time.monotonic(), 0.0 if u is None else
                          max((abs(float(v)) for v in u), default=0.0)))
            return step(dt, tau=tau, thrust=thrust)

        model.step = recording_step
        return node

    make.DEFAULT_NAME = 'plant_simulator'
    code = common.run_node(make, args=['plant_simulator', *ros_args])
    with open(out_path, 'w') as f:
        json.dump({'steps': steps}, f)
    return code


def _zero_from(samples, start, end):
    """
    Return the time from which every ``(t, value)`` of ``samples`` in (start, end) is 0.

    None if there is none in the window or the last one is not zero.
    """
    window = [(t, v) for t, v in samples if start < t < end]
    if not window or window[-1][1] != 0.0:
        return None
    k = len(window) - 1
    while k > 0 and window[k - 1][1] == 0.0:
        k -= 1
    return window[k][0]


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _wait(cond, timeout, what, procs=()):
    deadline = time.monotonic() + timeout
    while not cond():
        for proc in procs:
            if proc.poll() is not None:
                raise RuntimeError(f'{what}: a node exited with {proc.returncode}')
        if time.monotonic() > deadline:
            raise RuntimeError(f'{what}: not within {timeout:g} s')
        time.sleep(0.05)


def _log_times(path, pattern):
    """Return the ROS log stamps (s, wall clock) of the lines of ``path`` with ``pattern``."""
    out = []
    with open(path, errors='replace') as f:
        for line in f:
            if pattern in line:
                try:
                    out.append(float(line.split('] [')[1].split(']')[0]))
                except (IndexError, ValueError):
                    pass
    return out


def link_cut(env, workdir, cut_seconds=2.0, plant_args=(), controller_args=(),
             timeout=60.0):
    """
    Run plant + probe on host a and the controller on host b; cut the link; restore it.

    Parameters
    ----------
    env : dict
        Base environment (ROS_DOMAIN_ID, ROS_LOG_DIR ...).
    workdir : str or os.PathLike
        Folder for the probe's record and the node logs.
    cut_seconds : float
        How long the link stays down (s).
    plant_args, controller_args : sequence of str
        Extra ``--ros-args`` arguments of the nodes (``-p name:=value`` ...).
    timeout : float
        Deadline of each wait for a condition (s).

    Returns
    -------
    dict
        ``cut``, ``restore`` (wall clock, s); ``answers_before``; ``first_answer_after``
        (s from the restore to the first answer to fresh odometry, arriving at host a);
        ``stale_after`` (commands arriving after the restore stamped older than the
        newest odometry: answers queued during the cut and the controller's zero
        wrenches, and their largest age ``stale_max_age`` in s);
        ``controller_zero_after_cut`` (s from the cut to the first ``cmd_wrench`` the
        controller published, seen on its own host, from which every one until the
        restore is zero; None if the last one before the restore was not) and
        ``controller_zeros_during_cut`` (how many it published during the cut);
        ``plant_zero_after_cut`` (s from the cut to the first plant step from which every
        step until the restore integrates a zero input), ``plant_input_before_cut`` (the
        largest |input component| of the steps of the last 0.5 s before the cut) and
        ``plant_input_back_after_restore`` (s from the restore to the first step with a
        nonzero input); from the node logs, ``controller_timeout_after_cut`` (s from the
        cut to the controller's zero-wrench warning), ``controller_back_after_restore``
        and ``plant_timeout_after_cut`` (s to the plant's command-timeout warning, None
        if it logged none); the log paths ``logs`` and the (deleted) ``namespaces``.

    """
    workdir = os.fspath(workdir)
    out = os.path.join(workdir, 'probe.json')
    out_b = os.path.join(workdir, 'probe_b.json')
    plant_out = os.path.join(workdir, 'plant.json')
    logs = {name: os.path.join(workdir, name + '.log') for name in ('plant', 'controller')}
    bindir = os.path.dirname(sys.executable)
    here = os.path.abspath(__file__)
    with TwoHosts(env) as hosts:
        with open(logs['plant'], 'w') as plant_log, \
                open(logs['controller'], 'w') as controller_log:
            procs = [
                hosts.popen('a', [sys.executable, here, 'plant', plant_out, '--ros-args',
                                  *plant_args], stdout=plant_log, stderr=subprocess.STDOUT),
                hosts.popen('b', [os.path.join(bindir, 'smc_controller'), '--ros-args',
                                  *controller_args], stdout=controller_log,
                            stderr=subprocess.STDOUT),
                hosts.popen('a', [sys.executable, here, 'probe', out]),
                hosts.popen('b', [sys.executable, here, 'probe', out_b]),
            ]

            def answers():
                status = _read_json(out + '.status')
                return status['cmd_wrench'] if status else 0

            _wait(lambda: answers() > 50, timeout, 'answers over the link', procs)
            before = answers()
            m_cut = hosts.cut()
            t_cut = time.time()
            time.sleep(cut_seconds)  # the fault itself, not a wait for a condition
            t_restore = time.time()
            m_restore = hosts.restore()
            _wait(lambda: answers() > before + 100, timeout, 'answers after the restore',
                  procs)
            hosts.stop(procs[2])
            _wait(lambda: os.path.exists(out), timeout, 'probe record')
    record = _read_json(out)
    odom = record['odom']
    result = {'cut': t_cut, 'restore': t_restore, 'answers_before': before, 'logs': logs,
              'namespaces': sorted(hosts.names.values())}
    # What the controller published (probe on its host) and what the plant integrated.
    sent = [(t, v) for t, _, v in _read_json(out_b)['cmd_wrench']]
    steps = _read_json(plant_out)['steps']
    zero = _zero_from(sent, m_cut, m_restore)
    result['controller_zero_after_cut'] = None if zero is None else zero - m_cut
    result['controller_zeros_during_cut'] = sum(1 for t, v in sent if m_cut < t < m_restore)
    zero = _zero_from(steps, m_cut, m_restore)
    result['plant_zero_after_cut'] = None if zero is None else zero - m_cut
    result['plant_input_before_cut'] = max(
        (v for t, v in steps if m_cut - 0.5 <= t < m_cut), default=0.0)
    back = [t for t, v in steps if t > m_restore and v != 0.0]
    result['plant_input_back_after_restore'] = back[0] - m_restore if back else None
    odom_stamps = {round(s, 6) for _, s in odom}
    fresh, stale = [], []
    k = 0
    for t, s, _ in record['cmd_wrench']:
        if t <= m_restore:
            continue
        while k + 1 < len(odom) and odom[k + 1][0] <= t:
            k += 1
        age = odom[k][1] - s
        if age > 0.025:     # older than the newest odometry by more than a period
            stale.append((t, age))
        elif round(s, 6) in odom_stamps:
            fresh.append((t, age))
    result['first_answer_after'] = fresh[0][0] - m_restore if fresh else None
    result['stale_after'] = len(stale)
    result['stale_max_age'] = max((age for _, age in stale), default=0.0)
    late = [t - t_cut for t in _log_times(logs['controller'], 'no valid odometry')
            if t > t_cut]
    result['controller_timeout_after_cut'] = late[0] if late else None
    back = [t - t_restore for t in _log_times(logs['controller'], 'odometry is back')
            if t > t_restore]
    result['controller_back_after_restore'] = back[0] if back else None
    plant = [t - t_cut for t in _log_times(logs['plant'], 'zero input until one arrives')
             if t > t_cut]
    result['plant_timeout_after_cut'] = plant[0] if plant else None
    return result


if __name__ == '__main__':
    if len(sys.argv) == 3 and sys.argv[1] == 'probe':
        probe(sys.argv[2])
    elif len(sys.argv) >= 3 and sys.argv[1] == 'plant':
        sys.exit(plant(sys.argv[2], sys.argv[3:]))
    else:
        print('usage: two_hosts.py probe OUT.json | plant OUT.json [--ros-args ...]',
              file=sys.stderr)
        sys.exit(2)
