# The circle (43) for 20 s from (0.6 m, 1 m, 0 rad) at rest (Section IV-C, Fig. 14).
mower_sim:
  ros__parameters:
    kind: tracking
    duration: 20.0
trajectory_publisher:
  ros__parameters:
    path: circle
    circle: {center_x: 1.0, center_y: 1.0, radius: 1.0, angular_rate: 0.1}
sim_plant:
  ros__parameters:
    initial_x: 0.6
    initial_y: 1.0
    initial_yaw: 0.0
