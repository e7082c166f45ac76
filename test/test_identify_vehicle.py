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

"""identify_vehicle: bags in, vehicle and bounds files out; ROS-free; lockstep end to end."""

import json
import math
import subprocess
import sys

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.bag.messages import float_array_bag_msg
from uuv_smc.bag.messages import odometry_bag_msg
from uuv_smc.bag.messages import wrench_bag_msg
from uuv_smc.bag.topics import FLOAT_ARRAY
from uuv_smc.bag.topics import ODOMETRY
from uuv_smc.bag.topics import WRENCH
from uuv_smc.bag.writer import BagWriter
from uuv_smc.core.geometry import frames
from uuv_smc.core.identification.result import DOFS
from uuv_smc.core.model.plant import Plant
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.tools import identify_vehicle
from uuv_smc.tools.identify_demo import CALM
from uuv_smc.tools.scenario import run_scenario
from uuv_smc.tools.scenario import Scenario
import yaml

RATE = 50.0
AMPLITUDE = np.array([25.0, 25.0, 30.0, 0.3, 0.3, 1.0])


def _command(t, seed=0):
    rng = np.random.default_rng(seed)
    tau = np.zeros((len(t), 6))
    for i in range(6):
        w = np.geomspace(0.2, 2.5, 4) * (1.0 + 0.07 * i)
        tau[:, i] = AMPLITUDE[i] / 2.0 * np.sin(
            np.outer(t, w) + rng.uniform(0, 6.3, 4)).sum(axis=1)
    return tau


#: The demo's odometry noise: velocity (m/s, rad/s) per DOF.
NOISE = np.array([0.01, 0.01, 0.01] + [math.radians(1.0)] * 3)


def write_bag(path, vehicle, duration=40.0, kind='wrench', n_values=None, nan_at=None,
              noise=False, scale=1.0, command=None, current=None, feedback=0.0):
    """
    Fly the plant open loop on a multi-sine wrench; record ENU/FLU odometry + command.

    ``noise`` adds the demo's white velocity noise to the odometry, ``scale`` multiplies
    the recorded command (not the flown one: a unit error), ``command`` replaces the
    multi-sine (a function of the time array), ``current`` is the plant's world current,
    ``feedback`` a velocity feedback gain on the measured (noisy) velocity, as a PID's
    derivative term, which feeds the noise back into the command.
    """
    plant = Plant(vehicle, current=current, x0=np.r_[0, 0, 5.0, 1, 0, 0, 0, np.zeros(6)])
    n = int(duration * RATE)
    t = np.arange(n) / RATE
    cmd = _command(t) if command is None else command(t)
    rng = np.random.default_rng(7)
    pinv = np.linalg.pinv(vehicle.allocation_matrix)
    with BagWriter(path) as bag:
        bag.add_topic('/odom', ODOMETRY)
        bag.add_topic('/cmd_wrench' if kind == 'wrench' else '/thruster_cmd',
                      WRENCH if kind == 'wrench' else FLOAT_ARRAY)
        for k in range(n):
            p, q = frames.pose_from_ned_frd(plant.p, plant.q, 'enu_flu')
            nu_frd = plant.nu + (rng.normal(0.0, NOISE) if noise else 0.0)
            nu = frames.twist_from_frd(nu_frd, 'enu_flu')
            cmd[k] -= feedback * nu_frd * np.r_[1.0, 1.0, 1.0, 0.02, 0.02, 0.02]
            if nan_at == k:
                nu = nu * np.nan
            t_ns = int(round(t[k] * 1e9)) + 1_000_000
            bag.write('/odom', t_ns, odometry_bag_msg(t[k], p, q, nu))
            if kind == 'wrench':
                bag.write('/cmd_wrench', t_ns + 1000, wrench_bag_msg(
                    t[k], frames.wrench_from_frd(scale * cmd[k], 'enu_flu')))
                plant.step(1.0 / RATE, tau=cmd[k])
            else:
                thrust = pinv @ cmd[k]
                bag.write('/thruster_cmd', t_ns + 1000,
                          float_array_bag_msg(scale * (thrust[:n_values] if n_values
                                                       else thrust)))
                plant.step(1.0 / RATE, thrust=thrust)
    return path


@pytest.fixture(scope='module')
def vb():
    return load_vehicle('bluerov2_heavy')


@pytest.fixture(scope='module')
def wrench_bag(vb, tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp('bags') / 'run', vb, duration=30.0)


