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

"""Tests of the vehicle parameters and the vehicle YAML files."""

import copy

import numpy as np
from numpy.testing import assert_allclose
import pytest
from uuv_smc.core.config import config_dir
from uuv_smc.core.errors import VehicleConfigError
from uuv_smc.core.model.vehicle import Thruster
from uuv_smc.core.model.vehicle_file import load_vehicle, vehicle_from_dict
import yaml

VEHICLES = ('bluerov2_heavy', 'bluerov2_heavy_wu', 'rexrov', 'rexrov_gazebo')


def _base():
    with open(config_dir() / 'bluerov2_heavy.yaml', encoding='utf-8') as f:
        return yaml.safe_load(f)


@pytest.mark.parametrize('name', VEHICLES)
def test_config_files_load(name):
    v = load_vehicle(name)
    assert v.name == name
    assert len(v.thrusters) == 8
    assert v.allocation_matrix.shape == (6, 8)
    assert np.linalg.matrix_rank(v.allocation_matrix) == 6
    assert_allclose(v.M, v.M.T, atol=0)
    assert np.all(np.linalg.eigvalsh(v.M) > 0)
    assert_allclose(v.M @ v.M_inv, np.eye(6), atol=1e-10)
    for t in v.thrusters:
        assert_allclose(np.linalg.norm(t.direction), 1.0, atol=1e-12)
        assert t.min_thrust < 0 < t.max_thrust


def test_load_by_path_equals_load_by_name():
    a = load_vehicle('bluerov2_heavy')
    b = load_vehicle(config_dir() / 'bluerov2_heavy.yaml')
    assert_allclose(a.M, b.M, atol=0)


def test_bluerov_values_and_restoring_forces():
    v = load_vehicle('bluerov2_heavy')
    # vehicles.md: W = 132.6 N, B = 131.6 N (about 1 N heavy)
    assert_allclose(v.weight, 132.6, atol=0.05)
    assert_allclose(v.buoyancy, 131.6, atol=0.05)
    assert_allclose(np.diag(v.M), [13.5 + 6.36, 13.5 + 7.12, 13.5 + 18.68,
                                   0.26 + 0.189, 0.23 + 0.135, 0.37 + 0.222], rtol=1e-12)
    # Thruster 1 (front right... as published): column [d; r x d]
    d = np.array([0.707, -0.707, 0.0]) / np.hypot(0.707, 0.707)
    r = np.array([0.156, 0.111, 0.085])
    assert_allclose(v.allocation_matrix[:, 0], np.r_[d, np.cross(r, d)], atol=1e-12)


def test_rexrov_flu_data_converted_to_frd():
    v = load_vehicle('rexrov')
    assert_allclose(v.r_b, [0, 0, -0.3], atol=0)  # CB above the CG: negative z in FRD
    assert_allclose(v.buoyancy - v.weight, 263.0, atol=1.0)
    T = np.diag([1.0, -1, -1, 1, -1, -1])
    with open(config_dir() / 'rexrov.yaml', encoding='utf-8') as f:
        raw = yaml.safe_load(f)
    # The added mass states its own frame (FRD, as uuv_simulator applies it): not converted.
    assert raw['added_mass']['frame'] == 'frd'
    M_A = np.array(raw['added_mass']['value'])
    assert_allclose(v.added_mass, 0.5 * (M_A + M_A.T), atol=1e-12)
    A = np.diag([1.0, -1, -1])
    assert_allclose(v.inertia, A @ np.array(raw['inertia']) @ A, atol=1e-12)
    # Thrust directions: the upper thrusters push up in FLU, i.e. -z in FRD.
    for t in v.thrusters[:4]:
        assert t.direction[2] < -0.9
    # A vehicle-fixed wrench computed in FLU and converted equals the FRD allocation.
    t0 = raw['thrusters'][0]
    r_flu, d_flu = np.array(t0['position']), np.array(t0['direction'])
    col_flu = np.r_[d_flu, np.cross(r_flu, d_flu)] / np.linalg.norm(d_flu)
    assert_allclose(v.allocation_matrix[:, 0], T @ col_flu, atol=1e-12)


