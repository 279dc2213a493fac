# The detour path over the 6 m x 10 m lawn, from (1 m, 0 m, 0 rad) at rest, with the
# disturbance (44) on both wheels, the whole path (Section IV-C, Fig. 15). Stripes of 10 m along
# x at 0.1 m/s from (0, 1), joined by half circles of 0.5 m (so y = 1 ... 5). The turn speed
# is printed as "app. 0.01 m/s": set it with --set trajectory_publisher.detour.turn_speed=0.1.
mower_sim:
  ros__parameters:
    kind: tracking
    duration: 0.0            # until the mission is complete
trajectory_publisher:
  ros__parameters:
    path: detour
    detour:
      lawn_length: 10.0
      lawn_width: 6.0
      edge_margin: 1.0
      start_x: 0.0
      start_y: 1.0
      stripe_angle: 0.0
      turn_side: left
      turn_radius: 0.5
      line_speed: 0.1
      turn_speed: 0.01
sim_plant:
  ros__parameters:
    initial_x: 1.0
    initial_y: 0.0
    initial_yaw: 0.0
    disturbance:
      sine_amplitude: 30.0     # (44): 30 sin(0.05 t) left, 30 cos(0.05 t) right
      sine_frequency: 0.05
      left_phase: 0.0
      right_phase: 1.5707963267948966
      noise_std: 0.3333333333333333   # n(t): Gaussian, clipped to [-1, 1] (3 sigma)
      noise_bound: 1.0
      seed: 1
