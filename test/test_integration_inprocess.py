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
In-process closed loop: the three nodes and the recorder on one executor, shipped configs.

The robustness scenario of the demo: the BlueROV2 Heavy simulator ([VB] model, thrusters
with saturation and lag, 0.3 m/s ocean current, odometry noise) flown by the controller
with the *other* published model ([WU]) as its nominal model, along the shipped helix, in
lockstep for 60 simulated seconds. Each run gets its own Context and domain id; the
parameter files are passed as ``--params-file`` exactly as on the command line. The bag
is then evaluated with ``evaluate_bag`` and the results asserted.
"""

import json
import math

import numpy as np
import pytest

from uuv_smc.bag.reader import read_bag
from uuv_smc.core.config import read_ros_params
from uuv_smc.core.config import resolve_config
from uuv_smc.tools import evaluate_bag
from uuv_smc.tools.scenario import run_scenario
from uuv_smc.tools.scenario import Scenario

SCENARIO = {'plant_config': 'plant_bluerov2_heavy_current',
            'controller_config': 'smc_bluerov2_heavy', 'trajectory_config': 'trajectory_helix'}


def _evaluate(bag, tmp_path):
    out = tmp_path / f'{bag.name}.json'
    assert evaluate_bag.main([str(bag), '--json', str(out), '--no-progress']) == 0
    return json.loads(out.read_text())[0]


@pytest.mark.slow
def test_smc_tracks_the_helix_through_the_ros_stack_and_beats_pid(domain_id, tmp_path):
    results = {}
    for controller_type in ('smc', 'pid'):
        bag = tmp_path / f'bag_{controller_type}'
        run = run_scenario(Scenario(duration=60.0, controller_type=controller_type, **SCENARIO),
                           bag, domain_id=domain_id, label=controller_type, progress=False)
        assert run['sim_time'] >= 60.0 and not run['interrupted']
        data = read_bag(bag)
        # Every odometry message was answered by exactly one wrench with its stamp.
        answered = np.isin(data.odom.t, data.wrench.t)
        assert answered.mean() > 0.999, f'{controller_type}: {answered.mean():.4f} answered'
        assert np.all(np.isfinite(data.wrench.tau))
        assert data.sliding_surface is not None and data.sliding_surface.values.shape[0] > 2900
        assert data.sliding_surface.values.shape[1] == 6
        results[controller_type] = _evaluate(bag, tmp_path)

    smc, pid = results['smc'], results['pid']
    # Bounds: the core harness tunes smc to ~0.05 m RMSE on this scenario (docs/theory.md);
    # through the ROS stack (generator's sampled plan, lockstep, rosbag) we measured
    # 0.064 m. 0.10 m leaves room for machine differences but fails a broken law or a
    # frame error (those give decimetres to metres).
    assert smc['position_rmse_m'] < 0.10, smc
    assert smc['position_max_m'] < 0.30, smc
    assert smc['attitude_rmse_deg'] < 2.0, smc
    # The headline claim, end to end: the default SMC beats the shipped PID clearly
    # (measured 0.064 vs 0.174 m), at a comparable chattering level.
    assert smc['position_rmse_m'] < 0.7 * pid['position_rmse_m'], (smc, pid)
    assert smc['chattering'] < 1.3 * pid['chattering'], (smc, pid)


# The RexROV files ship smc.start_estimate on (0.3 s, theory eq. 6.4); the BlueROV2
# files have it off. Both demo vehicles are covered (RexROV over 12 s: the estimate acts
# in the first 0.3 s, the first rolling-horizon republication arrives after 10 s).
DETERMINISM_CASES = {
    'bluerov2_heavy': (dict(SCENARIO), 15.0),
    'rexrov': ({'plant_config': 'plant_rexrov_current', 'controller_config': 'smc_rexrov',
                'trajectory_config': 'trajectory_helix'}, 12.0),
}


@pytest.mark.slow
@pytest.mark.parametrize('vehicle', sorted(DETERMINISM_CASES))
def test_lockstep_closed_loop_is_bit_for_bit_deterministic(vehicle, domain_id, tmp_path):
    # Same seed, same files: the whole loop (generator, controller, simulator) repeats
    # exactly -- the contract's promise for lockstep mode -- and does not depend on the
    # executor either (the demo runs on rclpy's EventsExecutor, twice as fast).
    files, duration = DETERMINISM_CASES[vehicle]
    if vehicle == 'rexrov':
        params = read_ros_params(resolve_config(files['controller_config']))
        assert params['smc.start_estimate'] > 0.0  # the case exists to cover the estimate
    # The promise holds while every answer arrives within lockstep_timeout (wall s): a
    # longer stall of the process on a loaded machine lets the simulator continue with
    # the last input, and the controller's steady-clock watchdog records a zero wrench
    # (measured: a 1.5 s SIGSTOP with the shipped 1 s / 0.5 s changed the run from
    # t = 10.2 s on). Both timeouts are raised here, which changes nothing else: with
    # them a run stopped for 1.5 s repeats the undisturbed one bit for bit.
    stall_proof = {'plant_overrides': {'lockstep_timeout': 120.0},
                   'controller_overrides': {'odom_timeout': 120.0}}
    series = []
    for executor in ('single_threaded', 'events'):
        bag = tmp_path / f'bag_{executor}'
        run_scenario(Scenario(duration=duration, **files, **stall_proof), bag,
                     domain_id=domain_id, progress=False, executor=executor)
        series.append(read_bag(bag))
    a, b = series
    n = min(len(a.odom.t), len(b.odom.t))
    assert n >= 0.95 * duration * 50
    for key in ('t', 'p', 'q', 'nu'):
        assert np.array_equal(getattr(a.odom, key)[:n], getattr(b.odom, key)[:n]), key
    m = min(len(a.wrench.t), len(b.wrench.t))
    assert m >= n - 1
    assert np.array_equal(a.wrench.tau[:m], b.wrench.tau[:m])


@pytest.mark.slow
def test_enu_and_ned_conventions_give_the_same_motion(domain_id, tmp_path):
    # The same physical scenario, once with every node in ENU/FLU (the shipped files) and
    # once in NED/FRD: positions, yaws and the current are restated by hand in NED, the
    # frame ids follow the convention. The recorded motions, both expressed in NED, agree.
    from uuv_smc.core.geometry import frames
    ned_frames = {'frame_convention': 'ned_frd', 'world_frame': 'odom_ned',
                  'body_frame': 'base_link_frd'}
    ned = Scenario(
        duration=15.0, **SCENARIO,
        plant_overrides=dict(ned_frames, **{'initial.position': [0.0, 0.0, 2.0],
                                            'initial.orientation': [0.0, 0.0, math.pi / 2],
                                            'current.mean': [0.2121, 0.2121, 0.0]}),
        controller_overrides=dict(ned_frames),
        trajectory_overrides=dict(ned_frames, **{'start.position': [0.0, 0.0, 2.0],
                                                 'start.yaw': math.pi / 2}))
    runs = {}
    for name, scenario in (('enu', Scenario(duration=15.0, **SCENARIO)), ('ned', ned)):
        bag = tmp_path / f'bag_{name}'
        run_scenario(scenario, bag, domain_id=domain_id, progress=False)
        runs[name] = read_bag(bag)
    enu, ned_run = runs['enu'].odom, runs['ned'].odom
    assert (enu.frame_id, ned_run.frame_id) == ('odom', 'odom_ned')
    n = min(len(enu.t), len(ned_run.t))
    assert n >= 0.95 * 15.0 * 50
    p_enu_in_ned = frames.world_position_to_ned(enu.p[:n], 'enu_flu')
    travelled = np.linalg.norm(p_enu_in_ned[-1] - p_enu_in_ned[0])
    assert travelled > 1.0  # the vehicle really moved along the helix
    # Equal up to rounding of the frame conversions (1e-15 m) grown over 750 steps.
    np.testing.assert_allclose(ned_run.p[:n], p_enu_in_ned, rtol=0.0, atol=1e-6)
    nu_enu_in_frd = frames.twist_to_frd(enu.nu[:n], 'enu_flu')
    np.testing.assert_allclose(ned_run.nu[:n], nu_enu_in_frd, rtol=0.0, atol=1e-5)


@pytest.mark.parametrize('estimator', ['model_aided', 'kinematic'])
def test_a_scenario_with_an_estimator_flies_on_it_and_records_the_truth(
        domain_id, tmp_path, estimator):
    # Scenario.estimator: the simulator's sensors through state_estimator in lockstep; the
    # controller flies on the estimator's odom, the truth is recorded beside it.
    from uuv_smc.tools.scenario import GROUND_TRUTH
    from uuv_smc.tools.scenario import plant_start

    start = plant_start('plant_rexrov')
    bag = tmp_path / 'bag'
    scenario = Scenario(
        duration=3.0, plant_config='plant_rexrov', controller_config='smc_rexrov',
        trajectory_config='trajectory_hold', estimator=estimator,
        trajectory_overrides={'hold.position': start['start.position'],
                              'hold.yaw': [start['start.yaw']]})
    run = run_scenario(scenario, bag, domain_id=domain_id, progress=False)
    assert run['sim_time'] >= 3.0 and not run['interrupted']
    truth = read_bag(bag, odom_topic=GROUND_TRUTH).odom
    data = read_bag(bag)
    est = data.odom
    # one estimate per step, stamped like the step; every one answered by one wrench
    n = len(truth.t)
    assert n >= 0.95 * 3.0 * 50 and abs(len(est.t) - n) <= 1
    m = min(n, len(est.t))
    np.testing.assert_array_equal(est.t[:m], truth.t[:m])
    assert np.isin(est.t, data.wrench.t).mean() > 0.99
    # the controller's odom is the estimate, not the simulator's exact state: it differs
    # from the truth, by the first USBL fixes' error at most (0.5 m, 3 sigma)
    err = np.linalg.norm(est.p[:m] - truth.p[:m], axis=1)
    assert np.all(np.isfinite(err)) and 0.0 < np.max(err) < 1.5
