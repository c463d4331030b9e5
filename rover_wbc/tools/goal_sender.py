"""Send a trajectory file to wbc_node as a goal, the way a mission planner would.

::

    ros2 run rover_wbc goal_sender --trajectory config/trajectories/exp2_cartesian.yaml

The file is in the YAML format of docs/trajectories.md. A task file with
``relative_to: start`` is anchored at the end-effector pose the controller
reports (``controller_state.ee_pose``), so the tool first waits for the
controller to be up; a joint file with ``relative_to: start`` is anchored at
the measured configuration (``odom`` and ``joint_states``). The trajectory is
sent as its knots with their exact twists and accelerations
(rover_wbc_msgs/TaskTrajectory, or trajectory_msgs/JointTrajectory), so the
controller rebuilds the same C² curve. The tool then waits for the verdict on
``goal_status`` and exits 0 if the goal was accepted, 2 if it was refused and
1 on a timeout.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Accel, Twist
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg
from trajectory_msgs.msg import JointTrajectoryPoint
import yaml

from rover_wbc.names import ARM_JOINTS, GENERALIZED_COORDS, ODOM_FRAME
from rover_wbc.nodes.message_conversion import (
    matrix_from_pose,
    pose_from_matrix,
    yaw_from_quaternion,
)
from rover_wbc.trajectories import JointTrajectory, TaskTrajectory, load_trajectory_yaml
from rover_wbc_msgs.msg import ControllerState, GoalStatus, TaskTrajectoryPoint
from rover_wbc_msgs.msg import TaskTrajectory as TaskTrajectoryMsg

GOAL_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
"""Reliable and volatile, as wbc_node subscribes goals (a latched goal would replay)."""


def duration_msg(seconds: float) -> Duration:
    """Return a builtin_interfaces/Duration for a non-negative time in s."""
    sec = int(math.floor(seconds))
    return Duration(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


def task_trajectory_msg(traj: TaskTrajectory) -> TaskTrajectoryMsg:
    """Return the knots of a task trajectory as rover_wbc_msgs/TaskTrajectory.

    Times are relative to the trajectory's start; the header stamp is zero
    (start on receipt) and frame_id the trajectory's frame.
    """
    msg = TaskTrajectoryMsg()
    msg.header.frame_id = traj.frame_id
    msg.hold_final = bool(traj.hold_final)
    if traj.has_null_space:
        msg.null_space_joint_names = [ARM_JOINTS[j - 1] for j in traj.null_space_joints]
    t0 = float(traj.times[0])
    for ref in traj.waypoints():
        point = TaskTrajectoryPoint()
        point.time_from_start = duration_msg(ref.t - t0)
        pose_from_matrix(ref.T_odom_ee, point.pose)
        point.twist = Twist()
        (point.twist.linear.x, point.twist.linear.y, point.twist.linear.z,
         point.twist.angular.x, point.twist.angular.y, point.twist.angular.z) = (
            float(v) for v in ref.twist_odom)
        point.has_twist = True
        point.accel = Accel()
        (point.accel.linear.x, point.accel.linear.y, point.accel.linear.z,
         point.accel.angular.x, point.accel.angular.y, point.accel.angular.z) = (
            float(v) for v in ref.accel_odom)
        point.has_accel = True
        if ref.q_y is not None:
            point.null_space_positions = [float(v) for v in ref.q_y]
        msg.points.append(point)
    return msg


def joint_trajectory_msg(traj: JointTrajectory) -> JointTrajectoryMsg:
    """Return the knots of a joint trajectory as trajectory_msgs/JointTrajectory.

    The platform coordinates are named platform_x, platform_y, platform_theta.
    """
    msg = JointTrajectoryMsg()
    msg.header.frame_id = traj.frame_id
    msg.joint_names = list(GENERALIZED_COORDS)
    t0 = float(traj.times[0])
    for ref in traj.waypoints():
        point = JointTrajectoryPoint()
        point.time_from_start = duration_msg(ref.t - t0)
        point.positions = [float(v) for v in ref.q]
        point.velocities = [float(v) for v in ref.q_dot]
        point.accelerations = [float(v) for v in ref.q_ddot]
        msg.points.append(point)
    return msg


class GoalSender(Node):
    """Wait for the controller, anchor the file at the measured pose, send it."""

    def __init__(self, path: str, allowed_frames: tuple) -> None:
        super().__init__('goal_sender')
        with open(path, encoding='utf-8') as f:
            self._data = yaml.safe_load(f)
        self._path = path
        self._allowed = allowed_frames
        self._kind = self._data.get('type') if isinstance(self._data, dict) else None
        self.controller_state = None
        self.q_arm = None
        self.pose_odom = None
        self.verdict = None
        self.create_subscription(ControllerState, 'controller_state', self._on_state, 10)
        self.create_subscription(GoalStatus, 'goal_status', self._on_status, 10)
        self.create_subscription(JointState, 'joint_states', self._on_joints, 10)
        self.create_subscription(Odometry, 'odom', self._on_odom, 10)
        self.task_pub = self.create_publisher(TaskTrajectoryMsg, 'task_trajectory', GOAL_QOS)
        self.joint_pub = self.create_publisher(JointTrajectoryMsg, 'joint_trajectory', GOAL_QOS)

    def _on_state(self, msg: ControllerState) -> None:
        self.controller_state = msg

    def _on_status(self, msg: GoalStatus) -> None:
        if msg.source in ('task_trajectory', 'joint_trajectory'):
            self.verdict = msg

    def _on_joints(self, msg: JointState) -> None:
        pos = dict(zip(msg.name, msg.position))
        if all(j in pos for j in ARM_JOINTS):
            self.q_arm = np.array([pos[j] for j in ARM_JOINTS])

    def _on_odom(self, msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        theta = yaw_from_quaternion(q.x, q.y, q.z, q.w)
        self.pose_odom = np.array([p.x, p.y, theta])

    def ready(self) -> bool:
        """Return True once everything needed to anchor the file has arrived."""
        if self.controller_state is None:
            return False
        if self._kind == 'joint':
            return self.q_arm is not None and self.pose_odom is not None
        return True

    def build(self):
        """Load the file anchored at the current state; return the goal message."""
        if self._kind == 'joint':
            q = np.concatenate((self.pose_odom, self.q_arm))
            traj = load_trajectory_yaml(self._data, self._allowed, start_q=q)
            return self.joint_pub, joint_trajectory_msg(traj), traj
        T_start = matrix_from_pose(self.controller_state.ee_pose, 'controller_state.ee_pose')
        traj = load_trajectory_yaml(self._data, self._allowed, start_pose=T_start)
        return self.task_pub, task_trajectory_msg(traj), traj


def main(argv=None) -> int:
    """Run the goal sender; return the process exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--trajectory', required=True, help='trajectory YAML file')
    parser.add_argument('--frames', default=ODOM_FRAME,
                        help='comma-separated frames the file may use (default: odom)')
    parser.add_argument('--timeout', type=float, default=60.0,
                        help='seconds to wait for the controller and for the verdict')
    args, ros_args = parser.parse_known_args(argv)
    rclpy.init(args=[sys.argv[0], *ros_args])
    node = GoalSender(args.trajectory, tuple(args.frames.split(',')))
    status = 1
    try:
        deadline = time.monotonic() + args.timeout
        while not node.ready() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not node.ready():
            node.get_logger().error('no controller_state (and state) within '
                                    f'{args.timeout:.0f} s: is wbc_node running?')
            return 1
        publisher, msg, traj = node.build()
        # wbc_node's goal subscriptions are volatile: publish only once matched.
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        if publisher.get_subscription_count() == 0:
            node.get_logger().error(f'nobody subscribes {publisher.topic_name}')
            return 1
        publisher.publish(msg)
        node.get_logger().info(f'sent {args.trajectory}: {len(msg.points)} points, '
                               f'{traj.duration:.2f} s')
        deadline = time.monotonic() + args.timeout
        while node.verdict is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        if node.verdict is None:
            node.get_logger().error('no goal_status verdict received')
        elif node.verdict.accepted:
            node.get_logger().info('goal accepted')
            status = 0
        else:
            node.get_logger().error(f'goal refused: {node.verdict.reason}')
            status = 2
    except KeyboardInterrupt:
        status = 130
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
