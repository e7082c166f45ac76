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

"""bag_recorder: in-process recording and the console script stopped by a signal."""

from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from conftest import matched
from conftest import spin_until
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosbags.rosbag2 import Reader
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import MultiDOFJointTrajectory
from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint
from uuv_smc.bag.reader import read_bag
from uuv_smc.bag.topics import typestore
from uuv_smc.core.errors import BagError
from uuv_smc.nodes.bag_recorder import BagRecorder
import yaml

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
BEST_EFFORT = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
RELIABLE_DEEP = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def _odom(i):
    msg = Odometry()
    msg.header.stamp.sec = i
    msg.header.frame_id = 'odom'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x = float(i)
    msg.pose.pose.position.y = 0.5 * i
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.angular.z = -0.25 * i
    return msg


def _snapshot(src, dst):
    """
    Copy the directory ``src`` to ``dst`` as a power loss leaves it, the writer running.

    A file that vanishes between listing and copying (the recorder replaces
    ``metadata.yaml`` through a renamed ``metadata.yaml.tmp``) is not on the disk any more
    at that instant: it is left out, as ``shutil.copytree`` cannot.
    """
    dst.mkdir(parents=True)
    for f in sorted(src.iterdir()):
        try:
            shutil.copy2(f, dst / f.name)
        except FileNotFoundError:
            pass


def _make_trajectory():
    from geometry_msgs.msg import Transform
    from geometry_msgs.msg import Twist
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = 'odom'
    msg.joint_names = ['base_link']
    for k in range(3):
        pt = MultiDOFJointTrajectoryPoint()
        tr = Transform()
        tr.translation.x = 2.0 * k
        tr.rotation.w = 1.0
        pt.transforms = [tr]
        pt.velocities = [Twist()]
        pt.accelerations = [Twist()]
        pt.time_from_start.sec = k
        msg.points.append(pt)
    return msg


def _read(path):
    ts = typestore()
    out = {}
    with Reader(path) as reader:
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(ts.deserialize_cdr(raw, conn.msgtype))
    return out


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_records_topics_in_process(ros_context, executor, tmp_path, storage):
    # The trajectory is published (latched) before the recorder exists: transient-local
    # durability must deliver it anyway. Odometry comes from a best-effort publisher.
    pub_node = Node('publisher', context=ros_context, namespace='/bluerov2')
    executor.add_node(pub_node)
    traj_pub = pub_node.create_publisher(MultiDOFJointTrajectory, 'trajectory', LATCHED)
    traj_pub.publish(_make_trajectory())
    odom_pub = pub_node.create_publisher(Odometry, 'odom', BEST_EFFORT)
    wrench_pub = pub_node.create_publisher(WrenchStamped, 'cmd_wrench', 10)
    s_pub = pub_node.create_publisher(Float64MultiArray,
                                      'smc_controller/sliding_surface', 10)

    out = tmp_path / 'bag'
    rec = BagRecorder(context=ros_context, namespace='/bluerov2', parameter_overrides=[
        Parameter('output', value=str(out)), Parameter('storage', value=storage)])
    executor.add_node(rec)
    assert spin_until(executor, lambda: rec.counts['/bluerov2/trajectory'] == 1, 10.0)
    assert spin_until(
        executor, lambda: odom_pub.get_subscription_count() > 0
        and wrench_pub.get_subscription_count() > 0
        and s_pub.get_subscription_count() > 0, 10.0)
    # The recorder's side of discovery: its subscriptions are matched too.
    assert spin_until(executor, lambda: all(
        matched(rec, topic) for topic in ('odom', 'cmd_wrench',
                                          'smc_controller/sliding_surface')), 10.0)
    n = 20
    for i in range(n):
        odom_pub.publish(_odom(i))
        w = WrenchStamped()
        w.header.stamp.sec = i
        w.wrench.force.x = 3.0 * i
        wrench_pub.publish(w)
        s_pub.publish(Float64MultiArray(data=[float(i)] * 6))
        executor.spin_once(timeout_sec=0.01)
    assert spin_until(executor, lambda: rec.counts['/bluerov2/odom'] == n
                      and rec.counts['/bluerov2/cmd_wrench'] == n
                      and rec.counts['/bluerov2/smc_controller/sliding_surface'] == n, 10.0)
    rec.close()
    rec.close()  # idempotent
    odom_pub.publish(_odom(99))   # after close: ignored, no error
    executor.spin_once(timeout_sec=0.05)

    msgs = _read(out)
    odom = msgs['/bluerov2/odom']
    assert len(odom) == n
    assert_allclose([m.pose.pose.position.x for m in odom], np.arange(n), atol=0.0)
    assert_allclose([m.twist.twist.angular.z for m in odom], -0.25 * np.arange(n), atol=0.0)
    assert [m.header.stamp.sec for m in odom] == list(range(n))
    assert_allclose([m.wrench.force.x for m in msgs['/bluerov2/cmd_wrench']],
                    3.0 * np.arange(n), atol=0.0)
    assert_allclose(msgs['/bluerov2/smc_controller/sliding_surface'][5].data, [5.0] * 6)
    (traj,) = msgs['/bluerov2/trajectory']
    assert_allclose([p.transforms[0].translation.x for p in traj.points], [0.0, 2.0, 4.0])
    with Reader(out) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    meta = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['storage_identifier'] == storage
    # The recorded type hashes are those the live publishers announce (what ros2 bag play
    # checks), and the trajectory keeps its latched QoS for playback.
    topics = {t['topic_metadata']['name']: t['topic_metadata']
              for t in meta['topics_with_message_count']}
    for name in ('/bluerov2/odom', '/bluerov2/trajectory', '/bluerov2/cmd_wrench'):
        (info,) = pub_node.get_publishers_info_by_topic(name)
        assert topics[name]['type_description_hash'] == str(info.topic_type_hash)
    assert topics['/bluerov2/trajectory']['offered_qos_profiles'][0]['durability'] == \
        'transient_local'
    assert types['/bluerov2/odom'] == 'nav_msgs/msg/Odometry'
    assert types['/bluerov2/trajectory'] == 'trajectory_msgs/msg/MultiDOFJointTrajectory'


