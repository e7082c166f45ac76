# RexROV (~1.9 t work-class ROV) as uuv_simulator's Gazebo model simulates it: the PLANT
# of plant_rexrov*.yaml. The controller's nominal model is rexrov.yaml.
#
# Plain vehicle description file (not a ros__parameters file). SI units, origin at the CG.
# Frames: every vector and matrix is in body FLU (body_frame: flu, as uuv_simulator's
# base_link) unless the field states its own frame as {frame: ..., value: ...}; the loader
# converts FLU values to the core's FRD with T = diag(1, -1, -1, 1, -1, -1).
#
# This file and rexrov.yaml differ only in the damping: here the values uuv_simulator's
# Gazebo vehicle is simulated with [UUVS-GZ], there the rounded values of its own
# controller model [UUVS-CTL]. That is the model mismatch uuv_simulator's users fly with.
# ([UUVS-CTL] also uses a diagonal added mass 700, 1200, 3500, 500, 800, 200; this file
# keeps the full matrix of the Gazebo model, as the controller's nominal inertia.)
# Thruster limits and lag are those of the nominal file (uuv_simulator's thruster plugin
# has the same 0.05 s lag).
#
# Source tags (see ../shared/reference/vehicles.md):
#   [BERG]     V. Berg (2012), "Development and Commissioning of a DP system for ROV SF
#              30k", MSc thesis, NTNU: the data behind uuv_simulator's RexROV.
#   [UUVS-GZ]  uuv_simulator, uuv_descriptions/models/rexrov/urdf/rexrov_base.xacro
#              (mass, inertia, volume, centre of buoyancy, fluid density, the
#              <hydrodynamic_model> of the Gazebo vehicle) and rexrov_actuators.xacro
#              (thruster layout); base_link is FLU with the CG at the origin.
#   [UUVS-HM]  uuv_simulator, uuv_gazebo_plugins/src/HydrodynamicModel.cc: HMFossen applies
#              the added mass, its Coriolis matrix and the damping to the body velocity
#              converted to NED/FRD (ToNEDConvention flips y and z), so the published
#              added-mass matrix is the FRD matrix.
#   [UUVS-CTL] uuv_simulator, uuv_control/uuv_trajectory_control/config/models/rexrov/
#              params.yaml: the vehicle model of uuv_simulator's model-based controllers.
name: rexrov_gazebo
body_frame: flu
description: RexROV (SF 30k) as simulated by uuv_simulator's Gazebo plugins [UUVS-GZ]

rho: 1028.0            # kg/m^3 [UUVS-GZ] fluid_density, [BERG] sea water
gravity: 9.81          # m/s^2 [UUVS-GZ] (Gazebo world gravity of the uuv_simulator worlds)
mass: 1862.87          # kg [BERG] p. 28, [UUVS-GZ]
volume: 1.83826        # m^3 [BERG] p. 31, [UUVS-GZ] -> B - W = +263 N (positively buoyant)
r_g: [0.0, 0.0, 0.0]   # m, FLU [UUVS-GZ] (inertial origin at base_link)
r_b: [0.0, 0.0, 0.3]   # m, FLU [UUVS-GZ] center_of_buoyancy: 0.3 m above the CG
# Inertia tensor about the CG, FLU [BERG]/[UUVS-GZ]: the URDF <inertia> entries ixx 525.39,
# iyy 794.20, izz 691.23, ixy 1.44, ixz 33.41, iyz 2.6 are matrix elements (URDF
# semantics), written here as the symmetric matrix.
inertia:
  - [525.39, 1.44, 33.41]
  - [1.44, 794.20, 2.6]
  - [33.41, 2.6, 691.23]
