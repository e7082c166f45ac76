# BlueROV2 Heavy, [WU] parameter set: a realistic *wrong nominal model*.
#
# A controller tuned on these numbers flying the [VB] plant (bluerov2_heavy.yaml) sees
# large, realistic model mismatch (mass, buoyancy, CG, damping all differ).
# Plain vehicle description file (not a ros__parameters file). SI units, body FRD,
# origin at the body reference point, magnitudes positive.
#
# Source tags (see ../shared/reference/vehicles.md):
#   [WU]   C.-J. Wu (2018), "6-DoF Modelling and Control of a Remotely Operated
#          Vehicle", MSc thesis, Flinders University.
#   [VB]   von Benzon et al. (2022) (thruster layout, identical hardware).
#   [T200] Blue Robotics T200 public performance data.
name: bluerov2_heavy_wu
body_frame: frd
description: BlueROV2 Heavy, [WU] parameter set (robustness studies)

rho: 1000.0            # kg/m^3 [WU]
gravity: 9.81          # m/s^2 [WU] (W = 112.8 N for m = 11.5 kg)
mass: 11.5             # kg [WU]  -> W = 112.8 N
volume: 0.0117         # m^3, from B = 114.8 N [WU]: 114.8 / (1000 * 9.81) (2 N buoyant)
r_g: [0.0, 0.0, 0.02]  # m [WU] CG 2 cm below the body origin
r_b: [0.0, 0.0, 0.0]   # m [WU] CB at the body origin
inertia: [0.16, 0.16, 0.16]                          # about the CG, kg m^2 [WU]
added_mass: [5.5, 12.7, 14.57, 0.12, 0.12, 0.12]     # -X_udot .. -N_rdot [WU]
linear_damping: [4.03, 6.22, 5.18, 0.07, 0.07, 0.07]  # -X_u .. -N_r [WU]
quadratic_damping: [18.18, 21.66, 36.99, 1.55, 1.55, 1.55]  # -X_u|u| .. [WU]

# Same thrusters as bluerov2_heavy.yaml (same hardware): [VB] layout, [T200] 14 V limits,
# 0.03 s lag (see that file for the voltage and time-constant choice). Thruster order as
# in [VB]; Wu numbers the vertical thrusters differently, this file does not.
thruster_defaults:
  min_thrust: -34.5    # N [T200] reverse at 14 V
  max_thrust: 44.4     # N [T200] forward at 14 V
  time_constant: 0.03  # s (choice)

thrusters:
  - {name: t1, position: [0.156, 0.111, 0.085], direction: [0.707, -0.707, 0.0]}
  - {name: t2, position: [0.156, -0.111, 0.085], direction: [0.707, 0.707, 0.0]}
  - {name: t3, position: [-0.156, 0.111, 0.085], direction: [-0.707, -0.707, 0.0]}
  - {name: t4, position: [-0.156, -0.111, 0.085], direction: [-0.707, 0.707, 0.0]}
  - {name: t5, position: [0.120, 0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {name: t6, position: [0.120, -0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {name: t7, position: [-0.120, 0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {name: t8, position: [-0.120, -0.218, 0.0], direction: [0.0, 0.0, -1.0]}
