"""ROS 2 nodes: thin shells over the core (the only modules of the package that use rclpy)."""
