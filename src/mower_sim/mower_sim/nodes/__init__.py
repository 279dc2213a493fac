"""ROS 2 nodes of the simulator (with the launcher, the modules of mower_sim using rclpy)."""
