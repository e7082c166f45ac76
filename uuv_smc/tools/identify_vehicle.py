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
``identify_vehicle``: a vehicle model and uncertainty bounds from recorded runs.

Reads rosbag2 recordings (MCAP or sqlite3; no ROS install needed) holding the vehicle's
odometry (``nav_msgs/Odometry``) and what it was commanded (``cmd_wrench``, a
``geometry_msgs/WrenchStamped``, or ``thruster_cmd``, one thrust per thruster of the
prior's layout), identifies the model with :func:`uuv_smc.core.identification.identify`
and writes

* ``--out FILE``: a vehicle file in the schema of ``config/*.yaml`` (source tag and 95 %
  interval per value in the comments), loadable as ``vehicle_config``;
* ``<out>_bounds.yaml`` beside it (or ``--bounds FILE``): an ``smc_controller``
  parameters file with the relative uncertainty bounds of ``smc.rho_mode: bounds``;
* a table on stdout, ``--json`` (``-`` for stdout), ``--plot DIR`` (held-out velocity).

Every output path is checked before the bags are read, and the files are written only
once everything is computed (the vehicle file last), so a bad ``--plot`` or ``--bounds``
leaves no half-written result; ``--out`` may not be the prior.

Exit status: 0 on success, 1 when the bags cannot be identified (one line on stderr,
no traceback), 2 for invalid arguments (also a ``--window`` too short for the noise of
the bags, a ``--current-block`` below its minimum, an impossible ``--fix``), 130 on
Ctrl-C.
"""

import argparse
import datetime
import json
import math
import os
from pathlib import Path
import sys

import numpy as np

from uuv_smc.core.errors import UuvSmcError
from uuv_smc.core.geometry import frames
from uuv_smc.core.identification.checks import MAX_SATURATED, MIN_CURRENT_BLOCK
from uuv_smc.core.identification.checks import WARN_SATURATED
from uuv_smc.core.identification.fit import identify
from uuv_smc.core.identification.result import DOFS
from uuv_smc.core.identification.result import FIXABLE_NAMES
from uuv_smc.core.identification.result import IdentificationError
from uuv_smc.core.identification.result import PARAMETER_NAMES
from uuv_smc.core.identification.result import Z95

PROG = 'identify_vehicle'
EPILOG = """\
examples:
  identify_vehicle excitation_run/ --prior my_rov_prior.yaml --out my_rov.yaml
  identify_vehicle run1/ run2/ --prior my_rov_prior.yaml --fix mass=13.5 \\
      --out my_rov.yaml --json report.json --plot plots/

Fixable names: %s and the identified values %s.
""" % (', '.join(FIXABLE_NAMES), ', '.join(PARAMETER_NAMES))


def _parser():
    p = argparse.ArgumentParser(
        prog=PROG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Identify a vehicle model (a vehicle file for vehicle_config and the '
                    "controller's uncertainty bounds) from rosbag2 recordings of an "
                    'excitation run.', epilog=EPILOG)
    p.add_argument('bags', nargs='+', metavar='BAG', help='rosbag2 directories')
    p.add_argument('--out', required=True, metavar='FILE',
                   help='vehicle file to write (YAML, config/ schema)')
    p.add_argument('--prior', required=True, metavar='FILE',
                   help='prior vehicle file (a name in config/ or a path): rigid-body data, '
                        'thruster layout, and the values the bags cannot identify')
    p.add_argument('--bounds', metavar='FILE',
                   help='smc_controller bounds file to write (default: <out>_bounds.yaml)')
    p.add_argument('--fix', action='append', default=[], metavar='NAME=VALUE',
                   help='a known value (repeatable), e.g. mass=13.5 after weighing')
    p.add_argument('--odom-topic', default='odom', metavar='NAME',
                   help="odometry topic: full name, suffix or basename (default 'odom'; "
                        "'ground_truth' for the simulator's noise-free state)")
    p.add_argument('--wrench-topic', default='cmd_wrench', metavar='NAME',
                   help='commanded wrench topic, matched as --odom-topic (default '
                        "'cmd_wrench')")
    p.add_argument('--thrust-topic', default='thruster_cmd', metavar='NAME',
                   help='thruster command topic, used when there is no wrench topic '
                        "(default 'thruster_cmd')")
    p.add_argument('--namespace', default='',
                   help='only use topics under this prefix when a bag holds several vehicles')
    p.add_argument('--frame-convention', choices=frames.CONVENTIONS,
                   help='frame convention of the bags (default: inferred from the odometry '
                        'frame ids)')
    p.add_argument('--no-actuator-model', action='store_true',
                   help='take the command as the applied wrench (default: pass it through '
                        "the prior's thruster saturation and first-order lag)")
    p.add_argument('--calm-water', action='store_true',
                   help='assume no current (default: estimate a constant horizontal current)')
    p.add_argument('--current-block', type=float, default=60.0, metavar='S',
                   help='the current is estimated as constant over blocks of about S seconds '
                        f'(default 60, at least {MIN_CURRENT_BLOCK:g})')
    p.add_argument('--window', type=float, default=1.0, metavar='S',
                   help='Savitzky-Golay smoothing window (s) (default 1.0); refused when too '
                        'short for the velocity noise of the bags')
    p.add_argument('--name', help='vehicle name in the file (default: the --out stem)')
    p.add_argument('--json', metavar='PATH', help="write the report as JSON; '-' for stdout")
    p.add_argument('--plot', metavar='DIR',
                   help='write a PNG of predicted vs measured velocity on the held-out data')
    p.add_argument('--no-progress', action='store_true', help='no progress bar on stderr')
    return p


def _error(msg):
    print(f'{PROG}: error: {msg}', file=sys.stderr)


def _fixed(items):
    out = {}
    for item in items:
        name, sep, value = item.partition('=')
        if not sep:
            raise IdentificationError(f'--fix {item}: expected NAME=VALUE')
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise IdentificationError(f'--fix {item}: {value!r} is not a number') from None
    return out


def load_run(data, prior, convention=None, actuator_model=True):
    """
    Return one run's arrays for :func:`identify` from a read bag.

    Parameters
    ----------
    data : uuv_smc.bag.reader.BagData
        The bag (odometry and ``cmd_wrench`` or ``thruster_cmd``).
    prior : VehicleParams
        Prior vehicle (its thrusters model the actuators).
    convention : str, optional
        Frame convention; default inferred from the odometry frame ids.
    actuator_model : bool
        Pass the command through the thrusters' saturation and lag.

    Returns
    -------
    tuple
        ``(t, q, nu, tau, info)``: times, attitude (NED/FRD), body velocity (FRD),
        applied wrench (FRD) at the odometry stamps, and a dict describing the input.

    """
    from uuv_smc.core.evaluation.answered import answering_stamps, held_command
    from uuv_smc.core.identification.signals import applied_wrench
    from uuv_smc.tools.bag_input import frd_commands, infer_convention, ned_odometry
    odom = data.odom
    if convention is None:
        convention, how = infer_convention(odom.frame_id, odom.child_frame_id)
    else:
        how = 'given'
    frames.check_convention(convention)
    if len(odom.t) < 2:
        raise IdentificationError(f'{data.path}: only {len(odom.t)} odometry messages')
    finite = np.all(np.isfinite(odom.q), axis=1) & np.all(np.isfinite(odom.nu), axis=1) \
        & np.isfinite(odom.t)
    if not np.all(finite):
        raise IdentificationError(
            f'{data.path}: {int(np.sum(~finite))} odometry messages hold non-finite values')
    qn = np.linalg.norm(odom.q, axis=1)
    if np.any(qn < 1e-6):
        raise IdentificationError(f'{data.path}: odometry holds a zero quaternion')
    t = odom.t
    _, q, nu, _ = ned_odometry(odom, convention)
    info = {'convention': f'{convention} ({how})'}
    if getattr(odom, 'twist_source', 'message') != 'message':
        info['convention'] += f'; velocity: {odom.twist_source}'
    thrusters = prior.thrusters
    if data.wrench is not None and len(data.wrench.t):
        cmd = data.wrench.tau
        if not np.all(np.isfinite(cmd)):
            raise IdentificationError(f'{data.path}: {data.topics["cmd_wrench"]} holds '
                                      'non-finite values')
        wrench = frd_commands(data.wrench, convention)
        cmd = wrench.tau
        kind = 'wrench'
        if wrench.stamped:
            t_cmd = wrench.t
            info['input'] = f'{data.topics["cmd_wrench"]} (WrenchStamped, {len(t_cmd)} msgs)'
        else:   # geometry_msgs/Wrench: no stamp, it answers the last odometry received
            t_cmd, keep = answering_stamps(odom.t, odom.log_t, wrench.log_t)
            cmd = cmd[keep]
            info['input'] = (f'{data.topics["cmd_wrench"]} (Wrench, {len(t_cmd)} msgs, '
                             'stamped by the odometry they answer)')
    elif getattr(data, 'thruster_cmd', None) is not None and len(data.thruster_cmd.log_t):
        if not thrusters:
            raise IdentificationError(f'{data.path}: thruster commands need a prior with a '
                                      'thruster layout')
        cmd = data.thruster_cmd.values
        if cmd.ndim != 2 or cmd.shape[1] != len(thrusters):
            raise IdentificationError(
                f'{data.path}: {data.topics["thruster_cmd"]} has {cmd.shape[-1]} values per '
                f'message, the prior has {len(thrusters)} thrusters')
        if not np.all(np.isfinite(cmd)):
            raise IdentificationError(f'{data.path}: {data.topics["thruster_cmd"]} holds '
                                      'non-finite values')
        # no stamp: each command answers the last odometry received before it
        t_cmd, keep = answering_stamps(odom.t, odom.log_t, data.thruster_cmd.log_t)
        cmd = cmd[keep]
        kind = 'thrust'
        info['input'] = (f'{data.topics["thruster_cmd"]} (Float64MultiArray, '
                         f'{len(t_cmd)} msgs, stamped by the odometry they answer)')
    else:
        raise IdentificationError(f'{data.path}: no commanded wrench or thruster commands '
                                  '(cmd_wrench / thruster_cmd)')
    order = np.argsort(t_cmd, kind='stable')
    t_cmd, cmd = t_cmd[order], cmd[order]
    _check_saturation(data.path, cmd, thrusters, kind, info)
    if actuator_model and thrusters:
        tau = applied_wrench(t, t_cmd, cmd, thrusters, kind=kind)
        info['actuators'] = (f'command through the saturation and first-order lag of the '
                             f'{len(thrusters)} thrusters of the prior')
    else:
        tau = held_command(t, t_cmd, cmd,
                           prior.allocation_matrix if kind == 'thrust' else None)
        info['actuators'] = 'command taken as the applied wrench (no actuator model)'
    return t, q, nu, tau, info


def _check_saturation(path, cmd, thrusters, kind, info):
    """Refuse a command mostly beyond the prior's thrusters; note a frequent one."""
    from uuv_smc.core.identification.checks import command_saturation
    frac, ratio = command_saturation(cmd, thrusters, kind)
    text = (f'{100 * frac:.0f} % of the commands exceed the thrust limits of the prior '
            f'(up to {ratio:.3g} x)')
    if frac > MAX_SATURATED:
        raise IdentificationError(
            f'{path}: {text}: the applied wrench would be the saturated thrust, not the '
            'command; check the units of the command and the thrusters of the prior')
    if frac > WARN_SATURATED:
        info['warning'] = f'{text}: their wrench is taken as saturated by the prior'


def format_table(result, truth=None):
    """Return the report table (text) of an identification, optionally beside a truth."""
    lines = []
    head = f'{"DOF":6} {"status":14} {"inertia":>22} {"lin. damping":>20} ' \
           f'{"quad. damping":>20} {"NRMSE":>6}'
    if truth is not None:
        head += '   truth: inertia / lin / quad'
    lines.append(head)
    for i, d in enumerate(DOFS):
        st = result.dof_status[d]
        m = result.effective_inertia[d]
        ia = result.interval(f'added_mass.{d}')

        def val(name):
            v, h = result.values[name], result.interval(name)
            return f'{v:9.4g} +- {h:<8.2g}' if math.isfinite(h) else f'{v:9.4g} (prior)   '
        row = (f'{d:6} {"identified" if st["identified"] else "NOT identified":14} '
               + (f'{m:9.4g} +- {ia:<8.2g}  ' if math.isfinite(ia) else f'{m:9.4g} (prior)     ')
               + f'{val("linear_damping." + d):>20} {val("quadratic_damping." + d):>20} '
               + (f'{result.nrmse[d]:6.3f}' if math.isfinite(result.nrmse[d]) else '     -'))
        if truth is not None:
            row += (f'   {truth.M[i, i]:.4g} / {truth.linear_damping[i, i]:.4g} / '
                    f'{truth.quadratic_damping[i]:.4g}')
        lines.append(row)
        if not st['identified']:
            lines.append(f'{"":6} ({st["reason"]})')
    nw = result.values['net_weight']
    line = f'W - B: {nw:.4g} N' + (f' +- {result.interval("net_weight"):.2g}'
                                   if result.source['net_weight'] == 'identified'
                                   else f' ({result.source["net_weight"]})')
    if truth is not None:
        line += f'   (truth {truth.weight - truth.buoyancy:.4g} N)'
    lines.append(line)
    mz = result.values['restoring_moment.z']
    line = f'restoring moment W z_g - B z_b: {mz:.4g} N m' + (
        f' +- {result.interval("restoring_moment.z"):.2g}'
        if result.source['restoring_moment.z'] == 'identified'
        else f' ({result.source["restoring_moment.z"]})')
    if truth is not None:
        line += (f'   (truth {truth.weight * truth.r_g[2] - truth.buoyancy * truth.r_b[2]:.4g}'
                 ' N m)')
    lines.append(line)
    c = result.current
    if math.isfinite(result.current_stderr[0]):
        lines.append(f'current (NED, mean): {c[0]:.3f}, {c[1]:.3f} m/s +- '
                     f'{Z95 * result.current_stderr[0]:.2g}, {Z95 * result.current_stderr[1]:.2g}'
                     f' ({len(result.current_blocks)} blocks)')
        if len(result.current_runs) > 1:
            lines.append('current per run (NED): ' + '; '.join(
                f'{n:.3f}, {e:.3f} m/s' for n, e in result.current_runs))
    elif result.current_reason:
        lines.append(f'current: NOT identified ({result.current_reason})')
    else:
        lines.append('current: not estimated (calm water or fixed)')
    lines.append('NRMSE: RMS error of the velocity simulated by the model on held-out '
                 f'segments ({result.holdout["segments"]}) / its standard deviation there')
    return '\n'.join(lines)


def _read(args, prior, bars):
    from uuv_smc.bag.reader import read_bag
    from uuv_smc.progress import ProgressBar
    runs, infos = [], []
    for bag in args.bags:
        progress = ProgressBar(Path(bag).name, min_total=20000, enabled=not args.no_progress)
        bars.append(progress)
        data = read_bag(bag, namespace=args.namespace, progress=progress,
                        odom_topic=args.odom_topic, wrench_topic=args.wrench_topic,
                        thrust_topic=args.thrust_topic, require=('odom',))
        t, q, nu, tau, info = load_run(data, prior, args.frame_convention,
                                       not args.no_actuator_model)
        runs.append((t, q, nu, tau))
        info['bag'] = str(bag)
        infos.append(info)
    return runs, infos


def _fit_progress(args, bars):
    """Return the ``progress`` callback of :func:`identify`: a bar over the current's fit."""
    from uuv_smc.progress import ProgressBar
    if args.calm_water or args.no_progress:
        return None
    bar = ProgressBar('fit', period=0.5, detail=lambda done, total, el: f'{el:.0f} s')
    bars.append(bar)

    def progress(evaluations, unknowns):
        # an estimate: two passes of about 8 Jacobians of (unknowns + 1) evaluations
        total = 16.0 * (unknowns + 1)
        bar.update(min(evaluations, 0.99 * total), total)
    return progress


def _writable(option, path, directory=False):
    """Raise unless ``path`` (a file, or a directory) can be created or overwritten."""
    path = Path(path)
    if path.exists():
        if path.is_dir() != directory:
            kind = 'is a directory' if path.is_dir() else 'is not a directory'
            raise IdentificationError(f'{option} {path}: {kind}')
        if not os.access(path, os.W_OK | (os.X_OK if directory else 0)):
            raise IdentificationError(f'{option} {path}: not writable')
        return
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise IdentificationError(f'{option} {path}: {parent} is not a directory')
    if not os.access(parent, os.W_OK | os.X_OK):
        raise IdentificationError(f'{option} {path}: {parent} is not writable')


def _outputs(args, prior):
    """Check every output before any work; return ``(out, bounds)`` paths."""
    out = Path(args.out)
    bounds = Path(args.bounds) if args.bounds else out.with_name(out.stem + '_bounds.yaml')
    files = {'--out': out, '--bounds': bounds}
    if args.json and args.json != '-':
        files['--json'] = Path(args.json)
    seen = {Path(prior.source).resolve(): f'the prior ({args.prior})'} if prior.source else {}
    for option, path in files.items():
        real = path.resolve()
        if real in seen:
            raise IdentificationError(f'{option} {path}: the same file as {seen[real]}; '
                                      'refusing to overwrite it')
        seen[real] = f'{option} {path}'
        _writable(option, path)
    if args.plot:
        _writable('--plot', args.plot, directory=True)
        _writable('--plot', Path(args.plot) / 'identification_heldout.png')
    return out, bounds


def run(args, bars=None):
    """Identify and write the files; return the result and the report dict."""
    from uuv_smc.core.identification.files import bounds_yaml, uncertainty_bounds, vehicle_yaml
    from uuv_smc.core.model.vehicle_file import load_vehicle
    bars = [] if bars is None else bars
    fixed = _fixed(args.fix)
    prior = load_vehicle(args.prior)
    out, bounds = _outputs(args, prior)
    runs, infos = _read(args, prior, bars)
    result = identify([r[0] for r in runs], [r[1] for r in runs], [r[2] for r in runs],
                      [r[3] for r in runs], prior, fixed=fixed,
                      estimate_current=not args.calm_water, window=args.window,
                      current_block=args.current_block, progress=_fit_progress(args, bars))
    for bar in bars:
        if bar.shown and not bar.finished:
            bar.update(bar.total, force=True)
    bags = [Path(b).resolve().name for b in args.bags]
    date = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    notes = [f'Applied wrench: {a}.' for a in dict.fromkeys(i['actuators'] for i in infos)]
    notes += [f'Input of {Path(i["bag"]).name}: {i["input"]}.' for i in infos]
    notes += [f'Warning, {Path(i["bag"]).name}: {i["warning"]}.' for i in infos
              if 'warning' in i]
    if result.current_reason:
        notes.append(f'The current is not identified ({result.current_reason}); the fit '
                     'took it as zero.')
    elif not args.calm_water:
        runs = '; '.join(f'{n:.3f} N, {e:.3f} E' for n, e in result.current_runs)
        notes.append(f'The current was estimated as a parameter (constant over blocks of '
                     f'about {args.current_block:g} s), mean per bag (m/s): {runs}.')
    name = args.name or out.stem
    report = result.to_dict()
    report.update({'vehicle_file': str(out), 'bounds_file': str(bounds), 'bags': infos,
                   'bounds': uncertainty_bounds(result), 'prior': args.prior})
    texts = [(bounds, bounds_yaml(result, str(out.resolve()), bags, date)),
             (out, vehicle_yaml(result, prior, name, bags, date, prior_label=args.prior,
                                notes=notes))]
    if args.json and args.json != '-':
        texts.insert(0, (Path(args.json), json.dumps(report, indent=2) + '\n'))
    # everything computed: write, the plot first (it may fail), the vehicle file last
    if args.plot:
        from uuv_smc.tools.plotting import plot_identification
        Path(args.plot).mkdir(parents=True, exist_ok=True)
        report['plot'] = str(Path(args.plot) / 'identification_heldout.png')
        plot_identification(result, report['plot'])
    for path, text in texts:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding='utf-8')
    return result, report


def main(argv=None):
    """
    Run the ``identify_vehicle`` command line.

    Returns
    -------
    int
        0 on success, 1 when the bags cannot be identified, 2 for invalid arguments,
        130 on Ctrl-C.

    """
    args = _parser().parse_args(argv)
    for name in ('window', 'current_block'):
        if not getattr(args, name) > 0.0:
            _error(f'--{name.replace("_", "-")}: must be positive, got {getattr(args, name)}')
            return 2
    bars = []
    try:
        result, report = run(args, bars)
    except KeyboardInterrupt:
        if any(bar.shown and not bar.finished for bar in bars):
            sys.stderr.write('\n')
        print(f'{PROG}: interrupted', file=sys.stderr)
        return 130
    except IdentificationError as exc:
        _error(str(exc))
        return 2 if str(exc).startswith('--') else 1
    except (UuvSmcError, OSError) as exc:
        _error(str(exc))
        return 1
    except Exception as exc:  # noqa: B902 - one line, never a traceback
        _error(f'cannot identify: {type(exc).__name__}: {exc}')
        return 1
    stream = sys.stderr if args.json == '-' else sys.stdout
    print(format_table(result), file=stream)
    for info in report['bags']:
        print(f'{info["bag"]}: {info["input"]}; {info["actuators"]}; frames '
              f'{info["convention"]}', file=stream)
        if 'warning' in info:
            print(f'{PROG}: warning: {info["bag"]}: {info["warning"]}', file=sys.stderr)
    print(f'wrote {report["vehicle_file"]} and {report["bounds_file"]}', file=stream)
    if 'plot' in report:
        print(f'plot: {report["plot"]}', file=stream)
    if args.json == '-':
        print(json.dumps(report, indent=2))
    return 0


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
