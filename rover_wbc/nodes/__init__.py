"""ROS 2 nodes of rover_wbc (rclpy): the whole-body control node and its helpers."""
