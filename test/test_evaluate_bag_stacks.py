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
evaluate_bag on bags of other stacks: their topic names, message types and bag formats.

Bags are written with rosbags' own writer (at the rosbag2 version a test names, with or
without stored message definitions), and where an older rosbag2 wrote files rosbags'
writer does not produce (Humble's metadata.yaml and sqlite3 schema, split bags) the
files are rewritten here the way that rosbag2 writes them. The motion is the closed-form
one of test_evaluate_bag.py: a straight line at constant velocity with a constant yaw
rate, the measured state displaced by a constant offset, so the metrics are known.
"""

import json
import shutil
import sqlite3

import numpy as np
from numpy.testing import assert_allclose
import pytest
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer
from uuv_smc.bag.reader import _read_pose_fast
from uuv_smc.bag.reader import _read_pose_slow
from uuv_smc.bag.reader import read_bag
from uuv_smc.bag.topics import typestore
from uuv_smc.core.config import resolve_config
from uuv_smc.core.errors import BagError
from uuv_smc.core.geometry import frames
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.core.geometry.rotations_batch import quat_rotate_many
from uuv_smc.tools import evaluate_bag
import yaml

V_REF = np.array([0.5, -0.2, 0.1])     # m/s, world frame (ENU)
YAW_RATE = 0.1                         # rad/s about the world vertical
OFFSET = np.array([0.1, 0.2, -0.3])    # m, measured minus reference, world frame
RATE = 50.0
DURATION = 8.0
ODOM = 'nav_msgs/msg/Odometry'
TRAJ = 'trajectory_msgs/msg/MultiDOFJointTrajectory'
PATH = 'nav_msgs/msg/Path'
POSE = 'geometry_msgs/msg/PoseStamped'
POSE_COV = 'geometry_msgs/msg/PoseWithCovarianceStamped'
WRENCH = 'geometry_msgs/msg/WrenchStamped'
NO_HASH = 'RIHS01_' + '0' * 64


def _motion(t):
    """Return the reference pose at times ``t`` (ENU world, FLU body)."""
    p = t[:, None] * V_REF
    q = np.array([quat_from_axis_angle([0.0, 0.0, 1.0], YAW_RATE * x) for x in t])
    return p, q


# ----------------------------------------------------------------- messages (typestore)

def _types():
    return typestore().types


def _stamp(t):
    ns = int(round(float(t) * 1e9))
    return _types()['builtin_interfaces/msg/Time'](sec=ns // 10**9, nanosec=ns % 10**9)


def _header(t, frame):
    return _types()['std_msgs/msg/Header'](stamp=_stamp(t), frame_id=frame)


def _pose(p, q):
    ty = _types()
    return ty['geometry_msgs/msg/Pose'](
        position=ty['geometry_msgs/msg/Point'](x=p[0], y=p[1], z=p[2]),
        orientation=ty['geometry_msgs/msg/Quaternion'](x=q[1], y=q[2], z=q[3], w=q[0]))


def _vec(v):
    return _types()['geometry_msgs/msg/Vector3'](x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _twist(nu):
    return _types()['geometry_msgs/msg/Twist'](linear=_vec(nu[:3]), angular=_vec(nu[3:]))


def odometry(t, p, q, nu, frame='odom', child='base_link'):
    ty = _types()
    return ty[ODOM](
        header=_header(t, frame), child_frame_id=child,
        pose=ty['geometry_msgs/msg/PoseWithCovariance'](pose=_pose(p, q),
                                                        covariance=np.zeros(36)),
        twist=ty['geometry_msgs/msg/TwistWithCovariance'](twist=_twist(nu),
                                                          covariance=np.zeros(36)))


def pose_stamped(t, p, q, frame='odom'):
    return _types()[POSE](header=_header(t, frame), pose=_pose(p, q))


def pose_cov(t, p, q, frame='odom'):
    ty = _types()
    return ty[POSE_COV](header=_header(t, frame),
                        pose=ty['geometry_msgs/msg/PoseWithCovariance'](
                            pose=_pose(p, q), covariance=np.arange(36.0)))


def path(t_header, times, p, q, frame='odom'):
    return _types()[PATH](header=_header(t_header, frame),
                          poses=[pose_stamped(ti, pi, qi, frame)
                                 for ti, pi, qi in zip(times, p, q)])


def trajectory(times, p, q, v, w, frame='odom', body='base_link'):
    ty = _types()
    dur = ty['builtin_interfaces/msg/Duration']
    points = []
    for ti, pi, qi, vi, wi in zip(times, p, q, v, w):
        ns = int(round(ti * 1e9))
        points.append(ty['trajectory_msgs/msg/MultiDOFJointTrajectoryPoint'](
            transforms=[ty['geometry_msgs/msg/Transform'](translation=_vec(pi),
                                                          rotation=_pose(pi, qi).orientation)],
            velocities=[_twist(np.r_[vi, wi])], accelerations=[_twist(np.zeros(6))],
            time_from_start=dur(sec=ns // 10**9, nanosec=ns % 10**9)))
    return ty[TRAJ](header=_header(0.0, frame), joint_names=[body], points=points)


def wrench(t, tau, frame='base_link'):
    ty = _types()
    return ty[WRENCH](header=_header(t, frame), wrench=ty['geometry_msgs/msg/Wrench'](
        force=_vec(tau[:3]), torque=_vec(tau[3:])))


# ----------------------------------------------------------------------- bag writing

def write_bag(path, messages, storage='mcap', version=8, definitions=True):
    """
    Write ``messages`` = [(topic, msgtype, log_t, msg)] with rosbags' Writer.

    ``definitions=False`` stores empty message definitions (and no type hash), as bags
    converted by tools that keep none.
    """
    ts = typestore()
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    writer = Writer(path, version=version, storage_plugin=plugin)
    writer.open()
    conns = {}
    for topic, msgtype, _, _ in messages:
        if topic not in conns:
            extra = {} if definitions else {'msgdef': '', 'rihs01': NO_HASH}
            conns[topic] = writer.add_connection(topic, msgtype, typestore=ts, **extra)
    for topic, msgtype, log_t, msg in sorted(messages, key=lambda m: m[2]):
        writer.write(conns[topic], int(round(log_t * 1e9)), ts.serialize_cdr(msg, msgtype))
    writer.close()
    return path


def run_messages(state=ODOM, state_topic='/odom', ref=TRAJ, ref_topic='/trajectory',
                 frame='odom', child='base_link', twist_world=False, offset=OFFSET,
                 duration=DURATION):
    """Return the synthetic run as bag messages: state = reference + offset, zero wrench."""
    n = int(round(duration * RATE)) + 1
    t = np.arange(n) / RATE
    p, q = _motion(t)
    # body twist of the reference motion: v_b = R^T V_REF, omega_b = (0, 0, YAW_RATE)
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    nu_body = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, YAW_RATE], (n, 1))
    nu_body[:, :3] = quat_rotate_many(conj, np.tile(V_REF, (n, 1)))
    msgs = []
    log = t + 0.001                   # received 1 ms after its stamp
    for k in range(n):
        pk = p[k] + offset
        if state == ODOM:
            nu = np.r_[V_REF, 0.0, 0.0, YAW_RATE] if twist_world else nu_body[k]
            msg = odometry(t[k], pk, q[k], nu, frame, child)
        elif state == POSE:
            msg = pose_stamped(t[k], pk, q[k], frame)
        else:
            msg = pose_cov(t[k], pk, q[k], frame)
        msgs.append((state_topic, state, log[k], msg))
        msgs.append(('/cmd_wrench', WRENCH, log[k], wrench(t[k], np.zeros(6), child)))
    tp = np.arange(0.0, duration + 1.0, 0.5)
    pp, qq = _motion(tp)
    if ref == TRAJ:
        msgs.append((ref_topic, TRAJ, 0.0, trajectory(
            tp, pp, qq, np.tile(V_REF, (tp.size, 1)),
            np.tile([0.0, 0.0, YAW_RATE], (tp.size, 1)), frame, child)))
    elif ref == PATH:
        msgs.append((ref_topic, PATH, 0.0, path(0.0, tp, pp, qq, frame)))
    elif ref == ODOM:
        conj = qq * np.array([1.0, -1.0, -1.0, -1.0])
        for ti, pi, qi, ci in zip(tp, pp, qq, conj):
            nu = np.r_[quat_rotate_many(ci, V_REF), 0.0, 0.0, YAW_RATE]
            msgs.append((ref_topic, ODOM, ti, odometry(ti, pi, qi, nu, frame, 'leader')))
    return msgs, t, nu_body


def _cli(capsys, argv):
    code = evaluate_bag.main([*map(str, argv), '--no-progress'])
    out, err = capsys.readouterr()
    return code, out, err


def _json(capsys, argv, tmp_path):
    out = tmp_path / 'out.json'
    code, _, err = _cli(capsys, [*argv, '--json', out])
    assert code == 0, err
    return json.loads(out.read_text())[0]


def _offset_rmse():
    return float(np.linalg.norm(OFFSET))


# -------------------------------------------------------------------- topic selection

def test_exact_topic_wins_and_ambiguity_names_the_flag(tmp_path, capsys):
    # The case: /odom and /ground_truth/odom in one bag.
    msgs, _, _ = run_messages()
    truth, _, _ = run_messages(state_topic='/ground_truth/odom', offset=np.zeros(3))
    bag = write_bag(tmp_path / 'bag', msgs + [m for m in truth if m[0] == '/ground_truth/odom'])
    code, _, err = _cli(capsys, [bag])
    assert code == 1
    assert "several topics match 'odom': /ground_truth/odom, /odom" in err
    assert '--odom-topic' in err and len(err.strip().splitlines()) == 1
    res = _json(capsys, [bag, '--odom-topic', '/odom'], tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)
    res = _json(capsys, [bag, '--odom-topic', '/ground_truth/odom'], tmp_path)
    assert_allclose(res['position_rmse_m'], 0.0, atol=1e-9)
    # a relative name: the exact /odom still wins over the suffix match
    res = _json(capsys, [bag, '--odom-topic', 'odom'], tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)


def test_robot_localization_topic_by_full_name_or_suffix(tmp_path, capsys):
    msgs, _, _ = run_messages(state_topic='/bluerov2/odometry/filtered',
                              ref_topic='/bluerov2/planner/reference')
    msgs = [('/bluerov2/thrusters/wrench' if m[0] == '/cmd_wrench' else m[0], *m[1:])
            for m in msgs]
    bag = write_bag(tmp_path / 'bag', msgs)
    code, _, err = _cli(capsys, [bag])
    assert code == 1 and "no 'odom' topic" in err and '--odom-topic' in err
    for odom, ref in (('/bluerov2/odometry/filtered', '/bluerov2/planner/reference'),
                      ('odometry/filtered', 'reference')):
        res = _json(capsys, [bag, '--odom-topic', odom, '--trajectory-topic', ref,
                             '--wrench-topic', '/bluerov2/thrusters/wrench'], tmp_path)
        assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)
        assert res['force_rms_N'] == 0.0      # the wrench topic was read
    data = read_bag(bag, odom_topic='filtered', trajectory_topic='reference',
                    wrench_topic='wrench')
    assert data.topics == {'odom': '/bluerov2/odometry/filtered',
                           'trajectory': '/bluerov2/planner/reference',
                           'cmd_wrench': '/bluerov2/thrusters/wrench'}


def test_named_topic_of_a_wrong_type(tmp_path):
    msgs, _, _ = run_messages()
    bag = write_bag(tmp_path / 'bag', msgs)
    with pytest.raises(BagError, match="'/cmd_wrench' has type geometry_msgs/msg/Wrench"):
        read_bag(bag, odom_topic='/cmd_wrench')


def test_plain_wrench_stamped_with_the_odometry_it_answers(tmp_path, capsys):
    # vortex-auv-like commands: geometry_msgs/Wrench, received 2 ms after the odometry
    ty = _types()
    msgs, _, _ = run_messages()
    odoms = [m for m in msgs if m[0] == '/odom']
    msgs = [m for m in msgs if m[0] != '/cmd_wrench']
    forces = 1.0 + np.arange(len(odoms)) % 7
    for (_, _, log_t, _), fx in zip(odoms, forces):
        msgs.append(('/thrust/wrench', 'geometry_msgs/msg/Wrench', log_t + 0.002,
                     ty['geometry_msgs/msg/Wrench'](force=_vec([fx, 0.0, 0.0]),
                                                    torque=_vec(np.zeros(3)))))
    bag = write_bag(tmp_path / 'bag', msgs)
    data = read_bag(bag, wrench_topic='/thrust/wrench')
    assert not data.wrench.stamped and data.wrench.tau.shape == (len(odoms), 6)
    res = _json(capsys, [bag, '--wrench-topic', '/thrust/wrench', *REPLAY], tmp_path)
    assert_allclose(res['force_rms_N'], np.sqrt(np.mean(forces ** 2)), rtol=1e-9)
    assert res['replay_matched'] == res['samples']      # each matched to its odometry
    assert any('unstamped wrench' in n for n in res['notes'])


def test_reader_options_of_the_identifier(tmp_path):
    # thruster commands on request, and a bag without a reference when not required
    ty = _types()
    layout = ty['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    msgs, _, _ = run_messages()
    msgs = [m for m in msgs if m[0] != '/trajectory']
    msgs += [('/thruster_cmd', 'std_msgs/msg/Float64MultiArray', 0.01 * k,
              ty['std_msgs/msg/Float64MultiArray'](layout=layout, data=np.full(8, float(k))))
             for k in range(5)]
    bag = write_bag(tmp_path / 'bag', msgs)
    data = read_bag(bag, thrust_topic='thruster_cmd', require=('odom',))
    assert data.trajectories == [] and data.thruster_cmd.values.shape == (5, 8)
    assert_allclose(data.thruster_cmd.values[:, 0], np.arange(5.0), atol=0.0)
    with pytest.raises(BagError, match="no 'trajectory' topic"):
        read_bag(bag)


# ------------------------------------------------------------------ state message types

@pytest.mark.parametrize('state', [POSE, POSE_COV])
def test_pose_state_velocity_from_a_smoothed_derivative(tmp_path, capsys, state):
    msgs, t, nu_body = run_messages(state=state, state_topic='/vehicle/pose')
    bag = write_bag(tmp_path / 'bag', msgs)
    data = read_bag(bag, odom_topic='/vehicle/pose')
    assert data.odom.msgtype == state and data.odom.child_frame_id == ''
    assert 'smoothed derivative' in data.odom.twist_source
    # the derived body twist is the motion's (exact line, constant yaw rate); the fit
    # error of the rotating attitude is O((YAW_RATE * window)^2)
    assert_allclose(data.odom.nu, nu_body, atol=2e-3)
    res = _json(capsys, [bag, '--odom-topic', '/vehicle/pose'], tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)
    assert res['state_type'] == state
    assert any('velocity: smoothed derivative' in n for n in res['notes'])


def test_pose_state_with_a_repeated_stamp(tmp_path, capsys):
    # a pose sent twice: the repeat gets the first one's velocity and is dropped as out
    # of order (as the controller drops it), not as invalid
    msgs, _, nu_body = run_messages(state=POSE, state_topic='/pose')
    poses = [m for m in msgs if m[0] == '/pose']
    again = poses[100]
    msgs.append(('/pose', POSE, again[2] + 0.0005, again[3]))
    bag = write_bag(tmp_path / 'bag', msgs)
    data = read_bag(bag, odom_topic='/pose')
    assert_allclose(data.odom.nu[101], data.odom.nu[100], atol=0.0)
    assert np.all(np.isfinite(data.odom.nu))
    res = _json(capsys, [bag, '--odom-topic', '/pose'], tmp_path)
    assert (res['dropped_out_of_order'], res['dropped_invalid']) == (1, 0)


@pytest.mark.parametrize('msgtype', [POSE, POSE_COV])
@pytest.mark.parametrize('frame', ['odom', 'a/much/longer/world_frame'])
def test_fast_pose_decoder_matches_rosbags(msgtype, frame):
    ts = typestore()
    rng = np.random.default_rng(3)
    build = pose_stamped if msgtype == POSE else pose_cov
    raws = [ts.serialize_cdr(build(0.1 * k, rng.normal(size=3),
                                   rng.normal(size=4), frame), msgtype) for k in range(7)]
    fast = _read_pose_fast(raws, msgtype)
    slow = _read_pose_slow(raws, msgtype)
    for a, b in zip(fast[:3], slow[:3]):
        assert_allclose(a, b, atol=0.0)
    assert list(fast[3]) == list(slow[3]) == [(frame, '')]


# -------------------------------------------------------------- reference message types

def test_pose_setpoints_held_until_the_next(tmp_path, capsys):
    # Two goals; the vehicle sits 0.2 m from the goal in force, which changes at 4 s.
    goals = [(0.0, np.array([1.0, 2.0, -1.0])), (4.0, np.array([-3.0, 0.5, -2.0]))]
    q = np.array([1.0, 0.0, 0.0, 0.0])
    msgs = [('/goal_pose', POSE, t, pose_stamped(t, g, q)) for t, g in goals]
    for k in range(1, 400):
        t = k / RATE
        g = goals[1][1] if t >= 4.0 else goals[0][1]
        msgs.append(('/odom', ODOM, t + 0.001, odometry(t, g + [0.0, 0.2, 0.0], q,
                                                        np.zeros(6))))
    bag = write_bag(tmp_path / 'bag', msgs)
    res = _json(capsys, [bag, '--trajectory-topic', '/goal_pose'], tmp_path)
    assert_allclose([res['position_rmse_m'], res['position_max_m']], [0.2, 0.2], rtol=1e-9)
    assert res['reference_type'] == POSE
    assert any('setpoint held until the next' in n for n in res['notes'])


def test_timed_path_interpolated_between_pose_stamps(tmp_path, capsys):
    msgs, _, _ = run_messages(ref=PATH, ref_topic='/planned_path')
    bag = write_bag(tmp_path / 'bag', msgs)
    res = _json(capsys, [bag, '--trajectory-topic', '/planned_path'], tmp_path)
    # positions along a line at constant speed: the derived velocities make the quintic
    # interpolation exact; the constant yaw rate makes slerp exact
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-6)
    assert_allclose(res['attitude_rmse_deg'], 0.0, atol=1e-6)


def test_untimed_path_scored_by_the_nearest_point(tmp_path, capsys):
    # Waypoints without stamps (a planner's path): the reference is the nearest point of
    # the polyline, the error the cross-track distance. An L-shaped path in the
    # horizontal plane; the vehicle flies beside the first leg, 0.4 m off it, then
    # beyond the corner (nearest point: the corner, 0.3 m away).
    q = np.array([1.0, 0.0, 0.0, 0.0])
    wp = np.array([[0.0, 0.0, -1.0], [10.0, 0.0, -1.0], [10.0, 10.0, -1.0]])
    msgs = [('/plan', PATH, 0.0, path(0.0, np.zeros(3), wp, np.tile(q, (3, 1))))]
    n = 200
    for k in range(1, n + 1):
        t = k / RATE
        pos = [10.3, -0.3, -1.0] if k > n // 2 else [5.0 * t / 2.0, 0.4, -1.0]
        msgs.append(('/odom', ODOM, t + 0.001, odometry(t, pos, q, np.zeros(6))))
    bag = write_bag(tmp_path / 'bag', msgs)
    res = _json(capsys, [bag, '--trajectory-topic', 'plan', *REPLAY], tmp_path)
    err = np.r_[np.full(n // 2, 0.4), np.full(n // 2, 0.3 * np.sqrt(2.0))]
    assert_allclose(res['position_rmse_m'], np.sqrt(np.mean(err ** 2)), rtol=1e-9)
    assert_allclose(res['position_max_m'], 0.3 * np.sqrt(2.0), rtol=1e-9)
    assert any('nearest point of the polyline' in n for n in res['notes'])
    assert np.isfinite(res['replay_force_rms_N'])


def test_reference_vehicle_odometry(tmp_path, capsys):
    msgs, _, _ = run_messages(ref=ODOM, ref_topic='/leader/odom')
    bag = write_bag(tmp_path / 'bag', msgs)
    res = _json(capsys, [bag, '--odom-topic', '/odom', '--trajectory-topic', '/leader/odom'],
                tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-6)
    assert_allclose(res['attitude_rmse_deg'], 0.0, atol=1e-6)
    # its velocities reach the controller's feedforward: rotated to world NED
    data = read_bag(bag, odom_topic='/odom', trajectory_topic='/leader/odom')
    (_, traj), = evaluate_bag.sampled_trajectories(data, 'enu_flu')[0]
    assert_allclose(traj.v, np.tile(frames.world_vector_to_ned(V_REF, 'enu_flu'),
                                    (traj.v.shape[0], 1)), atol=1e-9)


# ------------------------------------------------------------ twist frame and replay

REPLAY = ['--replay', resolve_config('smc_bluerov2_heavy.yaml')]


def test_twist_frame_world_replays_like_the_child_frame_twist(tmp_path, capsys):
    # pose_gt-like odometry (world-frame twist) read with --twist-frame world gives the
    # replay of the same motion recorded as REP-103 odometry; read as child it does not.
    body = write_bag(tmp_path / 'body', run_messages(frame='world', child='rexrov/base_link')[0])
    world = write_bag(tmp_path / 'world', run_messages(frame='world', child='rexrov/base_link',
                                                       twist_world=True)[0])
    ref = evaluate_bag.evaluate(read_bag(body), replay=evaluate_bag.load_replay(REPLAY[1]))
    got = evaluate_bag.evaluate(read_bag(world), replay=evaluate_bag.load_replay(REPLAY[1]),
                                twist_frame='world')
    wrong = evaluate_bag.evaluate(read_bag(world), replay=evaluate_bag.load_replay(REPLAY[1]))
    assert_allclose(got.tau_replay, ref.tau_replay, rtol=1e-9, atol=1e-9)
    assert np.max(np.abs(wrong.tau_replay - ref.tau_replay)) > 1.0
    res = _json(capsys, [world, '--twist-frame', 'world', *REPLAY], tmp_path)
    assert res['twist_frame'] == 'world' and res['replay_force_rms_N'] > 0.0


def test_replay_on_a_pose_state_bag_of_another_stack(tmp_path, capsys):
    # shadow mode over a robot_localization-like stack: PoseWithCovarianceStamped state,
    # Humble sqlite3 bag, our controller replayed over it
    msgs, _, _ = run_messages(state=POSE_COV, state_topic='/pose')
    bag = humble_bag(write_bag(tmp_path / 'bag', msgs, storage='sqlite3'))
    res = _json(capsys, [bag, '--odom-topic', '/pose', *REPLAY], tmp_path)
    assert res['replay_matched'] > 0 and np.isfinite(res['replay_force_rms_N'])
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)


# ------------------------------------------------------------------------ bag formats

def _humble_topics(meta):
    for entry in meta['topics_with_message_count']:
        entry['topic_metadata'].pop('type_description_hash', None)
    return meta


def rewrite_metadata(bag, version):
    """Rewrite metadata.yaml with the fields rosbag2 of that version writes."""
    doc = yaml.safe_load((bag / 'metadata.yaml').read_text())
    meta = doc['rosbag2_bagfile_information']
    meta['version'] = version
    if version < 8:
        meta.pop('ros_distro', None)
    if version < 7:
        _humble_topics(meta)
    if version < 6:
        meta.pop('custom_data', None)
    if version < 5:
        meta.pop('files', None)
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(doc, sort_keys=False))
    return bag


def humble_bag(bag):
    """
    Turn a rosbags sqlite3 bag into what rosbag2 of Humble (0.15.0) writes.

    metadata.yaml version 5; the database has only the ``topics`` (with
    ``offered_qos_profiles``) and ``messages`` tables: no schema table, no stored message
    definitions, no type hashes.
    """
    (db,) = bag.glob('*.db3')
    src = sqlite3.connect(db)
    topics = src.execute('SELECT id, name, type, serialization_format, '
                         'offered_qos_profiles FROM topics').fetchall()
    rows = src.execute('SELECT id, topic_id, timestamp, data FROM messages').fetchall()
    src.close()
    db.unlink()
    dst = sqlite3.connect(db)
    dst.executescript(
        'CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, '
        'serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);'
        'CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, '
        'timestamp INTEGER NOT NULL, data BLOB NOT NULL);'
        'CREATE INDEX timestamp_idx ON messages (timestamp ASC);')
    dst.executemany('INSERT INTO topics VALUES (?, ?, ?, ?, ?)', topics)
    dst.executemany('INSERT INTO messages VALUES (?, ?, ?, ?)', rows)
    dst.commit()
    dst.close()
    return rewrite_metadata(bag, 5)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
@pytest.mark.parametrize('version', [8, 9])
@pytest.mark.parametrize('definitions', [True, False])
def test_rosbags_writer_versions_and_definitions(tmp_path, capsys, storage, version,
                                                 definitions):
    msgs, _, _ = run_messages()
    bag = write_bag(tmp_path / 'bag', msgs, storage, version, definitions)
    res = _json(capsys, [bag], tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
@pytest.mark.parametrize('version', [4, 5, 6, 7])
def test_older_rosbag2_metadata(tmp_path, capsys, storage, version):
    # 5: Humble; 4: Foxy/Galactic; 6 and 7: the versions between Humble and Iron
    msgs, _, _ = run_messages()
    bag = rewrite_metadata(write_bag(tmp_path / 'bag', msgs, storage), version)
    res = _json(capsys, [bag], tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)


def test_humble_sqlite3_bag_without_definitions(tmp_path, capsys):
    msgs, _, _ = run_messages()
    bag = humble_bag(write_bag(tmp_path / 'bag', msgs, storage='sqlite3'))
    assert 'type_description_hash' not in (bag / 'metadata.yaml').read_text()
    res = _json(capsys, [bag], tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_split_bag(tmp_path, capsys, storage):
    # rosbag2 --max-bag-duration: bag_0, bag_1, ... in one directory, metadata.yaml
    # listing every file; the latched trajectory is in the first file only.
    msgs, _, _ = run_messages()
    msgs.sort(key=lambda m: m[2])
    half = len(msgs) // 2
    ext = 'mcap' if storage == 'mcap' else 'db3'
    bag = tmp_path / 'bag'
    bag.mkdir()
    files, metas = [], []
    for i, part in enumerate((msgs[:half], msgs[half:])):
        one = write_bag(tmp_path / f'part{i}', part, storage)
        shutil.move(str(next(one.glob(f'*.{ext}'))), bag / f'bag_{i}.{ext}')
        metas.append(yaml.safe_load((one / 'metadata.yaml').read_text())
                     ['rosbag2_bagfile_information'])
        files.append(f'bag_{i}.{ext}')
    meta = metas[0]
    counts = {}
    for m in metas:
        for entry in m['topics_with_message_count']:
            counts[entry['topic_metadata']['name']] = (
                counts.get(entry['topic_metadata']['name'], 0) + entry['message_count'])
    topics = {e['topic_metadata']['name']: e for m in metas
              for e in m['topics_with_message_count']}
    meta['topics_with_message_count'] = [
        {'topic_metadata': e['topic_metadata'], 'message_count': counts[name]}
        for name, e in topics.items()]
    meta['relative_file_paths'] = files
    meta['files'] = [{**m['files'][0], 'path': f} for m, f in zip(metas, files)]
    meta['message_count'] = sum(m['message_count'] for m in metas)
    start = metas[0]['starting_time']['nanoseconds_since_epoch']
    end = metas[1]['starting_time']['nanoseconds_since_epoch'] + metas[1]['duration'][
        'nanoseconds']
    meta['duration'] = {'nanoseconds': end - start}
    (bag / 'metadata.yaml').write_text(yaml.safe_dump(
        {'rosbag2_bagfile_information': meta}, sort_keys=False))
    data = read_bag(bag)
    assert data.odom.t.size == int(round(DURATION * RATE)) + 1
    assert np.all(np.diff(data.odom.log_t) > 0.0)
    res = _json(capsys, [bag], tmp_path)
    assert_allclose(res['position_rmse_m'], _offset_rmse(), rtol=1e-9)
    assert res['samples'] == data.odom.t.size
