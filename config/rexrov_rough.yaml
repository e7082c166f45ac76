# RexROV, a rough first-guess model: the prior a RexROV owner would start from before an
# identification (rigid-body data and thrusters known, hydrodynamics guessed).
#
# Plain vehicle description file (not a ros__parameters file). SI units, body FRD, origin
# at the CG. A realistic *wrong nominal model* for the identification demo
# (./run_demo.sh --identify --vehicle rexrov), playing the role [WU] plays for the
# BlueROV2 Heavy. Source tags:
#   [BERG] / [UUVS] as in rexrov.yaml (mass, volume, inertia, thruster layout), converted
#          to FRD (y and z flipped).
#   [GUESS] hydrodynamics guessed from rexrov.yaml by typical first-guess errors: added
#          mass diagonal only and halved, linear damping x 0.3, quadratic damping x 0.5,
#          centre of buoyancy 0.15 m above the CG instead of 0.3 m.
name: rexrov_rough
body_frame: frd
description: RexROV rigid-body data with guessed hydrodynamics (identification prior)

rho: 1028.0            # kg/m^3 [BERG]
gravity: 9.81          # m/s^2
mass: 1862.87          # kg [BERG]
volume: 1.83826        # m^3 [BERG]
r_g: [0.0, 0.0, 0.0]   # m [BERG]
r_b: [0.0, 0.0, -0.15] # m [GUESS] (FRD: above the CG)
inertia:               # kg m^2 about the CG, FRD [BERG]/[UUVS]
  - [525.39, -1.44, -33.41]
  - [-1.44, 794.2, 2.6]
  - [-33.41, 2.6, 691.23]
added_mass: [390.0, 611.0, 1830.0, 267.0, 421.0, 112.0]     # [GUESS]
linear_damping: [21.0, 21.0, 210.0, 60.0, 90.0, 30.0]       # [GUESS]
quadratic_damping: [350.0, 450.0, 900.0, 300.0, 350.0, 250.0]  # [GUESS]

thruster_defaults:
  min_thrust: -2000.0  # N [BERG]
  max_thrust: 2000.0   # N [BERG]
  time_constant: 0.05  # s [BERG]/[UUVS]

# Layout [UUVS] as in rexrov.yaml, written in FRD.
thrusters:
  - {name: thruster_0, position: [-0.890895, -0.334385, -0.528822],
     direction: [0.15974, 0.21361, -0.96377]}
  - {name: thruster_1, position: [-0.890895, 0.334385, -0.528822],
     direction: [0.15974, -0.21361, -0.96377]}
  - {name: thruster_2, position: [0.890895, -0.334385, -0.528822],
     direction: [-0.15974, 0.21361, -0.96377]}
  - {name: thruster_3, position: [0.890895, 0.334385, -0.528822],
     direction: [-0.15974, -0.21361, -0.96377]}
  - {name: thruster_4, position: [-0.412125, -0.505415, -0.129],
     direction: [0.70711, -0.70711, 0.0]}
  - {name: thruster_5, position: [-0.412125, 0.505415, -0.129],
     direction: [0.70711, 0.70711, 0.0]}
  - {name: thruster_6, position: [0.412125, -0.505415, -0.129],
     direction: [-0.70711, -0.70711, 0.0]}
  - {name: thruster_7, position: [0.412125, 0.505415, -0.129],
     direction: [-0.70711, 0.70711, 0.0]}
