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
from uuv_smc.core import frames
from uuv_smc.core.dynamics import Plant
from uuv_smc.core.identification import DOFS
from uuv_smc.core.vehicle import load_vehicle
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
                        nan_at=100 if case == 'nan' else None)
    got = identify_vehicle.main([str(bag), '--prior', 'bluerov2_heavy_wu', '--out',
                                 str(tmp_path / 'o.yaml'), '--no-progress', *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert got == code
    assert len(err) == 1 and err[0].startswith('identify_vehicle: error: '), err
    assert message in err[0]
    assert 'Traceback' not in err[0]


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
