# An external plan (nav_msgs/Path on the plan topic, or plan.file): followed from the robot
# at (0.5 m, 0.5 m, 0 rad), at rest. The graph waits for a planner to publish one; offline,
# give the plan as a file: --set trajectory_publisher.plan.file=PLAN.yaml (a YAML list of
# [x, y] poses, or a bag holding a nav_msgs/Path).
mower_sim:
  ros__parameters:
    kind: tracking
    duration: 30.0
trajectory_publisher:
  ros__parameters:
    path: path
    plan:
      file: ''
      frame_id: odom
      max_pose_spacing: 1.0    # m: a longer step between poses is a jump
      min_turn_radius: 0.2     # m: at least half the track width (0.15 m)
      max_start_distance: 0.5  # m
      line_speed: 0.1
      max_lateral_acceleration: 0.05
      max_acceleration: 0.05
sim_plant:
  ros__parameters:
    initial_x: 0.5
    initial_y: 0.5
    initial_yaw: 0.0
