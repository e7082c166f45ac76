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
evaluate_bag on synthetic bags written with rosbags (no ROS needed).

The reference is a straight line at constant velocity with a constant yaw rate: the
quintic Hermite position and slerp attitude interpolation of the contract reproduce it
exactly between points, so a vehicle displaced by a constant offset and rotated by a
constant angle has closed-form metrics.
"""

import json
import math
from pathlib import Path
import subprocess
import sys

from hypothesis import example
from hypothesis import given
from hypothesis import HealthCheck
from hypothesis import settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rosbags.rosbag2 import Reader
from uuv_smc.bag.messages import float_array_bag_msg
from uuv_smc.bag.messages import odometry_bag_msg
from uuv_smc.bag.messages import trajectory_bag_msg
from uuv_smc.bag.messages import wrench_bag_msg
from uuv_smc.bag.reader import _read_arrays
from uuv_smc.bag.reader import _read_arrays_fast
from uuv_smc.bag.reader import _read_odometry_fast
from uuv_smc.bag.reader import _read_odometry_slow
from uuv_smc.bag.reader import _read_wrench
from uuv_smc.bag.reader import read_bag
from uuv_smc.bag.topics import FLOAT_ARRAY
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import topic_basename
from uuv_smc.bag.topics import TRAJECTORY
from uuv_smc.bag.topics import typestore
from uuv_smc.bag.topics import WRENCH
from uuv_smc.bag.writer import BagWriter
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry.rotations import quat_from_axis_angle
from uuv_smc.core.geometry.rotations import quat_multiply
from uuv_smc.tools import evaluate_bag
import yaml

FRAMES = {'enu_flu': ('odom', 'base_link'), 'ned_frd': ('odom_ned', 'base_link_frd')}
V_REF = np.array([0.5, -0.2, 0.1])     # m/s, world frame of the bag
YAW_RATE = 0.1                         # rad/s about the world vertical


def _reference(t, p0=(0.0, 0.0, 0.0)):
    p = np.asarray(p0) + t[:, None] * V_REF
    q = np.array([quat_from_axis_angle([0, 0, 1], YAW_RATE * x) for x in t])
    return p, q


def write_run(path, convention='enu_flu', offset=(0.1, 0.2, -0.3), tilt=0.05,
              duration=10.0, rate=50.0, ns='', wrench=None, sliding=True, storage='mcap',
              trajectory=True, t_first_traj=0.0, second_plan_at=None, extra_error=None,
              second_frame=None, first_frame=None, checkpoint_every=None):
    """
    Write a synthetic run; odometry = in-force reference + offset, rotated by tilt.

    ``checkpoint_every`` odometry messages the MCAP chunk is closed (as the recorder does
    every ``flush_period``); else the writer closes one per MiB.
    """
    world, body = FRAMES[convention]
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    with BagWriter(path, storage=storage) as bag:
        bag.add_topic(f'{ns}/odom', ODOMETRY)
        if trajectory:
            bag.add_topic(f'{ns}/trajectory', TRAJECTORY, latched=True)
        bag.add_topic(f'{ns}/cmd_wrench', WRENCH)
        bag.add_topic(f'{ns}/smc_controller/sliding_surface', FLOAT_ARRAY)
        plans = [(t_first_traj, (0.0, 0.0, 0.0))]
        if second_plan_at is not None:
            plans.append((second_plan_at, (5.0, 5.0, -1.0)))
        tp = np.arange(0.0, duration + 1.0, 0.5)
        if trajectory:
            for i, (t_pub, p0) in enumerate(plans):
                pp, qq = _reference(tp, p0)
                vel = np.tile(V_REF, (tp.size, 1))
                w = np.tile([0.0, 0.0, YAW_RATE], (tp.size, 1))
                frame = (first_frame if i == 0 else second_frame) or world
                bag.write(f'{ns}/trajectory', int(round(t_pub * 1e9)), trajectory_bag_msg(
                    0.0, tp, pp, qq, v=vel, w=w, frame_id=frame, body_frame=body))
        tilt_q = quat_from_axis_angle([1.0, 2.0, 0.5], tilt)
        for k in range(n):
            in_force = plans[-1] if second_plan_at is not None and t[k] >= second_plan_at \
                and second_frame is None else plans[0]
            pk, qk = _reference(t[k:k + 1], in_force[1])
            pos = pk[0] + np.asarray(offset)
            if extra_error is not None:
                pos = pos + extra_error(t[k])
            t_ns = int(round(t[k] * 1e9)) + 1_000_000   # received 1 ms after its stamp
            bag.write(f'{ns}/odom', t_ns, odometry_bag_msg(
                t[k], pos, quat_multiply(qk[0], tilt_q), np.zeros(6), world, body))
            tau = np.zeros(6) if wrench is None else wrench(k)
            bag.write(f'{ns}/cmd_wrench', t_ns, wrench_bag_msg(t[k], tau, body))
            if sliding:
                bag.write(f'{ns}/smc_controller/sliding_surface', t_ns,
                          float_array_bag_msg(np.full(6, 0.5)))
            if checkpoint_every and (k + 1) % checkpoint_every == 0:
                bag.checkpoint()
    return path


def _run(capsys, argv):
    code = evaluate_bag.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize('convention', ['enu_flu', 'ned_frd'])
@pytest.mark.parametrize('offset', [(0.1, 0.2, -0.3), (1.0, 0.0, 0.0)])
def test_constant_offset_metrics(tmp_path, convention, offset):
    bag = write_run(tmp_path / 'bag', convention, offset=offset, tilt=0.05)
    ev = evaluate_bag.evaluate(read_bag(bag))
    m = ev.metrics
    # The convention is inferred from the frame ids.
    assert ev.convention == convention
    assert 'inferred' in ev.convention_source
    assert_allclose(m['position_rmse_m'], np.linalg.norm(offset), rtol=1e-9)
    assert_allclose(m['position_max_m'], np.linalg.norm(offset), rtol=1e-9)
    # Per-axis errors are north, east, down: ENU (x, y, z) -> NED (y, x, -z).
    expected = np.abs(offset) if convention == 'ned_frd' else np.abs(
        [offset[1], offset[0], offset[2]])
    assert_allclose([m['position_rmse_x_m'], m['position_rmse_y_m'], m['position_rmse_z_m']],
                    expected, rtol=1e-9, atol=1e-12)
    assert_allclose(m['attitude_rmse_deg'], math.degrees(0.05), rtol=1e-6)
    assert_allclose(m['attitude_max_deg'], math.degrees(0.05), rtol=1e-6)
    assert m['samples'] == 501
    assert_allclose(m['duration_s'], 10.0)
    assert_allclose(m['iae_position_ms'], 10.0 * np.linalg.norm(offset), rtol=1e-9)
    assert_allclose(m['sliding_rms'], math.sqrt(6 * 0.25), rtol=1e-12)


def test_frame_convention_option_overrides_inference(tmp_path):
    bag = write_run(tmp_path / 'bag', 'enu_flu', offset=(0.1, 0.2, -0.3))
    ev = evaluate_bag.evaluate(read_bag(bag), convention='ned_frd')
    assert ev.convention == 'ned_frd' and 'given' in ev.convention_source
    assert_allclose([ev.metrics['position_rmse_x_m'], ev.metrics['position_rmse_y_m']],
                    [0.1, 0.2], rtol=1e-9)


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_namespaced_topics_and_storage(tmp_path, storage):
    bag = write_run(tmp_path / 'bag', ns='/bluerov2', storage=storage, duration=2.0)
    data = read_bag(bag)
    assert data.topics['odom'] == '/bluerov2/odom'
    assert data.topics['sliding_surface'] == '/bluerov2/smc_controller/sliding_surface'
    ev = evaluate_bag.evaluate(data)
    assert_allclose(ev.metrics['position_rmse_m'], np.linalg.norm([0.1, 0.2, -0.3]),
                    rtol=1e-9)


def test_namespace_selects_one_vehicle(tmp_path, capsys):
    bag = tmp_path / 'two'
    with BagWriter(bag) as out:
        for ns, offset in (('/a', 0.1), ('/a_b', 0.7)):
            src = write_run(tmp_path / ns.strip('/'), ns=ns, offset=(offset, 0.0, 0.0),
                            duration=1.0)
            for topic, kind in (('odom', ODOMETRY), ('trajectory', TRAJECTORY)):
                out.add_topic(f'{ns}/{topic}', kind)
            with Reader(src) as reader:
                for conn, t_ns, raw in reader.messages():
                    if topic_basename(conn.topic) in ('odom', 'trajectory'):
                        out.write_raw(conn.topic, t_ns, raw)
    code, _, err = _run(capsys, [str(bag), '--no-progress'])
    assert code == 1 and 'several' in _one_error_line(err)
    for ns, offset in (('/a', 0.1), ('a_b', 0.7)):
        ev = evaluate_bag.evaluate(read_bag(bag, namespace=ns))
        assert_allclose(ev.metrics['position_rmse_m'], offset, rtol=1e-9)


def test_latest_trajectory_in_force(tmp_path):
    # A second plan (displaced by (5, 5, -1) m) arrives at t = 4 s and the vehicle follows
    # it: the error stays the constant offset only if each odometry message is compared
    # with the plan in force at its log time.
    bag = write_run(tmp_path / 'bag', offset=(0.0, 0.3, 0.0), second_plan_at=4.0)
    ev = evaluate_bag.evaluate(read_bag(bag))
    assert ev.metrics['trajectory_messages'] == 2
    assert_allclose(ev.metrics['position_rmse_m'], 0.3, rtol=1e-9)
    assert_allclose(ev.metrics['position_max_m'], 0.3, rtol=1e-9)


def test_trajectory_logged_with_an_odometry_message_applies_after_it(tmp_path):
    # Plan 2 is logged at exactly the log time of the odometry stamped 4.0 s (received
    # 1 ms late): that message was answered with plan 1, the next ones with plan 2.
    bag = write_run(tmp_path / 'bag', offset=(0.0, 0.3, 0.0), second_plan_at=4.001)
    ev = evaluate_bag.evaluate(read_bag(bag))
    assert_allclose(ev.metrics['position_max_m'], 0.3, rtol=1e-9)


def test_rejected_trajectory_keeps_the_previous_plan(tmp_path):
    # The second plan is in frame 'map' while the odometry is in 'odom': the controller
    # rejects it and keeps following the first plan, and so does the evaluation.
    bag = write_run(tmp_path / 'bag', offset=(0.0, 0.3, 0.0), second_plan_at=4.0,
                    second_frame='map')
    ev = evaluate_bag.evaluate(read_bag(bag))
    assert ev.metrics['trajectories_rejected'] == 1
    assert_allclose(ev.metrics['position_rmse_m'], 0.3, rtol=1e-9)
    assert any("'map'" in note for note in ev.notes)


def test_no_valid_trajectory(tmp_path, capsys):
    bag = write_run(tmp_path / 'bag', duration=1.0, first_frame='map')
    code, out, err = _run(capsys, [str(bag), '--no-progress'])
    assert code == 1
    assert 'no valid trajectory message' in _one_error_line(err)


def test_odometry_before_the_first_trajectory_is_not_evaluated(tmp_path):
    bag = write_run(tmp_path / 'bag', t_first_traj=2.0)
    ev = evaluate_bag.evaluate(read_bag(bag))
    assert ev.metrics['before_trajectory'] == 100       # 2 s at 50 Hz
    assert ev.metrics['samples'] == 401
    assert_allclose(ev.metrics['start_time_s'], 2.0)


def test_invalid_and_out_of_order_odometry_dropped_like_the_controller(tmp_path):
    bag = tmp_path / 'bag'
    p_ok = np.array([1.0, 2.0, 3.0])
    q_ok = np.array([1.0, 0.0, 0.0, 0.0])
    rows = [(0.0, p_ok, q_ok), (0.1, p_ok, q_ok), (0.2, [np.nan, 0, 0], q_ok),
            (0.3, p_ok, [0.0, 0.0, 0.0, 0.0]), (0.25, p_ok, q_ok), (0.1, p_ok, q_ok),
            (0.4, p_ok, 2.0 * q_ok), (0.5, p_ok + [0.0, 0.0, 0.5], q_ok)]
    with BagWriter(bag) as out:
        out.add_topic('/odom', ODOMETRY)
        out.add_topic('/trajectory', TRAJECTORY)
        out.add_topic('/cmd_wrench', WRENCH)
        out.write('/trajectory', 0, trajectory_bag_msg(0.0, [0.0], [p_ok], [q_ok]))
        for k, (t, p, q) in enumerate(rows):
            out.write('/odom', k + 1, odometry_bag_msg(t, p, q, np.zeros(6)))
            tau = np.full(6, np.nan) if k == 2 else np.ones(6)
            out.write('/cmd_wrench', k + 1, wrench_bag_msg(t, tau))
    ev = evaluate_bag.evaluate(read_bag(bag))
    m = ev.metrics
    # Kept: t = 0, 0.1, 0.25, 0.4 (q normalised), 0.5; NaN and zero quaternion invalid;
    # t = 0.1 after 0.25 is out of order.
    assert (m['dropped_invalid'], m['dropped_out_of_order'], m['samples']) == (2, 1, 5)
    assert_allclose(m['position_max_m'], 0.5, rtol=1e-12)
    assert_allclose(m['attitude_max_deg'], 0.0, atol=1e-6)
    assert m['commands'] == 7
    assert any('non-finite cmd_wrench' in note for note in ev.notes)


def test_settle_time_leaves_the_transient_out(tmp_path):
    # 1 m extra error during the first 3 s; with --settle-time 3 only the offset remains.
    def bump(t):
        return np.array([1.0, 0.0, 0.0]) if t < 3.0 else np.zeros(3)
    bag = write_run(tmp_path / 'bag', offset=(0.0, 0.0, 0.2), extra_error=bump)
    full = evaluate_bag.evaluate(read_bag(bag))
    settled = evaluate_bag.evaluate(read_bag(bag), settle_time=3.0)
    assert full.metrics['position_max_m'] > 1.0
    assert_allclose(settled.metrics['position_rmse_m'], 0.2, rtol=1e-9)
    assert settled.metrics['samples'] == 351
    with pytest.raises(UuvSmcError, match='settle time'):
        evaluate_bag.evaluate(read_bag(bag), settle_time=60.0)


def test_wrench_metrics_from_the_bag(tmp_path):
    # Bang-bang surge force of +-4 N in FLU: chattering sum = 8 N per step.
    bag = write_run(tmp_path / 'bag', duration=2.0,
                    wrench=lambda k: np.array([4.0 * (-1) ** k, 0, 0, 0, 0, 1.5]))
    m = evaluate_bag.evaluate(read_bag(bag)).metrics
    assert m['commands'] == 101
    assert_allclose(m['chattering'], 8.0 * 100, rtol=1e-12)
    assert_allclose(m['force_rms_N'], 4.0, rtol=1e-12)
    assert_allclose(m['torque_rms_Nm'], 1.5, rtol=1e-12)
    assert_allclose(m['effort_force_Ns'], 8.0, rtol=1e-12)
    # A command that never moves below its magnitude is not a clip: without given
    # limits nothing is reported at saturation (issue 11: 4.08 s of a 4.1 s bag were
    # reported at saturation with a force RMS of 1 % of the limit).
    assert m['saturation_fraction'] == 0.0
    assert m['saturation_limits'] == [None] * 6
    assert m['saturation_limits_source'] == 'detected'
    given = evaluate_bag.evaluate(read_bag(bag), wrench_limits=[4.0, 0, 0, 0, 0, 400.0])
    assert_allclose(given.metrics['saturation_fraction'], 1.0)


def test_cli_json_table_and_plots(tmp_path, capsys):
    a = write_run(tmp_path / 'smc', offset=(0.1, 0.0, 0.0))
    b = write_run(tmp_path / 'pid', offset=(0.0, 0.4, 0.0), sliding=False)
    out_json = tmp_path / 'report' / 'metrics.json'
    plots = tmp_path / 'plots'
    code, out, err = _run(capsys, [str(a), str(b), '--json', str(out_json),
                                   '--plot', str(plots), '--no-progress'])
    assert code == 0, err
    header = out.splitlines()[0].split()
    assert header == ['metric', 'smc', 'pid']
    rmse_row = next(line for line in out.splitlines() if line.startswith('position RMSE'))
    assert rmse_row.split()[-2:] == ['0.1', '0.4']
    data = json.loads(out_json.read_text())
    assert [d['label'] for d in data] == ['smc', 'pid']
    for d, rmse in zip(data, (0.1, 0.4)):
        for key in ('position_rmse_m', 'position_max_m', 'attitude_rmse_deg', 'chattering'):
            assert isinstance(d[key], float), key
        assert_allclose(d['position_rmse_m'], rmse, rtol=1e-9)
        assert d['frame_convention'] == 'enu_flu'
    for name in ('path.png', 'errors.png', 'wrench.png', 'sliding.png'):
        f = plots / name
        assert f.is_file() and f.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n', name
    assert err == ''


def test_cli_json_to_stdout(tmp_path, capsys):
    a = write_run(tmp_path / 'run', duration=1.0)
    code, out, err = _run(capsys, [str(a), '--json', '-', '--no-progress'])
    assert code == 0
    (obj,) = json.loads(out)           # stdout holds the JSON only; the table is on stderr
    assert obj['bag'] == str(a)
    assert 'position RMSE' in err
    # Settling time is undefined for a moving reference: null, not NaN.
    assert obj['settling_time_s'] is None


def test_progress_bar(tmp_path, capsys, monkeypatch):
    a = write_run(tmp_path / 'run', duration=2.0)
    monkeypatch.setattr(evaluate_bag, 'PROGRESS_MIN_MESSAGES', 10)
    code, _, err = _run(capsys, [str(a)])
    assert code == 0
    assert '100.0%' in err and '#' in err
    code, _, err = _run(capsys, [str(a), '--no-progress'])
    assert code == 0 and err == ''


def _one_error_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith('evaluate_bag: error: ')
    assert 'Traceback' not in err
    return lines[0]


def test_missing_trajectory(tmp_path, capsys):
    a = write_run(tmp_path / 'run', trajectory=False, duration=1.0)
    code, out, err = _run(capsys, [str(a), '--no-progress'])
    assert code == 1 and out == ''
    line = _one_error_line(err)
    assert "no 'trajectory' topic" in line and '/odom' in line


def test_one_bad_bag_among_good_ones(tmp_path, capsys):
    good = write_run(tmp_path / 'good', duration=1.0)
    code, out, err = _run(capsys, [str(good), str(tmp_path / 'missing'), '--no-progress'])
    assert code == 1
    assert 'no such bag' in _one_error_line(err)
    assert out.splitlines()[0].split() == ['metric', 'good']


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
@pytest.mark.parametrize('damage', ['truncate', 'garbage'])
def test_corrupted_storage(tmp_path, capsys, storage, damage):
    bag = write_run(tmp_path / 'run', storage=storage, duration=4.0)
    (data_file,) = [f for f in Path(bag).iterdir() if f.name != 'metadata.yaml']
    raw = data_file.read_bytes()
    if damage == 'truncate':
        data_file.write_bytes(raw[:len(raw) // 2])
    else:
        rng = np.random.default_rng(3)
        data_file.write_bytes(raw[:64] + rng.bytes(len(raw) - 64))
    code, out, err = _run(capsys, [str(bag), '--no-progress'])
    assert code == 1 and out == ''
    assert str(bag) in _one_error_line(err)


def test_not_a_bag(tmp_path, capsys):
    (tmp_path / 'empty').mkdir()
    code, _, err = _run(capsys, [str(tmp_path / 'empty')])
    assert code == 1
    assert 'metadata.yaml' in _one_error_line(err)


@pytest.mark.parametrize('frame_id, child', [
    ('odom', 'base_link'), ('o', 'b'), ('world_frame_x', 'bluerov2/base_link_frd'),
    ('', ''), ('abc', 'abcd')])
def test_fast_odometry_decoder_matches_rosbags(frame_id, child):
    ts = typestore()
    rng = np.random.default_rng(5)
    raws, expected = [], []
    for i in range(20):
        p, q, nu = rng.normal(size=3), rng.normal(size=4), rng.normal(size=6)
        stamp = 1000.0 + 0.37 * i
        msg = odometry_bag_msg(stamp, p, q, nu, frame_id, child)
        msg.pose.covariance[:] = rng.normal(size=36)
        msg.twist.covariance[:] = rng.normal(size=36)
        raws.append(ts.serialize_cdr(msg, ODOMETRY))
        back = ts.deserialize_cdr(raws[-1], ODOMETRY)
        po, o = back.pose.pose.position, back.pose.pose.orientation
        lv, av = back.twist.twist.linear, back.twist.twist.angular
        expected.append([back.header.stamp.sec + 1e-9 * back.header.stamp.nanosec,
                         po.x, po.y, po.z, o.w, o.x, o.y, o.z,
                         lv.x, lv.y, lv.z, av.x, av.y, av.z])
    stamps, p, q, nu, frames = _read_odometry_fast(raws)
    got = np.column_stack([stamps, p, q, nu])
    assert_allclose(got, np.array(expected), rtol=0.0, atol=0.0)
    assert list(frames) == [(frame_id, child)]
    slow = _read_odometry_slow(raws)
    assert_allclose(np.column_stack(slow[:4]), got, rtol=0.0, atol=0.0)


def test_infer_convention():
    assert evaluate_bag.infer_convention('odom', 'base_link')[0] == 'enu_flu'
    assert evaluate_bag.infer_convention('odom_ned', 'base_link_frd')[0] == 'ned_frd'
    assert evaluate_bag.infer_convention('bluerov2/odom', 'bluerov2/base_link')[0] == \
        'enu_flu'
    conv, why = evaluate_bag.infer_convention('foo', 'bar')
    assert conv == 'enu_flu' and 'default' in why


# --------------------------------------------------------------------------- replay

def _params_file(path, nested=True, **gains):
    smc = {'lambda': [1.0, 1.0, 1.0, 2.0, 2.0, 1.5]}
    smc.update(gains)
    if nested:
        body = {'controller_type': 'smc', 'vehicle_config': 'bluerov2_heavy_wu', 'smc': smc}
    else:
        body = {'controller_type': 'smc', 'vehicle_config': 'bluerov2_heavy_wu'}
        body.update({f'smc.{k}': v for k, v in smc.items()})
    path.write_text(yaml.safe_dump({'/bluerov2/smc_controller': {'ros__parameters': body}}))
    return path


def _write_controlled_run(path, duration=6.0, rate=50.0):
    """Write a run whose cmd_wrench is what the core controller commands (computed here)."""
    from uuv_smc.core.control.laws import make_controller
    from uuv_smc.core.geometry import frames
    from uuv_smc.core.geometry.state import DesiredState
    from uuv_smc.core.model.thrusters import ThrusterAllocator
    from uuv_smc.core.model.vehicle_file import load_vehicle
    vehicle = load_vehicle('bluerov2_heavy_wu')
    limits = ThrusterAllocator(vehicle.thrusters).wrench_limits
    ctrl = make_controller('smc', vehicle, {'lambda': [1.0, 1.0, 1.0, 2.0, 2.0, 1.5]},
                           limits)
    n = int(round(duration * rate)) + 1
    t = np.arange(n) / rate
    tp = np.arange(0.0, duration + 1.0, 0.5)
    w_ref = np.array([0.0, 0.0, YAW_RATE])
    with BagWriter(path) as bag:
        bag.add_topic('/odom', ODOMETRY)
        bag.add_topic('/trajectory', TRAJECTORY, latched=True)
        bag.add_topic('/cmd_wrench', WRENCH)
        pp, qq = _reference(tp)
        bag.write('/trajectory', 0, trajectory_bag_msg(
            0.0, tp, pp, qq, v=np.tile(V_REF, (tp.size, 1)), w=np.tile(w_ref, (tp.size, 1))))
        for k in range(n):
            pk, qk = _reference(t[k:k + 1])
            offset = 0.3 * np.exp(-t[k]) * np.array([1.0, -0.5, 0.2])
            p_enu = pk[0] + offset
            q_enu = quat_multiply(qk[0], quat_from_axis_angle([1, 0, 0], 0.1 * np.exp(-t[k])))
            nu_flu = np.array([0.4, 0.1, 0.0, 0.0, 0.0, 0.05])
            desired = DesiredState(
                p=frames.world_position_to_ned(pk[0], 'enu_flu'),
                q=frames.quat_to_ned_frd(qk[0], 'enu_flu'),
                v=frames.world_vector_to_ned(V_REF, 'enu_flu'),
                w=frames.world_vector_to_ned(w_ref, 'enu_flu'))
            out = ctrl.update(t[k], frames.world_position_to_ned(p_enu, 'enu_flu'),
                              frames.quat_to_ned_frd(q_enu, 'enu_flu'),
                              frames.twist_to_frd(nu_flu, 'enu_flu'), desired,
                              0.0 if k == 0 else 1.0 / rate)
            t_ns = int(round(t[k] * 1e9)) + 1_000_000
            bag.write('/odom', t_ns, odometry_bag_msg(t[k], p_enu, q_enu, nu_flu))
            bag.write('/cmd_wrench', t_ns, wrench_bag_msg(
                t[k], frames.wrench_from_frd(out.tau, 'enu_flu')))
    return path


@pytest.mark.parametrize('nested', [True, False])
def test_replay_reproduces_the_recorded_controller(tmp_path, nested):
    bag = _write_controlled_run(tmp_path / 'bag')
    replay = evaluate_bag.load_replay(_params_file(tmp_path / 'p.yaml', nested))
    ev = evaluate_bag.evaluate(read_bag(bag), replay=replay)
    m = ev.metrics
    assert m['replay_matched'] == m['samples'] == 301
    assert m['force_rms_N'] > 1.0          # the recorded command is not trivially zero
    assert_allclose(m['replay_force_rms_diff_N'], 0.0, atol=1e-6)
    assert_allclose(m['replay_torque_rms_diff_Nm'], 0.0, atol=1e-6)
    assert_allclose(m['replay_force_rms_N'], m['force_rms_N'], rtol=1e-6)


def test_replay_with_other_gains_differs_and_cli(tmp_path, capsys):
    bag = _write_controlled_run(tmp_path / 'bag')
    params = _params_file(tmp_path / 'p.yaml', k=[20.0, 20.0, 20.0, 8.0, 8.0, 6.0])
    plots = tmp_path / 'plots'
    code, out, err = _run(capsys, [str(bag), '--replay', str(params), '--json', '-',
                                   '--plot', str(plots), '--no-progress'])
    assert code == 0, err
    (obj,) = json.loads(out)
    assert obj['replay_force_rms_diff_N'] > 0.5
    # Saturation is measured against the replayed vehicle's thruster limits.
    assert obj['saturation_limits_source'] == 'given'
    assert all(x > 10.0 for x in obj['saturation_limits'])
    assert 'replay: force RMS diff' in err
    assert (plots / 'wrench.png').is_file()


@pytest.mark.parametrize('controller_type', ['pid', 'inverse_dynamics'])
def test_replay_type_override_with_the_shipped_params(tmp_path, capsys, controller_type):
    from uuv_smc.core.config import resolve_config
    bag = _write_controlled_run(tmp_path / 'bag', duration=2.0)
    params = resolve_config('smc_bluerov2_heavy')
    code, out, err = _run(capsys, [str(bag), '--replay', str(params), '--replay-type',
                                   controller_type, '--json', '-', '--no-progress'])
    assert code == 0, err
    (obj,) = json.loads(out)
    assert f'replay: {controller_type} controller' in ' '.join(obj['notes'])
    assert obj['replay_matched'] == obj['samples']
    assert math.isfinite(obj['replay_force_rms_diff_N'])


@pytest.mark.parametrize('content, match', [
    ({'smc_controller': {'ros__parameters': {'smc': {'k': [-1.0] * 6}}}}, 'k'),
    ({'smc_controller': {'ros__parameters': {'vehicle_config': 'no_such_vehicle'}}},
     'no_such_vehicle'),
    ({'other_node': {'ros__parameters': {}}, 'third': {'ros__parameters': {}}},
     'no section'),
    (['not', 'a', 'mapping'], 'not a ROS parameters file'),
])
def test_replay_bad_params(tmp_path, capsys, content, match):
    bag = write_run(tmp_path / 'bag', duration=1.0)
    params = tmp_path / 'p.yaml'
    params.write_text(yaml.safe_dump(content))
    code, out, err = _run(capsys, [str(bag), '--replay', str(params)])
    assert code == 2 and out == ''
    line = _one_error_line(err)
    assert match in line


@pytest.mark.parametrize('mixed', [False, True])
def test_fast_wrench_and_array_decoders_match_rosbags(mixed):
    # mixed: frame ids and array sizes vary, so the messages differ in length (indexed
    # path, and the generic fallback for arrays); otherwise the strided path is used.
    ts = typestore()
    rng = np.random.default_rng(9)
    wraws, wexp, araws, aexp = [], [], [], []
    for i in range(30):
        frame = ('base_link' + 'x' * (i % 5)) if mixed else 'base_link'
        tau = rng.normal(size=6)
        stamp = 12.0 + 0.01 * i
        wraws.append(ts.serialize_cdr(wrench_bag_msg(stamp, tau, frame), WRENCH))
        back = ts.deserialize_cdr(wraws[-1], WRENCH)
        f, k = back.wrench.force, back.wrench.torque
        wexp.append([back.header.stamp.sec + 1e-9 * back.header.stamp.nanosec,
                     f.x, f.y, f.z, k.x, k.y, k.z])
        values = rng.normal(size=6 if not mixed or i % 2 else 4)
        araws.append(ts.serialize_cdr(float_array_bag_msg(values), FLOAT_ARRAY))
        aexp.append(np.r_[values, np.full(6 - values.size, np.nan)])
    t, tau, frames = _read_wrench(wraws)
    assert_allclose(np.column_stack([t, tau]), np.array(wexp), rtol=0.0, atol=0.0)
    assert list(frames)[0] == 'base_link' and len(frames) == (5 if mixed else 1)
    assert_allclose(_read_arrays(araws), np.array(aexp), rtol=0.0, atol=0.0)


def test_array_decoder_falls_back_for_a_layout():
    ts = typestore()
    types = ts.types
    dim = types['std_msgs/msg/MultiArrayDimension'](label='dof', size=6, stride=6)
    msg = types[FLOAT_ARRAY](
        layout=types['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0),
        data=np.arange(6.0))
    raw = ts.serialize_cdr(msg, FLOAT_ARRAY)
    assert _read_arrays_fast([raw]) is None
    assert_allclose(_read_arrays([raw, raw]), [np.arange(6.0)] * 2, atol=0.0)


def test_runs_without_ros(tmp_path):
    # evaluate_bag must not need a ROS install: block rclpy and the message packages.
    bag = write_run(tmp_path / 'bag', duration=1.0)
    code = (
        'import sys\n'
        "for name in ('rclpy', 'nav_msgs', 'geometry_msgs', 'std_msgs', 'trajectory_msgs',\n"
        "             'rosgraph_msgs', 'builtin_interfaces', 'rcl_interfaces'):\n"
        '    sys.modules[name] = None\n'
        'from uuv_smc.tools import evaluate_bag\n'
        f'sys.exit(evaluate_bag.main([{str(bag)!r}, "--json", "-", "--plot", '
        f'{str(tmp_path / "plots")!r}, "--no-progress"]))\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    (obj,) = json.loads(proc.stdout)
    assert_allclose(obj['position_rmse_m'], np.linalg.norm([0.1, 0.2, -0.3]), rtol=1e-9)


def test_chunked_decoding_matches(tmp_path, monkeypatch):
    bag = write_run(tmp_path / 'bag', duration=1.0, second_plan_at=0.5,
                    wrench=lambda k: np.arange(6.0) * k)
    whole = read_bag(bag)
    monkeypatch.setattr('uuv_smc.bag.reader.CHUNK', 7)
    chunked = read_bag(bag)
    for name in ('t', 'log_t', 'p', 'q', 'nu'):
        assert_allclose(getattr(chunked.odom, name), getattr(whole.odom, name), atol=0.0)
    assert_allclose(chunked.wrench.tau, whole.wrench.tau, atol=0.0)
    assert_allclose(chunked.sliding_surface.values, whole.sliding_surface.values, atol=0.0)
    assert chunked.odom.frame_ids == whole.odom.frame_ids == [('odom', 'base_link')]
    assert [m.log_t for m in chunked.trajectories] == [0.0, 0.5]


def test_odom_topic_selects_the_ground_truth(tmp_path, capsys):
    # Odometry 0.3 m off the reference, the simulator's ground truth 0.1 m off: the
    # option picks which one is evaluated (the demo reports both).
    path = tmp_path / 'bag'
    with BagWriter(path) as bag:
        bag.add_topic('/odom', ODOMETRY)
        bag.add_topic('/plant_simulator/ground_truth', ODOMETRY)
        bag.add_topic('/trajectory', TRAJECTORY, latched=True)
        times = np.array([0.0, 10.0])
        q_id = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1))
        bag.write('/trajectory', 0, trajectory_bag_msg(0.0, times, np.zeros((2, 3)), q_id))
        for k in range(1, 101):
            t = 0.05 * k
            for topic, x in (('/odom', 0.3), ('/plant_simulator/ground_truth', 0.1)):
                bag.write(topic, int(t * 1e9) + 1000, odometry_bag_msg(
                    t, [x, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], np.zeros(6)))
    results = {}
    for name in ('odom', 'ground_truth'):
        out = tmp_path / f'{name}.json'
        code, _, err = _run(capsys, [str(path), '--odom-topic', name, '--json', str(out),
                                     '--no-progress'])
        assert code == 0, err
        results[name] = json.loads(out.read_text())[0]
    assert_allclose(results['odom']['position_rmse_m'], 0.3, rtol=1e-9)
    assert_allclose(results['ground_truth']['position_rmse_m'], 0.1, rtol=1e-9)
    code, _, err = _run(capsys, [str(path), '--odom-topic', 'truth', '--no-progress'])
    assert code == 1 and "no 'truth' topic" in err


# ------------------------------------------------------------------ damaged and hostile bags

def test_random_bytes_in_the_middle_are_reported(tmp_path, capsys):
    # 1001 odometry messages in chunks of 100: the chunks before the damage are read, the
    # damaged one fails its CRC and is refused with those after it.
    bag = write_run(tmp_path / 'run', duration=20.0, checkpoint_every=100)
    (data_file,) = Path(bag).glob('*.mcap')
    raw = data_file.read_bytes()
    mid = len(raw) // 2
    data_file.write_bytes(raw[:mid] + np.random.default_rng(0).bytes(20000)
                          + raw[mid + 20000:])
    code, out, err = _run(capsys, [str(bag), '--no-progress'])
    # A result, with a warning on stderr that says how much of which topic was skipped.
    assert code == 0
    lines = [x for x in err.splitlines() if '/odom:' in x and 'warning' in x]
    assert len(lines) == 1
    read, total = (int(x) for x in lines[0].split('/odom: ')[1].split(' messages')[0]
                   .split(' of '))
    assert total == 1001 and 0 < read < total
    assert f'{total - read} skipped' in lines[0]
    assert 'warning' in out


def _still_odometry(bag, stamps):
    """Write a bag of a vehicle at rest, odometry stamped ``stamps`` in that order."""
    q = np.array([1.0, 0.0, 0.0, 0.0])
    with BagWriter(bag) as out:
        out.add_topic('/odom', ODOMETRY)
        out.add_topic('/trajectory', TRAJECTORY)
        out.write('/trajectory', 0, trajectory_bag_msg(0.0, [0.0], [np.zeros(3)], [q]))
        for k, t in enumerate(stamps):
            out.write('/odom', k + 1, odometry_bag_msg(t, np.zeros(3), q, np.zeros(6)))
    return bag


def test_shuffled_odometry_stamps_are_refused(tmp_path, capsys):
    bag = _still_odometry(tmp_path / 'bag', np.random.default_rng(1).permutation(300) * 0.02)
    code, out, err = _run(capsys, [str(bag), '--no-progress'])
    assert code == 1 and out == ''
    line = _one_error_line(err)
    assert 'of 300 odometry messages' in line and 'not evaluated' in line


def test_few_out_of_order_messages_are_warned(tmp_path, capsys):
    bag = _still_odometry(tmp_path / 'bag', [0.0, 0.02, 0.04, 0.01, 0.06, 0.08])
    code, _, err = _run(capsys, [str(bag), '--no-progress'])
    assert code == 0
    assert '1 out-of-order' in err and 'warning' in err


@pytest.mark.parametrize('content', [b'\x00\xff garbage \x01' * 50, b'a: [1, 2\n', b'- 1\n',
                                     b'smc_controller:\n  ros__parameters: 3\n'])
def test_garbage_replay_file_is_one_line_and_exit_2(tmp_path, capsys, content):
    bag = write_run(tmp_path / 'run', duration=1.0)
    params = tmp_path / 'params.yaml'
    params.write_bytes(content)
    code, out, err = _run(capsys, [str(bag), '--replay', str(params), '--no-progress'])
    assert code == 2 and out == ''
    assert '--replay' in _one_error_line(err)


@pytest.mark.parametrize('limits', [['nan'] * 6, ['1', '1', '1', '1', '1', 'inf'],
                                    ['1', '-1', '1', '1', '1', '1']])
def test_invalid_wrench_limits_exit_2(tmp_path, capsys, limits):
    bag = write_run(tmp_path / 'run', duration=1.0)
    code, out, err = _run(capsys, [str(bag), '--wrench-limits', *limits, '--no-progress'])
    assert code == 2 and out == ''
    assert '--wrench-limits' in _one_error_line(err)


def test_constant_small_command_is_not_saturation(tmp_path):
    # A steady force at 1 % of a 100 N limit for the whole bag: nothing at saturation.
    bag = write_run(tmp_path / 'bag', duration=4.1,
                    wrench=lambda k: np.array([1.0, 0.0, 0.5, 0.0, 0.0, 0.0]))
    m = evaluate_bag.evaluate(read_bag(bag)).metrics
    assert m['saturation_time_s'] == 0.0


def _json_value(value):
    """Return a metric as ``--json`` writes it (NaN as null)."""
    return None if isinstance(value, float) and math.isnan(value) else value


class _CleanRun(tuple):
    """(bag, MCAP bytes, metrics) with a short repr for hypothesis reports."""

    def __repr__(self):
        return f'<clean run {self[0]}>'


@pytest.fixture(scope='module')
def clean_run(tmp_path_factory):
    """Write a 6 s run (301 odometry messages) once; return it with its bytes and metrics."""
    bag = write_run(tmp_path_factory.mktemp('clean') / 'run', duration=6.0)
    (data_file,) = Path(bag).glob('*.mcap')
    return _CleanRun((bag, data_file.read_bytes(),
                      evaluate_bag.evaluate(read_bag(bag)).metrics))


@settings(max_examples=60, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(damage=st.sampled_from(['truncate', 'patch', 'zeros', 'metadata']),
       where=st.floats(0.0, 1.0), size=st.sampled_from([1, 9, 100, 5000, 20000]))
# 9 bytes inside a sliding_surface message: decoded to another sliding_rms, silently, by a
# reader that does not check the chunk CRC (1.22474 -> 1.22441 with exit 0, no warning)
@example(damage='patch', where=0.3796933287652574, size=9)
def test_damaged_bags_give_a_warning_or_one_line_never_a_silent_score(
        clean_run, tmp_path_factory, capsys, damage, where, size):
    bag, raw, clean = clean_run
    target = tmp_path_factory.mktemp('damaged') / 'run'
    target.mkdir()
    meta = (Path(bag) / 'metadata.yaml').read_text()
    pos = int(where * len(raw))
    if damage == 'truncate':
        data = raw[:pos]
    elif damage == 'patch':
        data = raw[:pos] + np.random.default_rng(pos).bytes(size) + raw[pos + size:]
    elif damage == 'zeros':
        data = raw[:pos] + bytes(size) + raw[pos + size:]
    else:
        data = raw
        cut = int(where * len(meta))
        meta = meta[:cut] + '\x00: [' + meta[cut + size:]
    (target / 'run.mcap').write_bytes(data)
    (target / 'metadata.yaml').write_text(meta)
    code, out, err = _run(capsys, [str(target), '--json', '-', '--no-progress'])
    assert 'Traceback' not in err
    if code == 0:
        (result,) = json.loads(out)
        changed = {k: (v, result[k]) for k, v in clean.items() if _json_value(v) != result[k]}
        # A score other than the clean bag's (fewer samples, or damaged values): only
        # with a warning that says what was skipped.
        assert not changed or 'warning' in err, changed
    else:
        assert code == 1 and out == ''
        _one_error_line(err)
