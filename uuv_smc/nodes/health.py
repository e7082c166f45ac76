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
The ``/diagnostics`` status of each node: its levels, thresholds and key/values.

Each ``*_status(node, window)`` reads the counters and state the node keeps anyway (once
per second, from the :class:`uuv_smc.nodes.diagnostics.DiagnosticsPublisher` timer) and
returns ``(level, message, values)``. "In the last second" is the increase since the
previous report (:class:`uuv_smc.nodes.diagnostics.Window`). The levels, first match wins
(also in the README's contract section):

``smc_controller``
    STALE: no valid odometry received yet. ERROR: odometry older than ``odom_timeout``
    (node or steady clock; the zero wrench is being published) or a non-finite
    controller output in the last second. WARN: disarmed, the wrench saturated in more
    than :data:`SATURATION_WARN` of the answers of the last second, or odometry or a
    trajectory refused in the last second. OK otherwise.
``plant_simulator``
    ERROR: the simulated state diverged (simulation stopped). STALE: lockstep waiting for
    the controller (not started). WARN: the input is zeroed (no command younger than
    ``cmd_timeout``), thrusters failed, or in the last second a lockstep timeout, a
    rejected or an unmatched command. OK otherwise.
``trajectory_generator``
    STALE: no plan yet (waiting for the clock or the start odometry). WARN: a path, goal
    or start odometry refused in the last second. OK otherwise.
``bag_recorder``
    ERROR: the bag is closed. WARN: a topic's type is unknown to the typestore (not
    recorded). STALE: nothing written yet. OK otherwise.
``state_estimator``
    STALE: no measurement yet. ERROR: no sensor live. WARN: a sensor that was live went
    silent (older than its ``timeout.*``), or inputs dropped or refused in the last
    second. OK otherwise, naming the live sensors.
