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
The batched closed-loop engine: B cases stepped together at one control rate.

Each case has its own plant (parameters, thruster lag and limits, current, noise
stream, buoyancy), its own gains and its own initial state; the nominal model and the
controller type are the batch's. The control law is the node's
(:mod:`uuv_smc.core.control.kernel`, run on arrays of shape (B,) by
:class:`ControllerBatch`) and the plant is the scalar plant's generated derivative
(:class:`~uuv_smc.core.model.plant_batch.PlantBatch`), so a case flown in a batch gets
the results of :func:`~uuv_smc.core.simulation.closed_loop.simulate` with the same seed
(``test_batch.py`` checks every metric).

The order of operations per control period is :func:`~.closed_loop.simulate`'s: measure
(with the case's odometry noise) -> control -> plant step with the wrench held.
"""

import math

import numpy as np

from uuv_smc.core.control import kernel
from uuv_smc.core.control.ops import ARRAY
from uuv_smc.core.errors import UuvSmcError

__all__ = ['BatchError', 'ControllerBatch', 'law_key', 'simulate_batch', 'case_result',
           'RECORD']


class BatchError(UuvSmcError):
    """The cases of a batch cannot be stepped together (type, nominal, structure)."""


_FLAGS = ('integral', 'robust', 'term', 'adaptive', 'bounds', 'ff', 'cff')


def _stack(values):
    """Return one float if every case has it, else an array (B,)."""
    first = values[0]
    if all(v == first for v in values[1:]):
        return float(first)
    return np.array(values, dtype=float)


#: Optional gains (None: off) and the value per component that means off in a batch:
#: the velocity bound (inf), the braking profile's ``1 / a^2`` (0), the yaw braking
#: profile's ``1 / (2 a)`` (0) and the approach tail's extra slope (0).
_OPTIONAL = {'v_max': (6, math.inf), 'brake': (3, 0.0), 'brake_yaw': (1, 0.0),
             'tail_k': (3, 0.0)}


def _pack_batch(packs):
    """Return the kernel's gains of B cases: a component per case, or shared."""
    out = type(packs[0])()
    names = vars(packs[0])
    for name, first in names.items():
        vals = [getattr(p, name) for p in packs]
        if name in _FLAGS:
            if any(v != first for v in vals):
                raise BatchError(f'{name}: the cases of a batch must share it '
                                 f'(got {sorted(set(map(str, vals)))})')
            setattr(out, name, first)
        elif name in _OPTIONAL:
            if all(v is None for v in vals):
                setattr(out, name, None)
                continue
            n, off = _OPTIONAL[name]
            vals = [[off] * n if v is None else v for v in vals]
            setattr(out, name, [_stack([v[i] for v in vals]) for i in range(n)])
        elif isinstance(first, (list, tuple)):
            setattr(out, name, [_stack([v[i] for v in vals]) for i in range(len(first))])
        else:
            setattr(out, name, _stack(vals))
    return out


def law_key(controller):
    """
    Return what the controllers of one :class:`ControllerBatch` must share of their law.

    The type, the law's structural flags and the start-up estimate's window; the nominal
    model and the thrusters must be shared too (:class:`ControllerBatch` checks them).
    """
    pk = controller._pack
    flags = tuple(str(getattr(pk, f, None)) for f in _FLAGS)
    est = getattr(controller._state, 'est', None)
    return (controller.controller_type, flags, est.window if est is not None else 0.0)


def _law_groups(controllers):
    """Return ``[(index, ControllerBatch)]``: the cases of each law, a slice if contiguous."""
    laws = {}
    for i, c in enumerate(controllers):
        laws.setdefault(law_key(c), []).append(i)
    out = []
    for idx in laws.values():
        sel = (slice(idx[0], idx[-1] + 1) if idx == list(range(idx[0], idx[-1] + 1))
               else np.array(idx))
        out.append((sel, ControllerBatch([controllers[i] for i in idx])))
    return out


def _same(a, b):
    return np.array_equal(np.asarray(a), np.asarray(b))


class ControllerBatch:
    """
    B controllers of one type and one nominal model, stepped together.

    Parameters
    ----------
    controllers : sequence of Controller
        Built as the node builds them (:func:`~uuv_smc.core.control.builder.
        build_controller`), freshly reset; their gains may differ, their type, nominal
        model, wrench limits and thrusters may not.

    Raises
    ------
    BatchError
        The controllers cannot share a batch.

    """

    def __init__(self, controllers):
        controllers = list(controllers)
        if not controllers:
            raise BatchError('a batch needs at least one controller')
        c0 = controllers[0]
        self.controller_type = c0.controller_type
        for c in controllers[1:]:
            if c.controller_type != c0.controller_type:
                raise BatchError('the controllers of a batch must share their type '
                                 f'({c0.controller_type!r} and {c.controller_type!r})')
            if not (_same(c.nominal.M, c0.nominal.M) and _same(c.nominal.D_lin, c0.nominal.D_lin)
                    and _same(c.nominal.d_quad, c0.nominal.d_quad)
                    and c.nominal.W == c0.nominal.W and c.nominal.B == c0.nominal.B
                    and _same(c.nominal.r_g, c0.nominal.r_g)
                    and _same(c.nominal.r_b, c0.nominal.r_b)):
                raise BatchError('the controllers of a batch must share their nominal model')
            if not _same(c.wrench_limits, c0.wrench_limits) or \
                    (c.allocator is None) != (c0.allocator is None) or \
                    (c.allocator is not None and not _same(c.allocator.T_pinv,
                                                           c0.allocator.T_pinv)):
                raise BatchError('the controllers of a batch must share their wrench limits '
                                 'and thrusters')
        self.n = len(controllers)
        self._terms = c0._terms
        self._cut = c0._cut
        self._pack = _pack_batch([c._pack for c in controllers])
        zero = np.zeros(self.n)
        if self.controller_type == 'pid':
            self._state = kernel.PidState(zero)
            self._law = kernel.pid_update
        else:
            windows = {c._state.est.window if c._state.est is not None else 0.0
                       for c in controllers}
            if len(windows) > 1:
                raise BatchError('start_estimate: the cases of a batch must share it')
            self._state = kernel.SmcState(zero, windows.pop())
            self._law = kernel.smc_update

    def update(self, p, q, nu, desired, dt, full=True):
        """
        Return ``(tau (B, 6), saturated (B,), s (B, 6), e (B, 6), tau_robust (B, 6))``.

        With ``full=False`` only ``tau`` and ``saturated`` (the others None).

        ``p`` (B, 3), ``q`` (B, 4), ``nu`` (B, 6) are the measured states; ``desired`` the
        batch's :class:`~uuv_smc.core.geometry.state.DesiredState`, or a tuple of the six
        component lists (:func:`~uuv_smc.core.control.kernel.desired_lists`, each
        component a float or (B,)).
        """
        d = desired if isinstance(desired, tuple) else kernel.desired_lists(desired)
        tau, s, e, _, _, tau_r, sat = self._law(
            ARRAY, self._state, self._pack, self._terms, self._cut,
            list(np.ascontiguousarray(p.T)), list(np.ascontiguousarray(q.T)),
            list(np.ascontiguousarray(nu.T)), d, float(dt))
        n = self.n
        sat = np.broadcast_to(sat, (n,)).copy()
        if not full:
            return _columns(tau, n), sat, None, None, None
        return _columns(tau, n), sat, _columns(s, n), _columns(e, n), _columns(tau_r, n)


def _columns(comps, n):
    out = np.empty((n, len(comps)))
    for i, c in enumerate(comps):
        out[:, i] = c
    return out


#: What :func:`simulate_batch` records by default (the study's needs).
RECORD = ('p', 'q', 'nu', 'tau', 'saturated', 'p_d', 'q_d')
_SIZES = {'p': 3, 'q': 4, 'nu': 6, 'tau': 6, 's': 6, 'e': 6, 'tau_robust': 6}


def simulate_batch(plants, controllers, reference, duration, control_rate=50.0,
                   currents=None, noises=None, seeds=None, x0=None, ideal_actuators=False,
                   substeps=None, record=RECORD, allocators=None):
    """
    Fly B cases together; the batch form of :func:`~.closed_loop.simulate`.

    Parameters
    ----------
    plants : sequence of VehicleParams
        The simulated vehicles, one per case (same thruster layout and lag structure).
    controllers : sequence of Controller
        One per case, freshly reset; the controllers of one law (:func:`law_key`) fly as
        one :class:`ControllerBatch` (its rules), the laws in turn each period (cases of
        one law contiguous in the batch are a view, not a copy).
    reference : object or sequence
        ``sample(t) -> DesiredState``: one shared by the cases, or one per case (the
        cases may then fly different scenarios).
    duration, control_rate : float
        Simulated time (s) and the batch's control rate (Hz).
    currents : sequence of dict or None, optional
        Per case, as ``simulate``'s ``current`` (seeded by ``seed + 1``).
    noises : sequence of dict or None, optional
        Per case, as ``simulate``'s ``noise`` (seeded by ``seed``).
    seeds : sequence of int, optional
        Per case (default 0).
    x0 : array_like (B, 13), optional
        Initial states; default the reference at ``t = 0`` for every case.
    ideal_actuators : bool
        As ``simulate``'s, for every case.
    substeps : float or sequence of float, optional
        The plants' RK4 substep (s), per case or shared; the cases must need the same
        number of substeps per period.
    record : sequence of str
        The histories to keep: of ``p q nu tau s e tau_robust saturated p_d q_d``.
    allocators : sequence of ThrusterAllocator, optional
        The plants' allocators, if already built (``ThrusterAllocator(plant.thrusters)``).

    Returns
    -------
    dict
        ``t`` (N,), per recorded name an array (N, B, k) (``saturated`` (N, B); ``p_d``,
        ``q_d`` (N, R, k) per distinct reference, ``reference_index`` (B,) the case's);
        :func:`case_result` takes one case's out as ``simulate`` returns it.

    """
    from uuv_smc.core.geometry.rotations import quat_to_rotmat
    from uuv_smc.core.model.current import OceanCurrent
    from uuv_smc.core.model.plant import DEFAULT_SUBSTEP
    from uuv_smc.core.model.plant_batch import PlantBatch
    from uuv_smc.core.model.random_batch import OdometryNoiseBatch
    from uuv_smc.core.model.sensors import OdometryNoise

    plants = list(plants)
    size = len(plants)
    if not (duration > 0.0 and control_rate > 0.0):
        raise BatchError('duration and control_rate must be positive')
    if len(controllers) != size:
        raise BatchError(f'{len(controllers)} controllers for {size} plants')
    seeds = [0] * size if seeds is None else [int(s) for s in seeds]
    dt = 1.0 / float(control_rate)
    n = int(round(duration * control_rate))
    laws = _law_groups(list(controllers))
    refs = _References(reference, size)
    if x0 is None:
        x0 = np.empty((size, 13))
        for j, ref in enumerate(refs.unique):
            d0 = ref.sample(0.0)
            Rt = quat_to_rotmat(d0.q).T
            x0[refs.index == j] = np.concatenate((d0.p, d0.q, Rt @ d0.v, Rt @ d0.w))
    x0 = np.broadcast_to(np.asarray(x0, dtype=float), (size, 13)).copy()
    if currents is None or all(c is None for c in currents):
        cur = None
    else:
        cur = [OceanCurrent(mean=c.get('mean', (0.0, 0.0, 0.0)),
                            sigma=c.get('sigma', (0.0, 0.0, 0.0)),
                            time_constant=c.get('time_constant', 10.0), seed=s + 1)
               if c is not None else (0.0, 0.0, 0.0) for c, s in zip(currents, seeds)]
    plant = PlantBatch(plants, substep=DEFAULT_SUBSTEP if substeps is None else substeps,
                       ideal_actuators=ideal_actuators, currents=cur, x0=x0,
                       allocators=allocators)
    noises = [dict(v or {}) for v in (noises or [None] * size)]
    sensor = OdometryNoiseBatch([
        OdometryNoise(v.get('position', 0.0), v.get('attitude', 0.0),
                      v.get('linear_velocity', 0.0), v.get('angular_velocity', 0.0), seed=s)
        for v, s in zip(noises, seeds)])
    out = {'t': np.arange(n) * dt}
    keep = dict.fromkeys(record)
    full = any(k in keep for k in ('s', 'e', 'tau_robust'))
    for k in range(n):
        t = k * dt
        p, q, nu = plant.p, plant.q, plant.nu
        pm, qm, num = sensor.apply(p, q, nu)
        desired = refs.sample(t)
        if len(laws) == 1:
            tau, sat, s, e, tau_r = laws[0][1].update(pm, qm, num, desired, dt, full)
        else:
            tau, sat, s, e, tau_r = _update_laws(laws, size, pm, qm, num, desired, dt, full)
        plant.step(dt, tau)
        now = {'p': p, 'q': q, 'nu': nu, 'tau': tau, 'saturated': sat, 's': s, 'e': e,
               'tau_robust': tau_r}
        for name, hist in keep.items():
            if name == 'p_d':
                row = refs.each(0)
            elif name == 'q_d':
                row = refs.each(1)
            else:
                row = now[name]
            if hist is None:
                # the histories are written in place (no list of rows stacked at the end,
                # which held the records twice)
                row = np.asarray(row)
                hist = keep[name] = np.empty((n,) + row.shape, dtype=row.dtype)
            hist[k] = row
    for name, hist in keep.items():
        out[name] = hist
    out['reference_index'] = refs.index
    return out


def _update_laws(laws, size, pm, qm, num, desired, dt, full):
    """Return :meth:`ControllerBatch.update`'s outputs of the whole batch, law by law."""
    outs = [np.empty((size, 6)), np.empty(size, dtype=bool)]
    outs += [np.empty((size, 6)) if full else None for _ in range(3)]
    for sel, law in laws:
        d = tuple([c[sel] if isinstance(c, np.ndarray) else c for c in comps]
                  for comps in desired)
        for o, v in zip(outs, law.update(pm[sel], qm[sel], num[sel], d, dt, full)):
            if o is not None:
                o[sel] = v
    return outs


class _References:
    """The references of a batch: one shared, or one per case (sampled once per step)."""

    def __init__(self, reference, size):
        if hasattr(reference, 'sample'):
            self.unique = [reference]
            self.index = np.zeros(size, dtype=int)
        else:
            refs = list(reference)
            if len(refs) != size:
                raise BatchError(f'{len(refs)} references for {size} cases')
            ids = {}
            self.unique = []
            for r in refs:
                if id(r) not in ids:
                    ids[id(r)] = len(self.unique)
                    self.unique.append(r)
            self.index = np.array([ids[id(r)] for r in refs], dtype=int)
        self.size = size

    def sample(self, t):
        """Return the desired components at ``t`` (floats if shared, else (B,) arrays)."""
        ds = [kernel.desired_lists(r.sample(t)) for r in self.unique]
        self._last = ds
        if len(ds) == 1:
            return ds[0]
        # one table (R, 16) of the references' components, taken for the cases at once
        table = np.array([[c for comps in d for c in comps] for d in ds])
        rows = np.ascontiguousarray(table[self.index].T)
        out = []
        i = 0
        for comps in ds[0]:
            out.append(list(rows[i:i + len(comps)]))
            i += len(comps)
        return tuple(out)

    def each(self, k):
        """Return item ``k`` of the last sample of every reference as rows (R, n)."""
        return np.array([d[k] for d in self._last])


def case_result(out, b):
    """Return case ``b`` of a :func:`simulate_batch` result as ``simulate`` returns it."""
    res = {'t': out['t']}
    ref = out['reference_index'][b]
    for name, arr in out.items():
        if name in ('p_d', 'q_d'):
            res[name] = arr[:, ref]
        elif name not in ('t', 'reference_index'):
            res[name] = arr[:, b]
    return res