def test_m_rb_with_offset_cg():
    # Fossen eq. 3.44: check the structure against an independent construction: the
    # kinetic energy of a point-mass-plus-inertia body moving with nu.
    v = load_vehicle('bluerov2_heavy_wu')
    m, r_g, I_g = v.mass, v.r_g, v.inertia
    rng = np.random.default_rng(3)
    for _ in range(5):
        nu = rng.normal(size=6)
        v_cg = nu[:3] + np.cross(nu[3:], r_g)
        T_expected = 0.5 * m * v_cg @ v_cg + 0.5 * nu[3:] @ I_g @ nu[3:]
        assert_allclose(0.5 * nu @ v.M_RB @ nu, T_expected, rtol=1e-12)


def test_diagonal_and_full_forms_agree():
    d = _base()
    a = vehicle_from_dict(d)
    d2 = copy.deepcopy(d)
    d2['added_mass'] = np.diag(d['added_mass']).tolist()
    d2['linear_damping'] = np.diag(d['linear_damping']).tolist()
    d2['inertia'] = np.diag(d['inertia']).tolist()
    b = vehicle_from_dict(d2)
    assert_allclose(a.M, b.M, atol=0)
    assert_allclose(a.linear_damping, b.linear_damping, atol=0)


def test_small_asymmetry_symmetrised_large_rejected():
    d = _base()
    M_A = np.diag(d['added_mass'])
    M_A[0, 1], M_A[1, 0] = 1.0, 1.0 + 1e-4 * 18.68
    d['added_mass'] = M_A.tolist()
    v = vehicle_from_dict(d)
    assert_allclose(v.added_mass, v.added_mass.T, atol=0)
    M_A[1, 0] = 2.0
    d['added_mass'] = M_A.tolist()
    with pytest.raises(VehicleConfigError, match='added_mass.*symmetric'):
        vehicle_from_dict(d)


def test_direction_normalised_within_tolerance():
    t = Thruster(position=[0, 0, 0], direction=[1.0005, 0, 0], min_thrust=-1,
                 max_thrust=1)
    assert_allclose(t.direction, [1, 0, 0], atol=0)


