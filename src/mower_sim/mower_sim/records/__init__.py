"""What a run leaves: the observed traces (``traces``) and rosbag2 bags (``bag``), below both
the graph that writes them and the reports that read them (no rclpy).
"""
