"""ROS 2 nodes of the simulator (the only modules of mower_sim, with the launcher, that use rclpy)."""