# Full added mass [BERG] p. 28 / [UUVS-GZ] <added_mass>, positive magnitudes, in FRD:
# [UUVS-HM] multiplies this matrix with the NED/FRD-converted acceleration and velocity.
# Published with a rounding asymmetry (10.774 vs 10.775 at (2,5)/(5,2)); the loader
# symmetrises it (tolerance 1e-3 relative).
added_mass:
  frame: frd
  value:
    - [779.79, -6.8773, -103.32, 8.5426, -165.54, -7.8033]
    - [-6.8773, 1222.0, 51.29, 409.44, -5.8488, 62.726]
    - [-103.32, 51.29, 3659.9, 6.1112, -386.42, 10.774]
    - [8.5426, 409.44, 6.1112, 534.9, -10.027, 21.019]
    - [-165.54, -5.8488, -386.42, -10.027, 842.69, -1.1162]
    - [-7.8033, 62.726, 10.775, 21.019, -1.1162, 224.32]
# Damping magnitudes, diagonal, FRD as [UUVS-HM] applies them (diagonal: the same in FLU),
# [UUVS-GZ] <linear_damping> [BERG] p. 31 and <quadratic_damping> [BERG] p. 30 (published
# as negative coefficients: HMFossen's D = -DLin - DNonLin |nu|, force -D nu).
linear_damping:
  frame: frd
  value: [74.82, 69.48, 728.4, 268.8, 309.77, 105.0]         # [UUVS-GZ]
quadratic_damping:
  frame: frd
  value: [748.22, 992.53, 1821.01, 672.0, 774.44, 523.27]    # [UUVS-GZ]

# Thrusters: 8, max 2000 N each, first-order lag 0.05 s [BERG] (vehicles.md; the lag is
# the thruster plugin's timeConstant 0.05 in [UUVS-GZ]). The reverse limit is taken equal
# to the forward one (uuv_simulator clamps the thrust symmetrically).
thruster_defaults:
  min_thrust: -2000.0  # N [BERG]
  max_thrust: 2000.0   # N [BERG]
  time_constant: 0.05  # s [BERG]/[UUVS-GZ]

# Layout [UUVS-GZ] rexrov_actuators.xacro, FLU (body_frame): origin xyz as published; the thrust axis is
# the thruster link's x axis, direction = Rz(yaw) Ry(pitch) e_x from the published rpy
# (URDF fixed-axis roll-pitch-yaw), rounded to 5 digits (normalised on load).
thrusters:
  # 0..3: upper, inclined vertical thrusters (rpy 0, -74.53/-105.47 deg, +-53.21 deg)
  - {name: thruster_0, position: [-0.890895, 0.334385, 0.528822],
     direction: [0.15974, -0.21361, 0.96377]}   # rpy (0, -74.53, -53.21) deg
  - {name: thruster_1, position: [-0.890895, -0.334385, 0.528822],
     direction: [0.15974, 0.21361, 0.96377]}    # rpy (0, -74.53, 53.21) deg
  - {name: thruster_2, position: [0.890895, 0.334385, 0.528822],
     direction: [-0.15974, -0.21361, 0.96377]}  # rpy (0, -105.47, 53.21) deg
  - {name: thruster_3, position: [0.890895, -0.334385, 0.528822],
     direction: [-0.15974, 0.21361, 0.96377]}   # rpy (0, -105.47, -53.21) deg
  # 4..7: horizontal vectored thrusters at +-45 / +-135 deg
  - {name: thruster_4, position: [-0.412125, 0.505415, 0.129],
     direction: [0.70711, 0.70711, 0.0]}        # rpy (0, 0, 45) deg
  - {name: thruster_5, position: [-0.412125, -0.505415, 0.129],
     direction: [0.70711, -0.70711, 0.0]}       # rpy (0, 0, -45) deg
  - {name: thruster_6, position: [0.412125, 0.505415, 0.129],
     direction: [-0.70711, 0.70711, 0.0]}       # rpy (0, 0, 135) deg
  - {name: thruster_7, position: [0.412125, -0.505415, 0.129],
     direction: [-0.70711, -0.70711, 0.0]}      # rpy (0, 0, -135) deg
