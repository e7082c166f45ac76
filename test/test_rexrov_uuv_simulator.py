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
The RexROV files against uuv_simulator's equations, written here from their sources.

uuv_simulator simulates the RexROV in Gazebo: the rigid body (mass, inertia of
``rexrov_base.xacro``) is integrated by the physics engine in the FLU ``base_link`` frame,
and ``HMFossen::ApplyHydrodynamicForces`` (``uuv_gazebo_plugins/src/HydrodynamicModel.cc``)
adds, per step:

* ``velRel = [ToNED(v - v_flow); ToNED(omega)]`` with ``ToNED(x, y, z) = (x, -y, -z)``;
* ``Ca`` from ``ab = Ma velRel``: ``[[0, -S(ab_1:3)], [-S(ab_1:3), -S(ab_4:6)]]``;
* ``D = -DLin - diag(DNonLin_ii |velRel_i|)`` with the xacro's negative coefficients;
* ``tau = -D velRel - Ma acc - Ca velRel`` (``acc``: the NED-converted body
  acceleration, numerically differentiated and filtered there; given exactly here),
  applied as ``FromNED(tau)`` (the same flip) in the link frame;

and ``BuoyantObject`` applies ``rho g V`` upwards at ``center_of_buoyancy``, Gazebo the
weight at the CG. Nothing below uses :mod:`uuv_smc.core.geometry.frames` or the loader's
conversion: the matrices are typed in as published.
"""

import numpy as np
from numpy.testing import assert_allclose
import pytest

from uuv_smc.core.errors import VehicleConfigError
from uuv_smc.core.geometry.rotations import quat_from_euler
from uuv_smc.core.geometry.rotations import quat_to_rotmat
from uuv_smc.core.model.dynamics import VehicleModel
from uuv_smc.core.model.vehicle_file import load_vehicle
from uuv_smc.core.model.vehicle_file import vehicle_from_dict

# rexrov_base.xacro / rexrov.gazebo.xacro, as published (FLU base_link, CG at the origin)
MASS = 1862.87
INERTIA = np.array([[525.39, 1.44, 33.41], [1.44, 794.20, 2.6], [33.41, 2.6, 691.23]])
VOLUME = 1.83826
RHO = 1028.0
G = 9.81
COB = np.array([0.0, 0.0, 0.3])
MA = np.array([
    [779.79, -6.8773, -103.32, 8.5426, -165.54, -7.8033],
    [-6.8773, 1222, 51.29, 409.44, -5.8488, 62.726],
    [-103.32, 51.29, 3659.9, 6.1112, -386.42, 10.774],
    [8.5426, 409.44, 6.1112, 534.9, -10.027, 21.019],
    [-165.54, -5.8488, -386.42, -10.027, 842.69, -1.1162],
    [-7.8033, 62.726, 10.775, 21.019, -1.1162, 224.32]])
GAZEBO_LINEAR = np.array([-74.82, -69.48, -728.4, -268.8, -309.77, -105.0])
GAZEBO_QUADRATIC = np.array([-748.22, -992.53, -1821.01, -672.0, -774.44, -523.27])
# uuv_trajectory_control/config/models/rexrov/params.yaml (the controllers' model)
CONTROLLER_LINEAR = np.array([-70.0, -70.0, -700.0, -200.0, -300.0, -100.0])
CONTROLLER_QUADRATIC = np.array([-700.0, -900.0, -1800.0, -600.0, -700.0, -500.0])

FLIP = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])  # ToNEDConvention on both halves


def _cross_op(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def uuvs_hydrodynamic_wrench(nu_flu, acc_flu, lin=GAZEBO_LINEAR, quad=GAZEBO_QUADRATIC):
    """Return the hydrodynamic wrench of HMFossen in the FLU link frame (no current)."""
    vel = FLIP * nu_flu
    acc = FLIP * acc_flu
    ab = MA @ vel
    Sa = -_cross_op(ab[:3])
    Ca = np.block([[np.zeros((3, 3)), Sa], [Sa, -_cross_op(ab[3:])]])
    D = -np.diag(lin) - np.diag(quad * np.abs(vel))
    tau = -D @ vel - MA @ acc - Ca @ vel
    return FLIP * tau


def _rpy(roll, pitch, yaw):
    """URDF/Gazebo fixed-axis roll-pitch-yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
    Ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
    Rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def uuvs_required_wrench(nu_flu, acc_flu, R_enu_flu):
    """Thruster wrench (FLU) that gives the body acceleration ``acc_flu`` at ``nu_flu``."""
    v, w = nu_flu[:3], nu_flu[3:]
    # Gazebo's rigid body, Newton-Euler about the CG at the link origin (FLU)
    rigid = np.concatenate([MASS * (acc_flu[:3] + np.cross(w, v)),
                            INERTIA @ acc_flu[3:] + np.cross(w, INERTIA @ w)])
    up = R_enu_flu.T @ np.array([0.0, 0.0, 1.0])
    buoyancy = RHO * G * VOLUME * up
    weight = -MASS * G * up
    hydrostatic = np.concatenate([buoyancy + weight, np.cross(COB, buoyancy)])
    return rigid - uuvs_hydrodynamic_wrench(nu_flu, acc_flu) - hydrostatic


