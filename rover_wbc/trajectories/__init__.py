"""Time-parameterised references for the whole-body controller (ROS-free).

- :class:`TaskTrajectory` / :class:`TaskReference`: end-effector pose in odom,
  C² in position and orientation, optional null-space joint targets q_y.
- :class:`JointTrajectory` / :class:`JointReference`: the 9 coordinates
  q = (x, y, θ, η1..η6).
- :func:`minimum_jerk_task`, :func:`minimum_jerk_joint`, :func:`minimum_duration`:
  point-to-point motions.
- :func:`load_trajectory_yaml`: the YAML format of docs/trajectories.md.
- :mod:`rover_wbc.trajectories.paper_trajectories`: the paper's Exp. 1-3 references.
"""

from rover_wbc.trajectories.joint_reference import JointReference
from rover_wbc.trajectories.joint_trajectory import JointTrajectory
from rover_wbc.trajectories.minimum_jerk import (
    minimum_duration,
    minimum_jerk_joint,
    minimum_jerk_task,
    quintic_time_scaling,
)
from rover_wbc.trajectories.spline import HermiteSpline
from rover_wbc.trajectories.task_reference import TaskReference
from rover_wbc.trajectories.task_trajectory import DEFAULT_NULL_SPACE_JOINTS, TaskTrajectory
from rover_wbc.trajectories.trajectory import Trajectory
from rover_wbc.trajectories.trajectory_yaml import load_trajectory_yaml

__all__ = [
    'DEFAULT_NULL_SPACE_JOINTS',
    'HermiteSpline',
    'JointReference',
    'JointTrajectory',
    'TaskReference',
    'TaskTrajectory',
    'Trajectory',
    'load_trajectory_yaml',
    'minimum_duration',
    'minimum_jerk_joint',
    'minimum_jerk_task',
    'quintic_time_scaling',
]
