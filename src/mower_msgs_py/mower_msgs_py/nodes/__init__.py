"""The rclpy side of the interface: node startup, transports, QoS profiles, diagnostics and
ROS parameters. Only nodes and the launcher import these; the rest of ``mower_msgs_py``
(topic names, QoS as plain data, message conversions) uses no rclpy."""