@pytest.fixture(scope='module')
def plant():
    return load_vehicle('rexrov_gazebo')


@pytest.fixture(scope='module')
def nominal():
    return load_vehicle('rexrov')


@pytest.mark.parametrize('seed', [0, 1, 2, 3])
def test_hydrodynamic_force_matches_uuv_simulator(plant, seed):
    rng = np.random.default_rng(seed)
    nu_flu = rng.normal(scale=[0.8, 0.5, 0.4, 0.3, 0.3, 0.4])
    acc_flu = rng.normal(scale=[0.3, 0.3, 0.3, 0.2, 0.2, 0.2])
    model = VehicleModel(plant)
    nu, acc = FLIP * nu_flu, FLIP * acc_flu  # FLU -> FRD (the test's own map)
    ours_frd = -(model.M_A @ acc + model.C_A(nu) @ nu + model.D(nu) @ nu)
    theirs_flu = uuvs_hydrodynamic_wrench(nu_flu, acc_flu)
    # The published added mass is symmetrised on load (10.774 vs 10.775): 1e-3 N m at
    # these accelerations; forces of this test are 10..5000 N.
    assert_allclose(FLIP * ours_frd, theirs_flu, rtol=1e-9, atol=2e-3)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_whole_model_matches_uuv_simulator(plant, seed):
    # Our M nu_dot + C nu + D nu + g = tau against Gazebo's rigid body plus HMFossen plus
    # buoyancy, at a tilted attitude.
    rng = np.random.default_rng(10 + seed)
    nu_flu = rng.normal(scale=[0.8, 0.5, 0.4, 0.3, 0.3, 0.4])
    acc_flu = rng.normal(scale=[0.3, 0.3, 0.3, 0.2, 0.2, 0.2])
    roll, pitch, yaw = rng.uniform(-0.4, 0.4, size=3)
    # the same attitude in NED/FRD: R_ned_frd = A_w R_enu_flu A_b, ZYX angles (r, -p, pi/2-y)
    q = quat_from_euler(roll, -pitch, np.pi / 2 - yaw)
    model = VehicleModel(plant)
    nu, acc = FLIP * nu_flu, FLIP * acc_flu
    tau_ours = model.M @ acc + model.forces(q, nu)
    R_enu_flu = _rpy(roll, pitch, yaw)
    # the attitude map used above, checked with explicit matrices (ENU <-> NED, FLU <-> FRD)
    A_w = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    assert_allclose(A_w @ quat_to_rotmat(q) @ np.diag([1.0, -1.0, -1.0]), R_enu_flu,
                    atol=1e-12)
    tau_theirs = uuvs_required_wrench(nu_flu, acc_flu, R_enu_flu)
    assert_allclose(FLIP * tau_ours, tau_theirs, rtol=1e-9, atol=2e-3)


def test_sway_force_roll_coupling_has_uuv_simulators_sign(plant):
    # At rest, upright, a 1000 N sway force (FLU +y, with the net buoyancy cancelled):
    # uuv_simulator's (M_RB + FLIP Ma FLIP) acc = tau in FLU.
    tau_flu = np.array([0.0, 1000.0, 0.0, 0.0, 0.0, 0.0])
    M_rb = np.block([[MASS * np.eye(3), np.zeros((3, 3))], [np.zeros((3, 3)), INERTIA]])
    acc_theirs = np.linalg.solve(M_rb + np.diag(FLIP) @ MA @ np.diag(FLIP), tau_flu)
    model = VehicleModel(plant)
    q = quat_from_euler(0.0, 0.0, 0.0)
    tau_frd = FLIP * tau_flu + model.g(q)  # cancel the restoring force at rest
    acc_ours = FLIP * model.acceleration(q, np.zeros(6), tau_frd)
    assert_allclose(acc_ours, acc_theirs, rtol=1e-6, atol=1e-9)
    assert abs(acc_theirs[3]) > 0.1  # the roll coupling is real (about 0.13 rad/s^2)
    # reading the published matrix as FLU (the earlier rexrov.yaml) flips its sign
    acc_flu_reading = np.linalg.solve(M_rb + MA, tau_flu)
    assert np.sign(acc_flu_reading[3]) == -np.sign(acc_theirs[3])