def test_refuses_existing_output(ros_context, tmp_path):
    with pytest.raises(BagError, match='exists'):
        BagRecorder(context=ros_context,
                    parameter_overrides=[Parameter('output', value=str(tmp_path))])


def test_refuses_unknown_storage(ros_context, tmp_path):
    with pytest.raises(BagError, match='storage'):
        BagRecorder(context=ros_context, parameter_overrides=[
            Parameter('output', value=str(tmp_path / 'b')), Parameter('storage', value='zip')])
    assert not (tmp_path / 'b').exists()


def test_unknown_topic_type_from_graph(ros_context, executor, tmp_path):
    # A topic outside the contract's table: its type is found in the graph once published.
    from std_msgs.msg import String
    pub_node = Node('talker', context=ros_context)
    executor.add_node(pub_node)
    out = tmp_path / 'bag'
    rec = BagRecorder(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(out)), Parameter('topics', value=['chatter'])])
    executor.add_node(rec)
    pub = pub_node.create_publisher(String, 'chatter', 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 10.0)
    for i in range(5):
        pub.publish(String(data=f'hello {i}'))
    assert spin_until(executor, lambda: rec.counts['/chatter'] == 5, 10.0)
    rec.close()
    msgs = _read(out)
    assert [m.data for m in msgs['/chatter']] == [f'hello {i}' for i in range(5)]


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_console_script_closes_bag_on_signal(ros_env, ros_context, executor, tmp_path,
                                             domain_id, sig):
    exe = Path(sys.executable).parent / 'bag_recorder'
    out = tmp_path / 'bag'
    proc = subprocess.Popen(
        [str(exe), '--ros-args', '-p', f'output:={out}', '-r', '__ns:=/bluerov2'],
        env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        node = Node('publisher', context=ros_context, namespace='/bluerov2')
        executor.add_node(node)
        # History deep enough that no sample is replaced before the recorder acknowledges it.
        pub = node.create_publisher(Odometry, 'odom', RELIABLE_DEEP)
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 20.0), \
            'the recorder never subscribed'
        # Discovery completes on the publisher side first. The recorder's side has matched
        # once it acknowledges a message: send warm-up messages (stamp 1000 s + k) until one
        # is acknowledged.
        deadline = time.monotonic() + 20.0
        warmups = 0
        while time.monotonic() < deadline:
            pub.publish(_odom(1000 + warmups))
            warmups += 1
            if pub.wait_for_all_acked(Duration(seconds=0.2)):
                break
        assert pub.wait_for_all_acked(Duration(seconds=0.0)), 'the recorder never matched'
        n = 30
        for i in range(n):
            pub.publish(_odom(i))
        # Everything is in the recorder's queue; it takes what it has before closing.
        assert pub.wait_for_all_acked(Duration(seconds=20.0))
        proc.send_signal(sig)
        output, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, output
    meta = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    assert n <= counts['/bluerov2/odom'] <= n + warmups
    assert meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] >= n
    msgs = _read(out)
    stamps = [m.header.stamp.sec for m in msgs['/bluerov2/odom']]
    assert [s for s in stamps if s < 1000] == list(range(n))
    recorded_warmups = stamps[:len(stamps) - n]
    assert recorded_warmups == sorted(set(recorded_warmups))
    assert all(1000 <= s < 1000 + warmups for s in recorded_warmups)


