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
The pure evaluation (``uuv_smc.core.evaluation``) on NED/FRD arrays built by hand, no bag.

``evaluate_bag`` converts a bag once (``tools/bag_input.py``) and hands the arrays to
:func:`uuv_smc.core.evaluation.evaluate.evaluate_run`; these tests drive that core
directly, as any other recorder's data could.
"""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.evaluation.answered import answering_stamps
from uuv_smc.core.evaluation.answered import held_command
from uuv_smc.core.evaluation.evaluate import evaluate_run
from uuv_smc.core.evaluation.recorded import CommandSeries
from uuv_smc.core.evaluation.recorded import RecordedRun
from uuv_smc.core.trajectory.sampled import SampledTrajectory

OFFSET = np.array([0.1, 0.2, -0.3])


def _run(n=101, dt=0.1, traj_log=0.25, **kw):
    """Odometry at ``OFFSET`` from a straight NED reference logged at ``traj_log``."""
    t = np.arange(n) * dt
    p_ref = np.column_stack([0.5 * t, np.zeros(n), np.ones(n)])
    q = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    traj = SampledTrajectory(t, p_ref, q, v=np.tile([0.5, 0.0, 0.0], (n, 1)))
    fields = {'path': 'run', 'convention': 'ned_frd', 'convention_source': 'given', 't': t,
              'log_t': t.copy(), 'p': p_ref + OFFSET, 'q': q, 'nu': np.zeros((n, 6)),
              'q_norm': np.ones(n), 'trajectories': [(traj_log, traj)],
              'trajectory_messages': 1}
    fields.update(kw)
    return RecordedRun(**fields)


def test_offset_run_scores_the_offset_after_the_first_reference():
    ev = evaluate_run(_run(), label='x')
    m = ev.metrics
    # odometry logged at 0.0, 0.1, 0.2 precedes the reference (station keeping)
    assert m['before_trajectory'] == 3 and m['samples'] == 98
    assert_allclose(m['position_rmse_m'], np.linalg.norm(OFFSET), rtol=1e-12)
    assert_allclose(ev.e_p, np.tile(OFFSET, (98, 1)), atol=1e-12)
    assert 'no cmd_wrench topic' in ev.notes[-1]


def test_invalid_and_late_odometry_are_dropped_as_the_controller_drops_them():
    run = _run()
    run.p[10] = np.nan
    run.q_norm[20] = 0.0
    run.t[30] = run.t[29]          # not newer than the previous stamp
    ev = evaluate_run(run)
    assert ev.metrics['dropped_invalid'] == 2 and ev.metrics['dropped_out_of_order'] == 1
    assert ev.metrics['samples'] == 95
    assert any('2 invalid and 1 out-of-order' in n for n in ev.notes)


def test_no_reference_and_mostly_shuffled_stamps_are_refused():
    with pytest.raises(UuvSmcError, match='no valid trajectory message'):
        evaluate_run(_run(trajectories=[], rejected=['#0: wrong frame']))
    run = _run()
    run.t[50:] -= 100.0            # half of the run older than the first half
    with pytest.raises(UuvSmcError, match='not newer than an earlier one'):
        evaluate_run(run)


@pytest.mark.parametrize('stamped', [True, False])
def test_command_metrics_over_the_window(stamped):
    run = _run()
    tau = np.tile([2.0, 0.0, 0.0, 0.0, 0.0, 1.0], (run.t.size, 1))
    # unstamped commands are logged just after the odometry they answer
    t_cmd = run.t if stamped else run.log_t + 0.01
    run.wrench = CommandSeries(t=t_cmd, log_t=run.log_t + 0.01, tau=tau, stamped=stamped)
    ev = evaluate_run(run)
    assert_allclose(ev.metrics['force_rms_N'], 2.0, rtol=1e-12)
    assert_allclose(ev.metrics['torque_rms_Nm'], 1.0, rtol=1e-12)
    assert_allclose(ev.tau_t, ev.t, atol=1e-12)     # one command per evaluated sample


@pytest.mark.parametrize('cmd_log, stamps, keep', [
    ([0.05, 0.1, 0.25], [0.0, 0.1, 0.2], [True, True, True]),
    ([-0.1, 0.0, 1.0], [0.0, 0.3], [False, True, True]),
])
def test_answering_stamps(cmd_log, stamps, keep):
    t = np.array([0.0, 0.1, 0.2, 0.3])
    log_t = t.copy()
    got, mask = answering_stamps(t, log_t, np.array(cmd_log))
    assert_allclose(got, stamps, atol=0.0)
    assert mask.tolist() == keep


def test_held_command_holds_and_allocates():
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    t_cmd = np.array([0.5, 1.5])
    cmd = np.array([[1.0, 0, 0, 0, 0, 0], [2.0, 0, 0, 0, 0, 0]])
    assert_allclose(held_command(t, t_cmd, cmd)[:, 0], [0.0, 1.0, 1.0, 2.0, 2.0], atol=0.0)
    allocation = np.zeros((6, 2))
    allocation[0] = [1.0, 1.0]     # two thrusters pushing forward
    thrust = np.array([[1.0, 2.0], [3.0, 4.0]])
    assert_allclose(held_command(t, t_cmd, thrust, allocation)[:, 0],
                    [0.0, 3.0, 3.0, 7.0, 7.0], atol=1e-12)