def _set(path, value):
    def mutate(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return mutate


def _delete(key):
    def mutate(d):
        del d[key]
    return mutate


BAD = [
    ('mass', _set(['mass'], 0.0)),
    ('mass', _set(['mass'], -1.0)),
    ('mass', _set(['mass'], 'heavy')),
    ('volume', _set(['volume'], -0.01)),
    ('rho', _set(['rho'], 0.0)),
    ('gravity', _set(['gravity'], float('nan'))),
    ('r_g', _set(['r_g'], [0, 0])),
    ('r_b', _set(['r_b'], [0, 0, float('inf')])),
    ('inertia', _set(['inertia'], [0.26, -0.23, 0.37])),
    ('inertia', _set(['inertia'], [[0.26, 0.5, 0], [0, 0.23, 0], [0, 0, 0.37]])),
    ('inertia', _set(['inertia'], [1, 2])),
    ('added_mass', _set(['added_mass'], [6.36, 7.12, 18.68, 0.189, 0.135])),
    ('M = M_RB \\+ added_mass', _set(['added_mass'], [0, 0, 0, -0.5, 0, 0])),
    ('linear_damping', _set(['linear_damping'], [13.7, 0, -33.0, 0, 0.8, 0])),
    ('quadratic_damping', _set(['quadratic_damping'], [141, 217, 190, 1.19, 0.47, -1])),
    ('thrusters\\[2\\].direction', _set(['thrusters', 2, 'direction'], [0.9, 0, 0])),
    ('thrusters\\[0\\].max_thrust', _set(['thrusters', 0, 'max_thrust'], 0.0)),
    ('thrusters\\[7\\].min_thrust', _set(['thrusters', 7, 'min_thrust'], 1.0)),
    ('thrusters\\[1\\].time_constant', _set(['thrusters', 1, 'time_constant'], -0.1)),
    ('thrusters\\[3\\].position', _set(['thrusters', 3, 'position'], [1, 2])),
    ('thrusters\\[4\\].*speed', _set(['thrusters', 4, 'speed'], 3)),
    ('thrusters: allocation matrix has rank', lambda d: [
        t.update(direction=[1.0, 0.0, 0.0]) for t in d['thrusters'][4:]]),
    ('body_frame', _set(['body_frame'], 'nwu')),
    ('unknown field.*masss', _set(['masss'], 13.5)),
    ('missing field.*mass', _delete('mass')),
    ('missing field.*quadratic_damping', _delete('quadratic_damping')),
]


@pytest.mark.parametrize('field,mutate', BAD, ids=[f'{i}-{b[0]}' for i, b in enumerate(BAD)])
def test_validation_names_the_field(field, mutate):
    d = _base()
    mutate(d)
    with pytest.raises(VehicleConfigError, match=field):
        vehicle_from_dict(d, source='test.yaml')
    # the source is named too
    with pytest.raises(VehicleConfigError, match='test.yaml'):
        vehicle_from_dict(d, source='test.yaml')


def test_rank_deficient_layout_rejected():
    # All eight thrusters pushing along x: rank 2 at most.
    d = _base()
    for t in d['thrusters']:
        t['direction'] = [1.0, 0.0, 0.0]
    with pytest.raises(VehicleConfigError, match='rank'):
        vehicle_from_dict(d)


def test_replace_revalidates():
    v = load_vehicle('bluerov2_heavy')
    w = v.replace(mass=20.0)
    assert w.mass == 20.0 and v.mass == 13.5
    assert_allclose(w.M[0, 0], 20.0 + 6.36)
    with pytest.raises(VehicleConfigError, match='mass'):
        v.replace(mass=-1.0)
    with pytest.raises(VehicleConfigError, match='unknown field'):
        v.replace(weight=3.0)


def test_arrays_are_read_only():
    v = load_vehicle('bluerov2_heavy')
    with pytest.raises(ValueError):
        v.M[0, 0] = 1.0
    with pytest.raises(ValueError):
        v.r_b[2] = 1.0


def test_load_vehicle_bad_yaml(tmp_path):
    p = tmp_path / 'bad.yaml'
    p.write_text('mass: [1, 2\n')
    with pytest.raises(VehicleConfigError, match='bad.yaml'):
        load_vehicle(p)
    p.write_text('- 1\n- 2\n')
    with pytest.raises(VehicleConfigError, match='mapping'):
        load_vehicle(p)


def test_vehicle_changes_from_flat_parameters():
    from uuv_smc.core.model.vehicle_overrides import vehicle_changes
    base = load_vehicle('bluerov2_heavy')
    changes = vehicle_changes({'mass': 12, 'inertia': [0.3, 0.3, 0.4],
                               'added_mass': list(range(1, 37)), 'quadratic_damping': [1] * 6,
                               'r_g': [0.0, 0.0, 0.1]})
    assert set(changes) == {'mass', 'inertia', 'added_mass', 'quadratic_damping'}
    np.testing.assert_array_equal(changes['inertia'], np.diag([0.3, 0.3, 0.4]))
    assert changes['added_mass'].shape == (6, 6) and changes['added_mass'][0, 1] == 2.0
    assert base.replace(mass=changes['mass']).mass == 12.0
    for bad, field in (({'linear_damping': [1.0] * 7}, 'vehicle.linear_damping'),
                       ({'quadratic_damping': [1.0] * 3}, 'vehicle.quadratic_damping'),
                       ({'mass': 'heavy'}, 'vehicle.mass')):
        with pytest.raises(VehicleConfigError, match=field):
            vehicle_changes(bad)