#: Checkpoint period of the crash test (s), and the margin its loss bound adds for the
#: delivery to the recorder and its executor's latency on a loaded 2-core machine (s).
CRASH_FLUSH_PERIOD = 0.2
CRASH_MARGIN = 1.0
#: Odometry period of the crash test (s) and how long it publishes before the copy (the
#: simulated power loss) and between the copy and the SIGKILL (s).
CRASH_PERIOD = 0.02
CRASH_BEFORE_COPY = 2.0
CRASH_BEFORE_KILL = 0.6


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_sigkill_and_power_loss_lose_at_most_the_last_flush(ros_env, ros_context, executor,
                                                            tmp_path, storage):
    # Odometry flows at 50 Hz while the bag directory is copied (a power loss) and while
    # the recorder is SIGKILL-ed. Each bag, reindexed, must hold every message published
    # more than flush_period + CRASH_MARGIN before its cut: the loss is at most the last
    # flush period (plus delivery). With a 10 s flush_period nothing is on the disk yet.
    from uuv_smc.nodes.bag_recorder import main as recorder_main
    exe = Path(sys.executable).parent / 'bag_recorder'
    out = tmp_path / 'bag'
    copy = tmp_path / 'copy' / 'bag'
    proc = subprocess.Popen(
        [str(exe), '--ros-args', '-p', f'output:={out}',
         '-p', f'flush_period:={CRASH_FLUSH_PERIOD}', '-p', f'storage:={storage}',
         '-p', 'topics:=[odom, trajectory]'],
        env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    published = []     # (monotonic time, stamp in s) of each odometry after the warm-up
    try:
        node = Node('publisher', context=ros_context)
        executor.add_node(node)
        pub = node.create_publisher(Odometry, 'odom', RELIABLE_DEEP)
        traj_pub = node.create_publisher(MultiDOFJointTrajectory, 'trajectory', LATCHED)
        traj_pub.publish(_make_trajectory())
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 20.0)
        # metadata.yaml is there from the start: the directory is a bag at once.
        assert spin_until(executor, lambda: (out / 'metadata.yaml').is_file(), 20.0)
        # Warm-up (stamps k s, k < 100) until the recorder's side of discovery has matched.
        deadline = time.monotonic() + 20.0
        warmups = 0
        while time.monotonic() < deadline and warmups < 100:
            pub.publish(_odom(warmups))
            warmups += 1
            if pub.wait_for_all_acked(Duration(seconds=0.2)):
                break
        assert pub.wait_for_all_acked(Duration(seconds=0.0)), 'the recorder never matched'
        start = time.monotonic()
        cuts = {}
        for name, until in (('copy', CRASH_BEFORE_COPY),
                            ('kill', CRASH_BEFORE_COPY + CRASH_BEFORE_KILL)):
            while time.monotonic() < start + until:
                published.append((time.monotonic(), 100 + len(published)))
                pub.publish(_odom(published[-1][1]))
                time.sleep(CRASH_PERIOD)
            cuts[name] = time.monotonic()
            if name == 'copy':
                _snapshot(out, copy)             # power loss: the disk as it is now
            else:
                proc.send_signal(signal.SIGKILL)    # messages still flowing
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    bound = CRASH_FLUSH_PERIOD + CRASH_MARGIN
    for bag, cut in ((out, cuts['kill']), (copy, cuts['copy'])):
        if storage == 'mcap':     # no summary, no footer: rosbags refuses it
            with pytest.raises(BagError, match='--reindex'):
                read_bag(bag)
        assert recorder_main(['--reindex', str(bag)]) == 0
        data = read_bag(bag)
        assert data.warnings == []
        kept = {int(round(t)) for t in data.odom.t}
        lost = [(t, i) for t, i in published if i not in kept and t < cut]
        # what was lost was published within the last flush period (+ margin) of the cut
        assert not lost or cut - lost[0][0] <= bound, \
            (f'{bag.parent.name}: {len(lost)} messages lost, the oldest published '
             f'{cut - lost[0][0]:.2f} s before the cut (bound {bound:g} s)')
        assert {i for t, i in published if t < cut - bound} <= kept
        # the latched trajectory (published before the first odometry) survived too
        (traj,) = data.trajectories
        assert_allclose([p.transforms[0].translation.x for p in traj.msg.points],
                        [0.0, 2.0, 4.0], atol=0.0)
        suffix = '.mcap' if storage == 'mcap' else '.db3'
        assert (bag / f'{bag.name}{suffix}.orig').is_file()
    assert recorder_main(['--reindex', str(out)]) == 2             # once only
    assert recorder_main(['--reindex', str(tmp_path / 'none')]) == 2