def test_runs_without_ros_and_writes_loadable_files(vb, wrench_bag, tmp_path):
    # identify_vehicle must not need a ROS install: block rclpy and the message packages.
    out = tmp_path / 'myrov.yaml'
    code = (
        'import sys\n'
        "for name in ('rclpy', 'nav_msgs', 'geometry_msgs', 'std_msgs', 'trajectory_msgs',\n"
        "             'rosgraph_msgs', 'builtin_interfaces', 'rcl_interfaces'):\n"
        '    sys.modules[name] = None\n'
        'from uuv_smc.tools import identify_vehicle\n'
        f'sys.exit(identify_vehicle.main([{str(wrench_bag)!r}, "--prior", '
        f'"bluerov2_heavy_wu", "--out", {str(out)!r}, "--calm-water", "--json", "-", '
        f'"--plot", {str(tmp_path / "plots")!r}, "--no-progress"]))\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=180)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    for i, d in enumerate(DOFS[:3] + DOFS[5:]):
        k = DOFS.index(d)
        assert_allclose(report['effective_inertia'][d], vb.M[k, k], rtol=0.05, err_msg=d)
    assert 'through the saturation and first-order lag' in report['bags'][0]['actuators']
    vehicle = load_vehicle(out)
    assert vehicle.name == 'myrov' and len(vehicle.thrusters) == 8
    bounds = yaml.safe_load((tmp_path / 'myrov_bounds.yaml').read_text())
    ros = bounds['/**']['ros__parameters']
    assert load_vehicle(ros['vehicle_config']).name == 'myrov'
    assert 0.05 <= ros['smc']['mass_uncertainty'] < 1.0
    assert (tmp_path / 'plots' / 'identification_heldout.png').stat().st_size > 10000


def test_thruster_commands_through_the_prior_layout(vb, tmp_path, capsys):
    bag = write_bag(tmp_path / 'thrust', vb, duration=20.0, kind='thrust')
    out = tmp_path / 'x.yaml'
    assert identify_vehicle.main([str(bag), '--prior', 'bluerov2_heavy_wu', '--out',
                                  str(out), '--calm-water', '--no-progress',
                                  '--json', str(tmp_path / 'r.json')]) == 0
    report = json.loads((tmp_path / 'r.json').read_text())
    assert 'thruster_cmd' in report['bags'][0]['input']
    assert_allclose(report['effective_inertia']['surge'], vb.M[0, 0], rtol=0.05)


@pytest.mark.parametrize('case, argv, code, message', [
    ('no_command', [], 1, 'no commanded wrench or thruster commands'),
    ('short', [], 1, 'too short'),
    ('nan', [], 1, 'non-finite'),
    ('thrusters', [], 1, 'has 7 values per message, the prior has 8 thrusters'),
    ('wrench', ['--fix', 'mas=3'], 2, '--fix mas: unknown name'),
    ('wrench', ['--fix', 'linear_damping.surge=-50'], 2,
     '--fix linear_damping.surge=-50: must be >= 0'),
    ('wrench', ['--current-block', '0.1'], 2, '--current-block 0.1: below the minimum of 10 s'),
    ('wrench', ['--current-block', '3'], 2, '--current-block 3: below the minimum of 10 s'),
    ('x1000', [], 1, '100 % of the commands exceed the thrust limits of the prior'),
    ('x1000', ['--no-actuator-model'], 1, 'exceed the thrust limits of the prior'),
    ('wrench', ['--odom-topic', 'ground_truth'], 1, "no 'ground_truth' topic"),
])
def test_bad_input_one_line_reason(vb, tmp_path, capsys, case, argv, code, message):
    if case == 'no_command':
        bag = tmp_path / 'b'
        with BagWriter(bag) as w:
            w.add_topic('/odom', ODOMETRY)
            for k in range(10):
                w.write('/odom', k * 20_000_000, odometry_bag_msg(
                    k * 0.02, np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(6)))
    else:
        bag = write_bag(tmp_path / 'b', vb, duration={'short': 3.0}.get(case, 12.0),
                        kind='thrust' if case == 'thrusters' else 'wrench',
                        n_values=7 if case == 'thrusters' else None,
                        nan_at=100 if case == 'nan' else None,
                        scale=1000.0 if case == 'x1000' else 1.0)
    got = identify_vehicle.main([str(bag), '--prior', 'bluerov2_heavy_wu', '--out',
                                 str(tmp_path / 'o.yaml'), '--no-progress', *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert got == code
    assert len(err) == 1 and err[0].startswith('identify_vehicle: error: '), err
    assert message in err[0]
    assert 'Traceback' not in err[0]
    assert not (tmp_path / 'o.yaml').exists()


@pytest.fixture(scope='module')
def feedback_bag(vb, tmp_path_factory):
    # the demo's odometry noise fed back into the command, as the PID that flies the
    # excitation run does
    return write_bag(tmp_path_factory.mktemp('bags') / 'fb', vb, duration=30.0, noise=True,
                     feedback=100.0)


@pytest.mark.parametrize('window', [0.01, 0.2])
def test_a_window_too_short_for_the_noise_is_refused(feedback_bag, tmp_path, capsys, window):
    # before: exit 0 with inertias 24 % low (0.2 s) and negative added masses [ID] (0.01 s)
    out = tmp_path / 'o.yaml'
    got = identify_vehicle.main([str(feedback_bag), '--prior', 'bluerov2_heavy_wu', '--out',
                                 str(out), '--calm-water', '--no-progress', '--window',
                                 str(window)])
    err = capsys.readouterr().err.strip().splitlines()
    assert got == 2 and len(err) == 1, err
    assert f'--window {window:g}: too short for the velocity noise' in err[0]
    assert 'use --window 0.' in err[0]
    assert not out.exists()


def test_the_default_window_identifies_the_noisy_feedback_run(vb, feedback_bag, tmp_path):
    report = tmp_path / 'r.json'
    assert identify_vehicle.main([str(feedback_bag), '--prior', 'bluerov2_heavy_wu', '--out',
                                  str(tmp_path / 'o.yaml'), '--calm-water', '--no-progress',
                                  '--json', str(report)]) == 0
    res = json.loads(report.read_text())
    for d in ('surge', 'sway', 'heave', 'yaw'):
        i = DOFS.index(d)
        assert res['dof_status'][d]['identified'], res['dof_status'][d]
        assert_allclose(res['effective_inertia'][d], vb.M[i, i], rtol=0.05, err_msg=d)
        assert res['values'][f'added_mass.{d}'] >= 0.0


def test_station_keeping_identifies_no_current(vb, tmp_path, capsys):
    # holding station in a 0.21 N, 0.21 E current: the velocity is only noise, nothing is
    # identified, and neither is the current (before: 0.60 N, 0.01 E m/s +- 0.002) nor
    # W - B (before: 1.02 +- 0.037 [ID] although heave was not identified)
    cur = np.array([0.21, 0.21, 0.0])
    plant = Plant(vb, current=cur)
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    hold = -np.asarray(vb.M) @ plant.model.acceleration(q0, np.zeros(6), np.zeros(6), cur)
    bag = write_bag(tmp_path / 'sk', vb, duration=30.0, noise=True, feedback=100.0,
                    current=cur, command=lambda t: np.tile(hold, (len(t), 1)))
    out, report = tmp_path / 'o.yaml', tmp_path / 'r.json'
    assert identify_vehicle.main([str(bag), '--prior', 'bluerov2_heavy_wu', '--out', str(out),
                                  '--no-progress', '--json', str(report)]) == 0
    table = capsys.readouterr().out
    res = json.loads(report.read_text())
    assert not any(s['identified'] for s in res['dof_status'].values())
    assert 'current: NOT identified (surge and sway not both identified' in table
    assert res['current_ned_mps'][:2] == [None, None]
    assert res['source']['net_weight'] == 'prior'
    text = out.read_text()
    assert 'The current is not identified' in text
    assert 'from W - B = -1.962 [PRIOR' in text


def _copy_prior(tmp_path):
    prior = tmp_path / 'prior.yaml'
    prior.write_text(open(load_vehicle('bluerov2_heavy_wu').source).read())
    return prior


@pytest.mark.parametrize('case', ['out_is_prior', 'bounds_is_prior', 'plot_is_a_file',
                                  'bounds_is_a_dir', 'out_under_a_file'])
def test_outputs_are_checked_before_anything_is_written(wrench_bag, tmp_path, capsys, case):
    prior = _copy_prior(tmp_path)
    before = prior.read_text()
    (tmp_path / 'afile').write_text('x')
    (tmp_path / 'adir').mkdir()
    out = tmp_path / 'o.yaml'
    extra = {'out_is_prior': [],
             'bounds_is_prior': ['--bounds', str(tmp_path / 'sub' / '..' / 'prior.yaml')],
             'plot_is_a_file': ['--plot', str(tmp_path / 'afile')],
             'bounds_is_a_dir': ['--bounds', str(tmp_path / 'adir')],
             'out_under_a_file': []}[case]
    if case == 'out_is_prior':
        out = tmp_path / '.' / 'prior.yaml'
    elif case == 'out_under_a_file':
        out = tmp_path / 'afile' / 'o.yaml'
    got = identify_vehicle.main([str(wrench_bag), '--prior', str(prior), '--out', str(out),
                                 '--calm-water', '--no-progress', *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert got == 2 and len(err) == 1, err
    message = {'out_is_prior': 'the same file as the prior',
               'bounds_is_prior': 'the same file as the prior',
               'plot_is_a_file': 'is not a directory',
               'bounds_is_a_dir': 'is a directory',
               'out_under_a_file': 'is not a directory'}[case]
    assert message in err[0], err
    assert prior.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['adir', 'afile', 'prior.yaml']


def test_ctrl_c_prints_one_line_and_exits_130(wrench_bag, tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(identify_vehicle, 'identify', interrupted)
    got = identify_vehicle.main([str(wrench_bag), '--prior', 'bluerov2_heavy_wu', '--out',
                                 str(tmp_path / 'o.yaml'), '--no-progress'])
    err = capsys.readouterr().err.strip().splitlines()
    assert got == 130 and err == ['identify_vehicle: interrupted'], err


def test_the_current_fit_shows_progress(wrench_bag, tmp_path, capsys):
    assert identify_vehicle.main([str(wrench_bag), '--prior', 'bluerov2_heavy_wu', '--out',
                                  str(tmp_path / 'o.yaml'), '--current-block', '10']) == 0
    err = capsys.readouterr().err
    assert 'fit: [' in err and err.endswith('\n'), err


def test_lockstep_excitation_run_identifies_the_plant(domain_id, tmp_path):
    # A shorter version of ./run_demo.sh --identify through the whole ROS stack, in
    # lockstep (deterministic: the same files give bit-identical bags): the PID flies
    # 12 s of excitation per DOF on the [VB] plant with the demo's odometry noise in calm
    # water; identify_vehicle starts from the [WU] prior.
    traj = {'excitation.dofs': ['surge', 'sway', 'heave', 'yaw'], 'excitation.segment': 12.0,
            'excitation.joint': 0.0}
    run = run_scenario(Scenario(
        duration=64.0, plant_config='plant_bluerov2_heavy_current',
        controller_config='smc_bluerov2_heavy', trajectory_config='trajectory_excitation',
        controller_type='pid', plant_overrides=dict(CALM), trajectory_overrides=traj),
        tmp_path / 'bag', domain_id=domain_id, progress=False, executor='events')
    assert run['sim_time'] >= 64.0 and not run['interrupted']
    report = tmp_path / 'report.json'
    assert identify_vehicle.main([run['bag'], '--prior', 'bluerov2_heavy_wu', '--out',
                                  str(tmp_path / 'id.yaml'), '--calm-water', '--no-progress',
                                  '--json', str(report)]) == 0
    res = json.loads(report.read_text())
    vb = load_vehicle('bluerov2_heavy')
    errors = {}
    for d in ('surge', 'sway', 'heave', 'yaw'):
        i = DOFS.index(d)
        assert res['dof_status'][d]['identified'], res['dof_status'][d]
        u = res['speed_rms'][i]
        damp = res['values'][f'linear_damping.{d}'] * u \
            + res['values'][f'quadratic_damping.{d}'] * u * u
        true = vb.linear_damping[i, i] * u + vb.quadratic_damping[i] * u * u
        errors[d] = (res['effective_inertia'][d] / vb.M[i, i] - 1.0, damp / true - 1.0)
    # roll and pitch were not excited: reported so, with the prior's values
    for d in ('roll', 'pitch'):
        assert not res['dof_status'][d]['identified']
        assert res['source'][f'added_mass.{d}'] == 'prior'
    # measured (deterministic): inertia +0.1 / +0.8 / +1.3 / +2.4 %, damping force at the
    # RMS speed +2.5 / +5.0 / +3.7 / +10.4 % (surge, sway, heave, yaw); the run is 4x
    # shorter than the demo's, the yaw damping is the hardest (the smallest forces).
    for d, (e_m, e_d) in errors.items():
        assert abs(e_m) < 0.05, errors
        assert abs(e_d) < (0.2 if d == 'yaw' else 0.08), errors
    assert abs(res['values']['net_weight'] - (vb.weight - vb.buoyancy)) < 0.2