def test_nominal_is_uuv_simulators_controller_model(plant, nominal):
    # The nominal model differs from the plant only in the damping: the rounded values
    # of uuv_simulator's controller model against its Gazebo vehicle.
    assert_allclose(np.diag(nominal.linear_damping), -CONTROLLER_LINEAR, rtol=0)
    assert_allclose(nominal.quadratic_damping, -CONTROLLER_QUADRATIC, rtol=0)
    assert_allclose(np.diag(plant.linear_damping), -GAZEBO_LINEAR, rtol=0)
    assert_allclose(plant.quadratic_damping, -GAZEBO_QUADRATIC, rtol=0)
    assert np.count_nonzero(plant.linear_damping - np.diag(np.diag(plant.linear_damping))) == 0
    for name in ('mass', 'volume', 'rho', 'gravity'):
        assert getattr(plant, name) == getattr(nominal, name)
    for name in ('r_g', 'r_b', 'inertia', 'added_mass', 'allocation_matrix'):
        assert_allclose(getattr(plant, name), getattr(nominal, name), rtol=0, atol=0)
    assert_allclose(plant.buoyancy - plant.weight, RHO * G * VOLUME - MASS * G, rtol=1e-12)


def _flu_vehicle(**fields):
    d = {'name': 't', 'body_frame': 'flu', 'mass': 10.0, 'volume': 0.01, 'rho': 1000.0,
         'gravity': 9.81, 'r_g': [0.0, 0.0, 0.0], 'r_b': [0.0, 0.0, 0.02],
         'inertia': [1.0, 1.0, 1.0], 'added_mass': np.eye(6).tolist(),
         'linear_damping': [1.0] * 6, 'quadratic_damping': [1.0] * 6}
    d.update(fields)
    return vehicle_from_dict(d)


def test_a_field_states_its_own_frame():
    coupled = np.eye(6) * 5.0
    coupled[1, 3] = coupled[3, 1] = 0.5  # sway-roll coupling
    as_flu = _flu_vehicle(added_mass=coupled.tolist())
    as_frd = _flu_vehicle(added_mass={'frame': 'frd', 'value': coupled.tolist()})
    # FLU -> FRD flips y and p together: the sway-roll product keeps its sign, only
    # couplings between a flipped and an unflipped axis change it.
    assert_allclose(as_flu.added_mass, np.diag(FLIP) @ coupled @ np.diag(FLIP))
    assert_allclose(as_frd.added_mass, coupled)
    coupled[0, 4] = coupled[4, 0] = 0.3  # surge-pitch: u unflipped, q flipped
    assert _flu_vehicle(added_mass=coupled.tolist()).added_mass[0, 4] == -0.3
    assert _flu_vehicle(added_mass={'frame': 'frd', 'value': coupled.tolist()}
                        ).added_mass[0, 4] == 0.3
    # geometry in its own frame: the CB 2 cm above the CG, given in FRD
    v = _flu_vehicle(r_b={'frame': 'frd', 'value': [0.0, 0.0, -0.02]})
    assert_allclose(v.r_b, [0.0, 0.0, -0.02])
    assert_allclose(_flu_vehicle().r_b, [0.0, 0.0, -0.02])


@pytest.mark.parametrize('value, match', [
    ({'frame': 'ned', 'value': [1.0] * 6}, r'added_mass\.frame: must be one of'),
    ({'value': [1.0] * 6, 'units': 'kg'}, r'added_mass: a mapping must have the keys'),
    ({'frame': 'frd'}, r'added_mass: a mapping must have the keys'),
])
def test_a_bad_field_frame_is_refused_with_its_name(value, match):
    with pytest.raises(VehicleConfigError, match=match):
        _flu_vehicle(added_mass=value)
