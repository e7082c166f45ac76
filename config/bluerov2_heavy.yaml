# BlueROV2 Heavy (8 x T200, vectored), the default vehicle of uuv_smc.
#
# Plain vehicle description file read by uuv_smc.core.model.vehicle_file.load_vehicle (not a
# ros__parameters file). SI units, body frame FRD, origin at the CG, magnitudes positive
# (Fossen: X_udot = -added_mass[0], X_u = -linear_damping[0], ...).
#
# Source tags (see ../shared/reference/vehicles.md):
#   [VB]   von Benzon et al. (2022), J. Mar. Sci. Eng. 10(12):1898, Table A1.
#   [T200] Blue Robotics T200 public performance data.
name: bluerov2_heavy
body_frame: frd
description: BlueROV2 Heavy, [VB] parameter set (validated in a test tank)

rho: 1000.0            # kg/m^3 [VB]
gravity: 9.82          # m/s^2 [VB]
mass: 13.5             # kg [VB]  -> W = 132.6 N
volume: 0.0134         # m^3 [VB] -> B = 131.6 N (about 1 N heavy)
r_g: [0.0, 0.0, 0.0]   # m [VB] body origin at the CG
r_b: [0.0, 0.0, -0.01] # m [VB] CB 1 cm above the CG (statically stable in roll/pitch)
inertia: [0.26, 0.23, 0.37]                       # Ix, Iy, Iz about the CG, kg m^2 [VB]
added_mass: [6.36, 7.12, 18.68, 0.189, 0.135, 0.222]  # -X_udot .. -N_rdot [VB]
linear_damping: [13.7, 0.0, 33.0, 0.0, 0.8, 0.0]      # -X_u .. -N_r [VB]
quadratic_damping: [141.0, 217.0, 190.0, 1.19, 0.47, 1.5]  # -X_u|u| .. -N_r|r| [VB]

# Thrusters (T200). Limits [T200] at 14 V: 44.4 N forward / 34.5 N reverse.
# Voltage choice: the BlueROV2 runs a 4S Li-ion/LiPo pack, 16.8 V full, 14.8 V nominal
# and ~14 V (3.5 V/cell) through most of a dive once all eight thrusters draw current
# (the pack sags under load). The tabulated 14 V row is therefore the thrust the vehicle
# can rely on for the whole dive; 16 V would only hold for a fresh pack at light load.
# Time constant 0.03 s: vehicles.md calls a first-order lag of "a few tens of ms"
# reasonable for the T200 (small BLDC motor, propeller spin-up); 30 ms is comparable to
# one 50 Hz control period, so actuator lag is visible to the controller without
# dominating the vehicle's own time constants (0.1 s and slower).
thruster_defaults:
  min_thrust: -34.5    # N [T200] reverse at 14 V
  max_thrust: 44.4     # N [T200] forward at 14 V
  time_constant: 0.03  # s (choice, see above)

# Positions and directions [VB] (vehicles.md thruster table), body FRD. Order = order
# of thruster commands. Directions use 0.707 as published and are normalised on load.
thrusters:
  - {name: t1, position: [0.156, 0.111, 0.085], direction: [0.707, -0.707, 0.0]}
  - {name: t2, position: [0.156, -0.111, 0.085], direction: [0.707, 0.707, 0.0]}
  - {name: t3, position: [-0.156, 0.111, 0.085], direction: [-0.707, -0.707, 0.0]}
  - {name: t4, position: [-0.156, -0.111, 0.085], direction: [-0.707, 0.707, 0.0]}
  - {name: t5, position: [0.120, 0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {name: t6, position: [0.120, -0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {name: t7, position: [-0.120, 0.218, 0.0], direction: [0.0, 0.0, -1.0]}
  - {name: t8, position: [-0.120, -0.218, 0.0], direction: [0.0, 0.0, -1.0]}
