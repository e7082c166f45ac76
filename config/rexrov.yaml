# RexROV (~1.9 t work-class ROV), the second vehicle of uuv_smc.
#
# Plain vehicle description file (not a ros__parameters file). SI units, origin at the CG.
# The numbers are written in body FLU exactly as published (body_frame: flu); the loader
# converts positions, directions, r_g, r_b, inertia products, added mass and damping to
# FRD with T = diag(1, -1, -1, 1, -1, -1).
#
# Source tags (see ../shared/reference/vehicles.md):
#   [BERG] V. Berg (2012), "Development and Commissioning of a DP system for ROV SF 30k",
#          MSc thesis, NTNU; RexROV model of the uuv_simulator project.
#   [UUVS] uuv_simulator, uuv_descriptions/urdf/rexrov_actuators.xacro (thruster layout)
#          and rexrov_base.xacro (mass, inertia; base_link is FLU with the CG at the
#          origin).
name: rexrov
body_frame: flu
description: RexROV (SF 30k) as modelled in uuv_simulator, [BERG]

rho: 1028.0            # kg/m^3 [BERG] sea water
gravity: 9.81          # m/s^2 (uuv_simulator / Gazebo value)
mass: 1862.87          # kg [BERG] (Berg 2012 p. 28)
volume: 1.83826        # m^3 [BERG] -> B - W = +263 N (positively buoyant)
r_g: [0.0, 0.0, 0.0]   # m [BERG]
r_b: [0.0, 0.0, 0.3]   # m [BERG], FLU: 0.3 m above the CG
# Inertia tensor about the CG, FLU [BERG]/[UUVS]: the URDF <inertia> entries ixx 525.39,
# iyy 794.20, izz 691.23, ixy 1.44, ixz 33.41, iyz 2.6 are matrix elements (URDF
# semantics), written here as the symmetric matrix.
inertia:
  - [525.39, 1.44, 33.41]
  - [1.44, 794.20, 2.6]
  - [33.41, 2.6, 691.23]
# Full added mass [BERG], FLU, positive magnitudes. Published with a rounding asymmetry
# (10.774 vs 10.775 at (2,5)/(5,2)); the loader symmetrises it (tolerance 1e-3 relative).
added_mass:
  - [779.79, -6.8773, -103.32, 8.5426, -165.54, -7.8033]
  - [-6.8773, 1222.0, 51.29, 409.44, -5.8488, 62.726]
  - [-103.32, 51.29, 3659.9, 6.1112, -386.42, 10.774]
  - [8.5426, 409.44, 6.1112, 534.9, -10.027, 21.019]
  - [-165.54, -5.8488, -386.42, -10.027, 842.69, -1.1162]
  - [-7.8033, 62.726, 10.775, 21.019, -1.1162, 224.32]
linear_damping: [70.0, 70.0, 700.0, 200.0, 300.0, 100.0]      # rounded [BERG]
quadratic_damping: [700.0, 900.0, 1800.0, 600.0, 700.0, 500.0]  # rounded [BERG]

# Thrusters: 8, max 2000 N each, first-order lag 0.05 s [BERG] (vehicles.md; the lag is
# dyn_time_constant = 0.05 in [UUVS]). The reverse limit is taken equal to the forward
# one (uuv_simulator clamps the thrust symmetrically).
thruster_defaults:
  min_thrust: -2000.0  # N [BERG]
  max_thrust: 2000.0   # N [BERG]
  time_constant: 0.05  # s [BERG]/[UUVS]

# Layout [UUVS] rexrov_actuators.xacro, FLU: origin xyz as published; the thrust axis is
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
