"""Command-line tools that drive the system over ROS: goal sender, main job."""
