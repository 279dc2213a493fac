# A robot's own sensing in simulation: RTK-GNSS, a gyro and wheel slip instead of the paper's
# perfect pose (mower_sim/plant/sensing.py), with the pose estimator in the loop. Add it to any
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
    # What a user measures and writes down for their robot; here, what the simulation does,
    # so the filter is consistent: over 50 seeded circles its normalised estimation error
    # squared lies within its 95 % chi-square bounds (tests/sim/test_estimation.py).
    antenna_x: 0.2              # m, the lever arm as measured on the robot
    antenna_y: 0.0
    gyro_noise: 0.005           # rad/s, the IMU's data sheet
    gyro_bias_walk: 1.0e-4      # rad/s/sqrt(s)
    # The simulated encoders measure the wheel speeds exactly (the slip is their error, and
    # a state of the filter); a floor of 2e-4 rad/s keeps the filter from trusting them
    # absolutely. 0.01 (the default, for a robot's encoders) made the filter twice too
    # cautious (a mean NEES of 1.6 instead of 3).
    wheel_speed_noise: 2.0e-4   # rad/s per encoder sample
    # The yaw rate changes with the wheels' accelerations (at most about 20 rad/s^2 per
    # wheel, the start turn): 0.06 rad/s^2/sqrt(Hz) holds those, and the mean NEES over 50
    # circles is 2.97 (3 is consistent), inside its bounds at 99.4 % of the ticks. 0.02 was
    # overconfident in the start turn (NEES 20), 0.05 at 90 % (the start and the end).
    yaw_acceleration_noise: 0.06
    slip_walk: 3.0e-4           # 1/sqrt(s): the simulated slip is constant; 1e-4 grew sure
