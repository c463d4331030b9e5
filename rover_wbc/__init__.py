"""rover_wbc: passivity-based whole-body control of a rover with an arm (ROS-free core)."""
