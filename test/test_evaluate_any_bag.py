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
Everyone's bags (issue 18): lone storage files, no reference, estimates as references.

Every bag here is written by the test with the project's :class:`BagWriter` (rosbags):
a lone ``.mcap`` / ``.db3`` file is the storage file of such a bag moved out of its
directory. ENU world, FLU body (frame ids ``odom`` / ``base_link``).
"""

import json
import math
from pathlib import Path

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.bag.messages import odometry_bag_msg
from uuv_smc.bag.messages import wrench_bag_msg
from uuv_smc.bag.reader import read_bag
from uuv_smc.bag.recover import reindex
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import POSE_COVARIANCE
from uuv_smc.bag.topics import POSE_STAMPED
from uuv_smc.bag.topics import TWIST_COVARIANCE
from uuv_smc.bag.topics import TWIST_STAMPED
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.topics import WRENCH
from uuv_smc.bag.writer import BagWriter
from uuv_smc.core.config import config_dir
from uuv_smc.core.errors import BagError
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.tools import evaluate_bag

RATE = 20.0                              # Hz of the state
DRIFT = np.array([0.1, -0.05, 0.02])     # m/s, ENU: the drift away from the first pose
YAW = 0.3                                # rad, constant heading of the state
SMC_PARAMS = config_dir() / 'smc_bluerov2_heavy.yaml'


# ----------------------------------------------------------------- messages (typestore)

def _ty(name):
    return typestore().types[name]


def _header(t, frame='odom'):
    ns = int(round(float(t) * 1e9))
    return _ty('std_msgs/msg/Header')(
        stamp=_ty('builtin_interfaces/msg/Time')(sec=ns // 10**9, nanosec=ns % 10**9),
        frame_id=frame)


def _pose(p, q):
    return _ty('geometry_msgs/msg/Pose')(
        position=_ty('geometry_msgs/msg/Point')(x=p[0], y=p[1], z=p[2]),
        orientation=_ty('geometry_msgs/msg/Quaternion')(x=q[1], y=q[2], z=q[3], w=q[0]))


def _pose_msg(msgtype, t, p, q):
    if msgtype == POSE_STAMPED:
        return _ty(POSE_STAMPED)(header=_header(t), pose=_pose(p, q))
    return _ty(POSE_COVARIANCE)(header=_header(t), pose=_ty(
        'geometry_msgs/msg/PoseWithCovariance')(pose=_pose(p, q), covariance=np.arange(36.)))


def _twist_msg(msgtype, t, nu):
    vec = _ty('geometry_msgs/msg/Vector3')
    twist = _ty('geometry_msgs/msg/Twist')(
        linear=vec(x=nu[0], y=nu[1], z=nu[2]), angular=vec(x=nu[3], y=nu[4], z=nu[5]))
    if msgtype == TWIST_STAMPED:
        return _ty(TWIST_STAMPED)(header=_header(t, 'base_link'), twist=twist)
    return _ty(TWIST_COVARIANCE)(header=_header(t, 'base_link'), twist=_ty(
        'geometry_msgs/msg/TwistWithCovariance')(twist=twist, covariance=np.zeros(36)))


# ----------------------------------------------------------------- bags

def _q_yaw(yaw):
    return quat_from_axis_angle([0.0, 0.0, 1.0], yaw)


def write_drift(path, storage='mcap', duration=3.0, log_offset=1e-3, bad_first=False,
                wrench=True):
    """Odometry only: the vehicle drifts at ``DRIFT`` from ``p0`` (first pose held)."""
    t = 10.0 + np.arange(int(round(duration * RATE)) + 1) / RATE    # header stamps (s)
    p0 = np.array([1.0, 2.0, -3.0])
    with BagWriter(path, storage=storage) as bag:
        bag.add_topic('/odom', ODOMETRY)
        if wrench:
            bag.add_topic('/cmd_wrench', WRENCH)
        for k, tk in enumerate(t):
            p = p0 + DRIFT * (tk - t[0])
            if bad_first and k == 0:
                p = np.full(3, np.nan)           # the evaluator (and controller) drop it
            t_ns = int(round((tk + log_offset) * 1e9))
            bag.write('/odom', t_ns, odometry_bag_msg(tk, p, _q_yaw(YAW), np.zeros(6)))
            if wrench:
                bag.write('/cmd_wrench', t_ns, wrench_bag_msg(tk, np.full(6, 1.0)))
    return Path(path), t, p0


def _lone(bag, tmp_path):
    """Move the storage file of ``bag`` out of its directory; return the lone file."""
    (data_file,) = [f for f in bag.iterdir() if f.suffix in ('.mcap', '.db3')]
    lone = tmp_path / 'lone' / data_file.name
    lone.parent.mkdir()
    data_file.replace(lone)
    return lone


def _run(capsys, argv):
    code = evaluate_bag.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _error_line(err):
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1, err
    return lines[0]


def _drift_error(t, first=0):
    """Position error norm of the drift against the pose of sample ``first`` held."""
    return np.linalg.norm(DRIFT) * (t[first:] - t[first])


# ----------------------------------------------------------------- 1. lone files

@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_lone_storage_file_reads_like_its_directory(tmp_path, storage):
    bag, _, _ = write_drift(tmp_path / 'bag', storage)
    whole = read_bag(bag, trajectory_topic='none')
    lone = _lone(write_drift(tmp_path / 'copy', storage)[0], tmp_path)
    assert not (lone.parent / 'metadata.yaml').exists()
    data = read_bag(lone, trajectory_topic='none')
    assert data.path == lone
    assert data.message_count == whole.message_count
    for key in ('t', 'log_t', 'p', 'q', 'nu'):
        assert_allclose(getattr(data.odom, key), getattr(whole.odom, key), rtol=0, atol=0)
    assert_allclose(data.wrench.tau, whole.wrench.tau, rtol=0, atol=0)
    # identify_vehicle reads through the same reader (its call: odometry required only)
    ident = read_bag(lone, require=('odom',), thrust_topic='thruster_cmd')
    assert_allclose(ident.odom.p, whole.odom.p, rtol=0, atol=0)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_evaluate_bag_cli_takes_a_lone_file(tmp_path, capsys, storage):
    lone = _lone(write_drift(tmp_path / 'bag', storage)[0], tmp_path)
    code, out, err = _run(capsys, [str(lone), '--trajectory-topic', 'none', '--json', '-',
                                   '--no-progress'])
    assert code == 0, err
    (obj,) = json.loads(out)
    assert obj['bag'] == str(lone) and obj['label'] == lone.name
    assert obj['samples'] == 61


def test_truncated_lone_mcap_names_the_reindex_fix(tmp_path, capsys):
    lone = _lone(write_drift(tmp_path / 'bag')[0], tmp_path)
    raw = lone.read_bytes()
    lone.write_bytes(raw[:len(raw) * 2 // 3])       # a recorder killed: no summary, footer
    code, out, err = _run(capsys, [str(lone), '--trajectory-topic', 'none', '--no-progress'])
    line = _error_line(err)
    assert code == 1 and out == ''
    assert str(lone) in line and 'bag_recorder --reindex' in line


# ----------------------------------------------------------------- 2. no reference

@pytest.mark.parametrize('bad_first', [False, True])
def test_no_reference_holds_the_first_valid_pose(tmp_path, bad_first):
    bag, t, _ = write_drift(tmp_path / 'bag', bad_first=bad_first)
    ev = evaluate_bag.evaluate(read_bag(bag, trajectory_topic='none'))
    first = 1 if bad_first else 0
    err = _drift_error(t, first)
    m = ev.metrics
    assert m['samples'] == t.size - first
    assert_allclose(m['position_rmse_m'], np.sqrt(np.mean(err ** 2)), rtol=1e-9)
    assert_allclose(m['position_max_m'], err[-1], rtol=1e-9)
    assert_allclose(m['attitude_max_deg'], 0.0, atol=1e-6)
    assert m['reference_type'] == 'none'
    text = ' '.join(ev.notes)
    assert 'reference: none (--trajectory-topic none)' in text
    assert 'first valid pose of the state held' in text


def test_no_reference_cli_report_and_replay(tmp_path, capsys):
    bag, t, _ = write_drift(tmp_path / 'bag')
    code, out, err = _run(capsys, [str(bag), '--trajectory-topic', 'none', '--replay',
                                   str(SMC_PARAMS), '--json', '-', '--no-progress'])
    assert code == 0, err
    (obj,) = json.loads(out)
    assert obj['replay_matched'] == obj['samples'] == t.size
    assert math.isfinite(obj['replay_force_rms_N']) and obj['replay_force_rms_N'] > 0.0
    assert 'note: state: /odom' in err and 'first valid pose of the state held' in err


def test_missing_reference_suggests_trajectory_topic_none(tmp_path, capsys):
    bag, _, _ = write_drift(tmp_path / 'bag')
    code, _, err = _run(capsys, [str(bag), '--no-progress'])
    assert code == 1
    assert '--trajectory-topic none' in _error_line(err)


# ----------------------------------------------------------------- 3. estimates

def write_pose_run(path, state=ODOMETRY, reference=None, velocity=None, duration=3.0,
                   offset=(0.3, -0.4, 0.0)):
    """
    Write a state and (optionally) a setpoint held: the state starts ``offset`` from it.

    The state moves at a known body twist (surge 0.2 m/s, yaw rate 0.1 rad/s from yaw 0);
    a ``velocity`` topic records that twist half a state period after each pose.
    """
    t = np.arange(int(round(duration * RATE)) + 1) / RATE
    nu = np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.1])
    target = np.array([5.0, 5.0, -2.0])
    with BagWriter(path) as bag:
        bag.add_topic('/odom', state)
        if reference:
            bag.add_topic('/setpoint', reference)
            bag.write('/setpoint', 0, _pose_msg(reference, 0.0, target, _q_yaw(0.0)))
        if velocity:
            bag.add_topic('/velocity', velocity)
        for tk in t:
            t_ns = int(round(tk * 1e9)) + 1_000_000
            p = target + np.asarray(offset) + np.array([0.2 * tk, 0.0, 0.0])
            q = _q_yaw(0.1 * tk)
            msg = (odometry_bag_msg(tk, p, q, nu) if state == ODOMETRY
                   else _pose_msg(state, tk, p, q))
            bag.write('/odom', t_ns, msg)
            if velocity:
                ramp = nu * (1.0 + tk)            # linear in time: interpolation is exact
                bag.write('/velocity', t_ns, _twist_msg(velocity, tk + 0.5 / RATE, ramp))
    return Path(path), t, nu


def test_pose_with_covariance_reference_reads_like_pose_stamped(tmp_path):
    results = {}
    for ref in (POSE_STAMPED, POSE_COVARIANCE):
        bag, t, _ = write_pose_run(tmp_path / ref.rsplit('/', 1)[-1], reference=ref)
        ev = evaluate_bag.evaluate(read_bag(bag, trajectory_topic='setpoint'))
        results[ref] = ev.metrics
        assert ev.metrics['reference_type'] == ref
    m, expected = results[POSE_COVARIANCE], results[POSE_STAMPED]
    for key in ('samples', 'position_rmse_m', 'position_max_m', 'attitude_rmse_deg'):
        assert_allclose(m[key], expected[key], rtol=1e-12)
    along = 0.2 * t                                 # the state drives away in x
    err = np.linalg.norm(np.column_stack([0.3 + along, np.full_like(t, -0.4)]), axis=1)
    assert_allclose(m['position_max_m'], err.max(), rtol=1e-9)


@pytest.mark.parametrize('state', [POSE_STAMPED, POSE_COVARIANCE])
@pytest.mark.parametrize('velocity', [TWIST_STAMPED, TWIST_COVARIANCE])
def test_velocity_topic_is_interpolated_at_the_pose_stamps(tmp_path, state, velocity):
    bag, t, nu = write_pose_run(tmp_path / 'bag', state=state, velocity=velocity)
    data = read_bag(bag, trajectory_topic='none', velocity_topic='velocity')
    inside = t >= 0.5 / RATE                        # the first pose precedes every twist
    # the twist at stamp s = t_k + half a period is nu (1 + t_k): nu (1 + t - half) at t
    expected = nu * (1.0 + t[inside, None] - 0.5 / RATE)
    assert_allclose(data.odom.nu[inside], expected, rtol=1e-9)
    assert np.all(np.isnan(data.odom.nu[~inside]))
    assert data.odom.twist_source.startswith('measured: /velocity')
    # without it the velocity is the smoothed pose derivative (the recorded yaw rate)
    derived = read_bag(bag, trajectory_topic='none').odom
    assert 'smoothed derivative' in derived.twist_source
    assert_allclose(derived.nu[10:-10, 5], nu[5], rtol=1e-4)   # fit of sin, cos: 2e-5


def test_velocity_topic_drives_the_replay(tmp_path, capsys):
    bag, t, _ = write_pose_run(tmp_path / 'bag', state=POSE_STAMPED, velocity=TWIST_STAMPED)
    outs = {}
    for extra in ([], ['--velocity-topic', 'velocity']):
        code, out, err = _run(capsys, [str(bag), '--trajectory-topic', 'none', '--replay',
                                       str(SMC_PARAMS), '--json', '-', '--no-progress']
                              + extra)
        assert code == 0, err
        (outs[bool(extra)],) = json.loads(out)
    measured = outs[True]
    assert measured['samples'] == t.size - 1          # the first pose has no velocity
    assert math.isfinite(measured['replay_force_rms_N'])
    assert any('measured: /velocity' in n for n in measured['notes'])
    # the measured twist (growing to 4x the motion) changes the replayed wrench
    assert measured['replay_force_rms_N'] != pytest.approx(outs[False]['replay_force_rms_N'],
                                                           rel=1e-3)


def test_velocity_topic_refused_for_odometry_state(tmp_path):
    bag, _, _ = write_pose_run(tmp_path / 'bag', velocity=TWIST_STAMPED)
    with pytest.raises(BagError, match='pose-only state'):
        read_bag(bag, trajectory_topic='none', velocity_topic='velocity')


# ----------------------------------------------------------------- 4. storage errors

def test_directory_without_metadata_names_the_reindex_fix(tmp_path, capsys):
    bag, _, _ = write_drift(tmp_path / 'bag')
    (bag / 'metadata.yaml').unlink()
    code, _, err = _run(capsys, [str(bag), '--trajectory-topic', 'none', '--no-progress'])
    assert code == 1
    assert f'bag_recorder --reindex {bag}' in _error_line(err)
    reindex(bag)                                      # the fix named works
    assert _run(capsys, [str(bag), '--trajectory-topic', 'none', '--no-progress'])[0] == 0


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_unreadable_storage_names_the_reindex_fix(tmp_path, capsys, storage):
    bag, _, _ = write_drift(tmp_path / 'bag', storage)
    (data_file,) = [f for f in bag.iterdir() if f.suffix in ('.mcap', '.db3')]
    raw = data_file.read_bytes()
    data_file.write_bytes(raw[:len(raw) // 2])
    code, _, err = _run(capsys, [str(bag), '--trajectory-topic', 'none', '--no-progress'])
    assert code == 1
    assert f'bag_recorder --reindex {bag}' in _error_line(err)


# ----------------------------------------------------------------- 5. time base

@pytest.mark.parametrize('log_offset, said', [(1e-3, False), (-0.5, False), (42.0, True),
                                              (-3.0, True)])
def test_time_base_and_record_offset_are_reported(tmp_path, capsys, log_offset, said):
    bag, _, _ = write_drift(tmp_path / 'bag', log_offset=log_offset)
    code, out, err = _run(capsys, [str(bag), '--trajectory-topic', 'none', '--json', '-',
                                   '--no-progress'])
    assert code == 0, err
    (obj,) = json.loads(out)
    assert obj['time_base'] == 'header'
    assert_allclose(obj['header_to_record_offset_s'], log_offset, atol=1e-6)
    assert 'time base: header stamps' in err
    assert ('record (log) times are' in err) is said
    if said:
        assert f'{log_offset:+.6g} s' in err
