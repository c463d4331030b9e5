# Verdict on a trajectory goal received by wbc_node.

# stamp: time the goal was judged; frame_id: the goal's frame.
std_msgs/Header header

# Topic the goal arrived on (e.g. "task_trajectory", "joint_trajectory", "goal_pose").
string source

# True if the goal was accepted and is now being executed.
bool accepted

# Why a goal was refused (empty when accepted), e.g. "times not increasing at point 3".
string reason