def test_sim_time_stamps_and_evaluation(ros_context, executor, tmp_path):
    # With use_sim_time the log time is the /clock time; the recorded bag evaluates.
    from rosgraph_msgs.msg import Clock
    from uuv_smc.tools import evaluate_bag
    node = Node('sim', context=ros_context)
    executor.add_node(node)
    clock_pub = node.create_publisher(Clock, '/clock', 10)
    traj_pub = node.create_publisher(MultiDOFJointTrajectory, 'trajectory', LATCHED)
    odom_pub = node.create_publisher(Odometry, 'odom', 10)
    out = tmp_path / 'bag'
    rec = BagRecorder(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(out)), Parameter('use_sim_time', value=True),
        Parameter('record_clock', value=True)])
    executor.add_node(rec)
    assert spin_until(executor, lambda: odom_pub.get_subscription_count() > 0
                      and clock_pub.get_subscription_count() > 0
                      and matched(rec, 'odom') and matched(rec, '/clock'), 10.0)

    def tick(sec):
        clock = Clock()
        clock.clock.sec = sec
        clock_pub.publish(clock)
        return spin_until(executor, lambda: rec.get_clock().now().nanoseconds
                          == sec * 1_000_000_000, 5.0)

    assert tick(100)
    traj_pub.publish(_make_trajectory())     # points at x = 0, 2, 4 for t = 0, 1, 2 s
    assert spin_until(executor, lambda: rec.counts['/trajectory'] == 1, 5.0)
    n = 5
    for i in range(n):
        assert tick(101 + i)
        msg = _odom(0)
        msg.header.stamp.sec = i
        msg.pose.pose.position.x = 0.25     # constant: |e| = |2 min(t, 2) - 0.25|
        msg.pose.pose.position.y = 0.0
        odom_pub.publish(msg)
        assert spin_until(executor, lambda k=i: rec.counts['/odom'] == k + 1, 5.0)
    rec.close()
    with Reader(out) as reader:
        stamps = [t for c, t, _ in reader.messages() if c.topic == '/odom']
    assert stamps == [(101 + i) * 1_000_000_000 for i in range(n)]
    ev = evaluate_bag.evaluate(read_bag(out))
    # Samples at t = 0..4 s; reference x = 0, 2, 4, 4, 4 (held after the last point).
    err = np.abs(np.array([0.0, 2.0, 4.0, 4.0, 4.0]) - 0.25)
    assert_allclose(ev.metrics['position_max_m'], err.max(), rtol=1e-9)
    assert_allclose(ev.metrics['position_rmse_m'], np.sqrt(np.mean(err ** 2)), rtol=1e-9)


def test_console_script_refuses_existing_output(ros_env, tmp_path):
    exe = Path(sys.executable).parent / 'bag_recorder'
    proc = subprocess.run([str(exe), '--ros-args', '-p', f'output:={tmp_path}'], env=ros_env,
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert 'exists already' in proc.stderr and 'Traceback' not in proc.stderr


@pytest.mark.parametrize('controller_type', ['smc', 'pid'])
def test_replay_reproduces_a_recorded_closed_loop(domain_id, tmp_path, controller_type):
    # Lockstep closed loop (plant, controller, generator with replanning, this recorder),
    # then the evaluator replays the controller core over the recorded odometry and
    # trajectories: the wrench must be the one the live controller published, which
    # checks the recorder's log times and the evaluator's "trajectory in force",
    # station-keeping and frame semantics against the real node.
    from uuv_smc.core.config import resolve_config
    from uuv_smc.tools import evaluate_bag
    from uuv_smc.tools.scenario import run_scenario
    from uuv_smc.tools.scenario import Scenario
    # A helix republished (replanned) every simulated second.
    scenario = Scenario(duration=6.0, controller_type=controller_type,
                        trajectory_config='trajectory_helix',
                        trajectory_overrides={'publish_period': 1.0})
    result = run_scenario(scenario, tmp_path / 'bag', domain_id=domain_id, progress=False)
    assert result['sim_time'] >= 6.0
    replay = evaluate_bag.load_replay(resolve_config('smc_bluerov2_heavy'), controller_type)
    ev = evaluate_bag.evaluate(read_bag(tmp_path / 'bag'), replay=replay)
    m = ev.metrics
    assert m['trajectory_messages'] >= 4
    # The answer to the very last odometry may still be in flight when the run stops.
    assert m['samples'] - 1 <= m['replay_matched'] <= m['samples']
    if m['replay_matched'] < m['samples']:
        assert ev.tau_t[-1] < ev.t[-1]            # it is the last one that is missing
    assert m['samples'] > 250
    assert m['force_rms_N'] > 1.0
    assert_allclose(m['replay_force_rms_diff_N'], 0.0, atol=1e-6)
    assert_allclose(m['replay_torque_rms_diff_Nm'], 0.0, atol=1e-6)
