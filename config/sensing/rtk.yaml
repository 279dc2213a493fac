# A robot's own sensing in simulation: RTK-GNSS, a gyro and wheel slip instead of the paper's
# perfect pose (mower_sim/sensing.py), with the pose estimator in the loop. Add it to any
# tracking scenario: `mower-sim run circle --params config/sensing/rtk.yaml`,
# `mower-launch --scenario detour --params config/sensing/rtk.yaml`. The figures are those of
# the hardware emulator's defaults (src/mower_sim/mower_sim/nodes/hardware_emulator.py).
sim_plant:
  ros__parameters:
    slip: 0.02                  # grass: the body covers 2 % less than the wheels turn
    sensing:
      enabled: true
      seed: 7
      gnss_rate: 10.0           # Hz, an RTK receiver
      gnss_latency: 0.08        # s from measurement to arrival
      gnss_noise: 0.01          # m per axis, RTK fixed
      antenna_x: 0.2            # m forward of base_link: the true lever arm
      antenna_y: 0.0
      gyro_noise: 0.005         # rad/s per sample at 100 Hz (a MEMS gyro)
      gyro_bias: 0.01           # rad/s at the start
      gyro_bias_walk: 1.0e-4    # rad/s/sqrt(s)
pose_estimator:
  ros__parameters:
    # What a user measures and writes down for their robot (here: what the simulation does).
    antenna_x: 0.2              # m, the lever arm as measured on the robot
    antenna_y: 0.0
    gyro_noise: 0.005           # rad/s, the IMU's data sheet
    gyro_bias_walk: 1.0e-4      # rad/s/sqrt(s)
    wheel_speed_noise: 0.01     # rad/s per encoder sample