"""

from uuv_smc.nodes.diagnostics import ERROR
from uuv_smc.nodes.diagnostics import OK
from uuv_smc.nodes.diagnostics import STALE
from uuv_smc.nodes.diagnostics import WARN

#: Fraction of the last second's answers with a saturated wrench above which it warns.
SATURATION_WARN = 0.5


def _seconds(t):
    """Return a time (s) as text with millisecond resolution (epoch times too)."""
    return None if t is None else f'{t:.3f}'


def _first(checks, values, ok):
    for level, condition, message in checks:
        if condition:
            return level, message, values
    return OK, ok, values


def controller_status(node, window):
    """Return the ``(level, message, values)`` of a :class:`SmcController`."""
    steady_age = (node._steady.now().nanoseconds - node._last_odom_steady_ns) * 1e-9
    clock_age = (node.get_clock().now().nanoseconds - node._last_odom_ns) * 1e-9
    never = node._last_stamp_ns is None
    dropped = dict(node.dropped)
    refused = {reason: window.delta('drop ' + reason, n) for reason, n in dropped.items()}
    rejected_now = window.delta('trajectories rejected', node.trajectories_rejected)
    controlled = window.delta('controlled', node.controlled)
    saturated = window.delta('saturated', node.saturated)
    fraction = saturated / controlled if controlled else 0.0
    timeout = node._effective_timeout()
    traj = node._trajectory
    values = [
        ('armed', node.enabled),
        ('controller type', node._controller_type),
        ('odometry age (s)', None if never else max(steady_age, clock_age)),
        ('odometry rate (Hz)', window.rate('answered', node.answered)),
        ('odom_timeout (s)', timeout),
        ('answered', node.answered),
        ('saturated fraction (last second)', fraction),
        ('disabled thrusters', list(node.disabled_thrusters)),
        ('trajectory points', 0 if traj is None else len(traj)),
        ('trajectory t0 (s)', None if traj is None else _seconds(traj.t_start)),
        ('trajectory end (s)', None if traj is None else _seconds(traj.t_end)),
        ('trajectories accepted', node.trajectories_accepted),
        ('trajectories rejected', node.trajectories_rejected),
    ]
    refusals = sum(n for reason, n in refused.items() if reason != 'non_finite_output')
    values += [(f'refused {reason}', n) for reason, n in dropped.items()]
    values.append(('odometry refused (last second)', refusals))
    return _first([
        (STALE, never, 'no odometry received yet'),
        (ERROR, node.timed_out or max(steady_age, clock_age) > timeout,
         f'odometry older than odom_timeout ({timeout:g} s): zero wrench'),
        (ERROR, refused.get('non_finite_output', 0) > 0,
         'non-finite controller output in the last second: zero wrench, reset'),
        (WARN, not node.enabled, 'disarmed: zero wrench'),
        (WARN, fraction > SATURATION_WARN,
         f'wrench saturated in {100 * fraction:.0f} % of the last second'),
        (WARN, refusals + rejected_now > 0,
         f'{refusals} odometry and {rejected_now} trajectories refused in the last second'),
    ], values, 'answering odometry')


def plant_status(node, window):
    """Return the ``(level, message, values)`` of a :class:`PlantSimulator`."""
    lockstep = node._mode == 'lockstep'
    now_ns = node._t_ns if lockstep else node.get_clock().now().nanoseconds
    age = None if node._cmd_stamp_ns is None else (now_ns - node._cmd_stamp_ns) * 1e-9
    failed = list(node.plant.failed_thrusters)
    timeouts = window.delta('timeouts', node.timeouts)
    rejected = window.delta('rejected', node.rejected_count)
    unmatched = window.delta('unmatched', node.unmatched_count)
    values = [
        ('mode', node._mode),
        ('input', node._input),
        ('sim time (s)', _seconds(node.sim_time)),
        ('step rate (Hz)', window.rate('steps', node.steps)),
        ('command age (s)', age),
        ('command timed out', node.command_timed_out),
        ('lockstep timeouts', node.timeouts),
        ('unmatched commands', node.unmatched_count),
        ('rejected commands', node.rejected_count),
        ('stale commands', node.stale_count),
        ('failed thrusters', failed),
        ('diverged', node.diverged),
    ]
    dropped = []
    if node.sensors is not None:
        sensor_values, dropped = node.sensors.diagnostic_values()
        values += sensor_values
    return _first([
        (ERROR, node.diverged, 'simulated state diverged: simulation stopped'),
        (STALE, lockstep and not node._started, 'lockstep: waiting for the controller'),
        (WARN, node.command_timed_out, 'no command younger than cmd_timeout: zero input'),
        (WARN, bool(failed), f'thrusters {failed} failed'),
        (WARN, timeouts + rejected + unmatched > 0,
         f'last second: {timeouts} lockstep timeouts, {rejected} rejected and {unmatched} '
         f'unmatched commands'),
        (WARN, bool(dropped), 'sensors in dropout: ' + ', '.join(dropped)),
    ], values, 'simulating')


def generator_status(node, window):
    """Return the ``(level, message, values)`` of a :class:`TrajectoryGenerator`."""
    traj = node.trajectory
    rejected = dict(node.rejected)
    refused = sum(window.delta('reject ' + r, n) for r, n in rejected.items())
    refused += window.delta('odom rejected', node.odom_rejected)
    values = [
        ('plan', node.plan_source),
        ('segments', None if traj is None else max(0, len(traj.knot_times) - 1)),
        ('endless', None if traj is None else traj.endless),
        ('t_start (s)', None if traj is None else _seconds(traj.t_start)),
        ('duration (s)', None if traj is None else traj.duration),
        ('replans', node.replans),
        ('published', node.published),
        ('odometry refused', node.odom_rejected),
    ]
    values += [(f'refused {reason}', n) for reason, n in rejected.items()]
    return _first([
        (STALE, traj is None, 'no plan yet (waiting for the clock or the start odometry)'),
        (WARN, refused > 0, f'{refused} inputs refused in the last second'),
    ], values, 'plan in force')


def recorder_status(node, window):
    """Return the ``(level, message, values)`` of a :class:`BagRecorder`."""
    counts = node.counts
    total = sum(counts.values())
    closed = node._writer is None or node._writer.closed
    unknown = sorted(t.name for t in node._topics.values() if t.msgtype == '')
    values = [
        ('output', str(node.output)),
        ('messages written', total),
        ('write rate (Hz)', window.rate('written', total)),
        ('last checkpoint age (s)', node.checkpoint_age),
    ]
    values += [(f'count {name}', n) for name, n in counts.items()]
    return _first([
        (ERROR, closed, 'bag closed'),
        (WARN, bool(unknown), f'not recorded (type unknown): {", ".join(unknown)}'),
        (STALE, total == 0, 'nothing written yet'),
    ], values, 'recording')


#: Sensors whose silence the estimator's status reports (the command too).
ESTIMATOR_SENSORS = ('imu', 'dvl', 'water_track', 'depth', 'position_fix', 'command')


def estimator_status(node, window):
    """
    Return the ``(level, message, values)`` of a :class:`StateEstimator`.

    STALE: the filter has not started (no measurement yet). ERROR: no sensor is live.
    WARN: a sensor that was live has gone silent (older than its ``timeout.*``), or
    inputs were dropped or refused in the last second. OK otherwise; the message lists
    the live sensors.
    """
    est = node.estimator
    status = est.sensor_status(node.status_time())
    live = [s for s in ESTIMATOR_SENSORS if status[s]['live']]
    silent = [s for s in ESTIMATOR_SENSORS
              if status[s]['last_t'] is not None and not status[s]['live']]
    dropped = sum(window.delta('drop ' + topic, sum(counts.values()))
                  for topic, counts in node.dropped.items())
    refused = sum(window.delta('refused ' + s, status[s]['rejected'])
                  for s in ESTIMATOR_SENSORS)
    nav_mode = est.mode
    values = [('mode', node.mode), ('propagation', nav_mode),
              ('model', 'none' if est.model is None else est.params.name),
              ('filter time (s)', _seconds(est.t)),
              ('published', node.published),
              ('output rate (Hz)', window.rate('published', node.published)),
              ('restarts', est.restarts),
              ('live sensors', live)]
    for s in ESTIMATOR_SENSORS:
        st = status[s]
        values += [(f'{s} live', st['live']), (f'{s} age (s)', st['age']),
                   (f'{s} accepted', st['accepted']), (f'{s} late', st['late']),
                   (f'{s} refused', st['rejected'])]
        values += [(f'{s} refused {reason}', n) for reason, n in st['reasons'].items()]
    for topic, counts in node.dropped.items():
        values += [(f'{topic} dropped {reason}', n) for reason, n in counts.items()]
    return _first([
        (STALE, not est.initialized, 'no measurement yet'),
        (ERROR, not [s for s in live if s != 'command'], 'no sensor is live'),
        (WARN, bool(silent), f'silent: {", ".join(silent)}'),
        (WARN, dropped + refused > 0,
         f'{dropped} inputs dropped and {refused} refused in the last second'),
    ], values, 'live: ' + ', '.join(live))
