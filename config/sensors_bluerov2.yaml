# plant_simulator: sensor-level simulation for a BlueROV2-class vehicle (a ros__parameters
# file, given after the plant's own file):
#   plant_simulator --ros-args --params-file config/plant_bluerov2_heavy.yaml \
#       --params-file config/sensors_bluerov2.yaml
# Publishes imu (sensor_msgs/Imu), dvl (TwistWithCovarianceStamped, body frame), depth and
# position_fix (PoseWithCovarianceStamped, world frame) next to odom (the true state).
# Each message is stamped with the time it describes: in lockstep the step's time, except
# position_fix (latency s earlier); imu is published last in each step. Covariances are
# those of the white noise drawn (biases are not in them). These values are the defaults
# of uuv_smc/core/model/sensor_config.py; "typical" marks a figure that is not from a
# datasheet. At most one sample per sensor and simulation step (odom_rate).
/**/plant_simulator:
  ros__parameters:
    sensors:
      enabled: true
      imu:                          # Xsens MTi-1 series class MEMS IMU/AHRS
        enabled: true
        rate: 100.0                 # Hz (100-400 Hz class; delivered at most at odom_rate)
        latency: 0.0                # s
        dropout_probability: 0.0
        roll_pitch_sigma: 0.0087266 # rad, 0.5 deg AHRS tilt noise (typical)
        yaw_sigma: 0.0174533        # rad, 1 deg AHRS heading noise (typical)
        gyro_noise_density: 1.2217e-4    # rad/s/sqrt(Hz): MTi-1 datasheet 0.007 deg/s/sqrt(Hz)
        gyro_bias_sigma: 4.8481e-5  # rad/s: MTi-1 datasheet in-run bias stability 10 deg/h
        gyro_bias_random_walk: 2.0e-6    # rad/s/sqrt(s) (typical)
        accel_noise_density: 1.1768e-3   # m/s^2/sqrt(Hz): MTi-1 datasheet 120 ug/sqrt(Hz)
        accel_bias_sigma: 2.942e-4  # m/s^2: MTi-1 datasheet in-run bias stability 0.03 mg
      dvl:                          # Water Linked DVL A50
        enabled: true
        rate: 8.0                   # Hz: A50 docs, 7-8 Hz in the 7.7-36 m altitude range mode
        latency: 0.0                # s
        dropout_probability: 0.0
        sigma: 0.01                 # m/s per body axis (typical)
        bias_sigma: 0.0             # m/s; A50 datasheet long-term accuracy +-0.001 m/s
        scale_sigma: 0.0            # relative scale factor error
        seabed_depth: 30.0          # m: flat seabed (scenario)
        min_altitude: 0.05          # m: A50 datasheet bottom-lock range 0.05-50 m
        max_altitude: 50.0          # m: A50 datasheet
        min_depth: 0.3              # m below the surface: no lock above (typical)
        max_yaw_rate: 1.0           # rad/s: no lock in sharper turns (typical)
        # dropouts: [40.0, 45.0]    # scheduled outages [t0, t1, ...] in plant time (s)
      water_track:                  # the DVL's water-tracking mode (velocity through the water)
        enabled: false              # true: topic water_track (Teledyne Pathfinder class: with
                                    # bottom track; an A50 runs one mode: set dvl.enabled false)
        rate: 2.0                   # Hz: Water Linked docs, "Water Tracking", 2 Hz update
        latency: 0.0                # s
        dropout_probability: 0.0
        sigma: 0.02                 # m/s per body axis (typical)
        min_altitude: 4.5           # m: layer 1.5-4.5 m below the DVL (Water Linked docs)
        max_speed: 7.5              # m/s through the water: Water Linked docs
      depth:                        # Blue Robotics Bar30 (TE MS5837-30BA)
        enabled: true
        rate: 20.0                  # Hz (typical for 10-50 Hz)
        latency: 0.0                # s
        dropout_probability: 0.0
        sigma: 0.01                 # m (typical; datasheet resolution 0.2 mbar = 2 mm)
        bias_sigma: 0.0             # m: surface-pressure calibration offset
      position_fix:                 # USBL, Water Linked Underwater GPS / Evologics class
        enabled: true
        rate: 1.0                   # Hz (typical 0.5-1 Hz)
        latency: 1.0                # s late (typical 0.5-2 s): stamped with the earlier time
        dropout_probability: 0.0
        sigma_horizontal: 0.5       # m (typical at tens of metres of range)
        sigma_vertical: 1.0         # m, used when horizontal_only is false
        horizontal_only: true       # depth 0 with variance 1e6 (unknown)
