# An L-shaped lawn of 60 m^2 with two keep-out zones of 1 m^2 (a tree and a flower bed), mown
# from its south-west corner at rest: a coverage plan of the lawn polygon (docs/lawns.md), with the
# disturbance of the detour (44) on both wheels. Vertices "x y" in metres in the odom frame,
# keep-out zones separated by ";".
mower_sim:
  ros__parameters:
    kind: tracking
    duration: 0.0            # until the mission is complete
trajectory_publisher:
  ros__parameters:
    path: lawn
    lawn:
      boundary: "0 0, 10 0, 10 4, 5 4, 5 8, 0 8"
      keep_outs: "2 2, 3 2, 3 3, 2 3; 6.5 1.5, 7.5 1.5, 7.5 2.5, 6.5 2.5"
      cutting_width: 0.35    # m: stripes 0.30 m apart, below 2 x turn_radius: omega turns
      overlap: 0.05
      auto_stripe_angle: true
      start_x: 0.5
      start_y: 0.5
      start_yaw: 0.0
      robot_width: 0.4       # m: the body; keep-out zones grow by 0.2 + clearance
      clearance: 0.05
      turn_radius: 0.25      # m: the inner wheel at 0.1 m from the turn's centre
      line_speed: 0.1
      turn_speed: 0.05
      max_acceleration: 0.05
      transition_length: 0.1
sim_plant:
  ros__parameters:
    initial_x: 0.5
    initial_y: 0.5
    initial_yaw: 0.0
    disturbance:
      sine_amplitude: 30.0     # (44), as in the detour
      sine_frequency: 0.05
      left_phase: 0.0
      right_phase: 1.5707963267948966
      noise_std: 0.3333333333333333
      noise_bound: 1.0
      seed: 1
