# The hardware emulator's robot (src/mower_sim/mower_sim/nodes/hardware_emulator.py, its
# defaults) as a user would describe their own: what the pose estimator must know of the
# sensors. Run `ros2 run mower_sim hardware_emulator` and
# `mower-launch --no-plant --layout wheels --params config/robots/hardware_emulator.yaml`.
pose_estimator:
  ros__parameters:
    antenna_x: 0.2              # m: the GNSS antenna 0.2 m ahead of base_link (measured)
    antenna_y: 0.0
    datum_latitude: 52.0        # deg: the odom origin the emulator's fixes are about
    datum_longitude: 13.0
    datum_altitude: 40.0        # m
    wheel_speed_noise: 0.005    # rad/s: the encoders' speed noise
    gyro_noise: 0.005           # rad/s: the gyro's white noise (the data sheet)
    gyro_bias_walk: 1.0e-4      # rad/s/sqrt(s)
    initial_bias_std: 0.02      # rad/s: the bias is 0.01 at the start, unknown to the filter
    yaw_acceleration_noise: 0.5 # rad/s^2/sqrt(Hz): encoder noise makes the wheels' rate noisy
    slip_walk: 0.002            # 1/sqrt(s): grass varies on a real lawn
