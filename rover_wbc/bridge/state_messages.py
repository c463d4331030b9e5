"""Fill sensor_msgs/JointState and nav_msgs/Odometry from backend samples.

The functions write into preallocated message objects (duck-typed, so they
run without ROS in tests) and never allocate a new message.
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.bridge.backend_state import JointStateSample, OdometrySample
from rover_wbc.names import ALL_JOINTS


def set_stamp_ns(stamp, t_ns: int) -> None:
    """Write integer nanoseconds ``t_ns`` (>= 0) into builtin_interfaces/Time ``stamp``."""
    t_ns = int(t_ns)
    stamp.sec = t_ns // 1_000_000_000
    stamp.nanosec = t_ns % 1_000_000_000


def seconds_to_ns(t: float) -> int:
    """Round seconds to integer nanoseconds."""
    return int(round(float(t) * 1e9))


def quaternion_xyzw(R: np.ndarray) -> tuple:
    """Return the unit quaternion (x, y, z, w), w ≥ 0, of a rotation matrix R (3, 3)."""
    m00, m11, m22 = R[0, 0], R[1, 1], R[2, 2]
    trace = m00 + m11 + m22
    candidates = (trace, m00, m11, m22)
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2.0 * math.sqrt(max(1.0 + trace, 0.0))
        w, x, y, z = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (
            R[1, 0] - R[0, 1]
        ) / s
    elif k == 1:
        s = 2.0 * math.sqrt(max(1.0 + m00 - m11 - m22, 0.0))
        w, x, y, z = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (
            R[0, 2] + R[2, 0]
        ) / s
    elif k == 2:
        s = 2.0 * math.sqrt(max(1.0 + m11 - m00 - m22, 0.0))
        w, x, y, z = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (
            R[1, 2] + R[2, 1]
        ) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 + m22 - m00 - m11, 0.0))
        w, x, y, z = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (
            R[1, 2] + R[2, 1]
        ) / s, 0.25 * s
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return float(x / n), float(y / n), float(z / n), float(w / n)


def init_joint_state(msg) -> None:
    """Set the constant fields of a sensor_msgs/JointState (names ``ALL_JOINTS``)."""
    msg.name = list(ALL_JOINTS)
    msg.header.frame_id = ''


def fill_joint_state(msg, sample: JointStateSample, t_ns: int) -> None:
    """Write a joint sample into a sensor_msgs/JointState stamped ``t_ns``."""
    set_stamp_ns(msg.header.stamp, t_ns)
    msg.position = sample.position.tolist()
    msg.velocity = sample.velocity.tolist()
    msg.effort = sample.effort.tolist()


def fill_odometry(msg, sample: OdometrySample, t_ns: int) -> None:
    """Write an odometry sample into a nav_msgs/Odometry stamped ``t_ns``."""
    set_stamp_ns(msg.header.stamp, t_ns)
    msg.header.frame_id = sample.frame
    msg.child_frame_id = sample.child_frame
    T = sample.T_parent_base
    p = msg.pose.pose.position
    p.x, p.y, p.z = float(T[0, 3]), float(T[1, 3]), float(T[2, 3])
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = quaternion_xyzw(T[:3, :3])
    msg.pose.covariance = sample.pose_covariance.reshape(-1)  # float64[36]: ndarray is fastest
    tw = sample.twist_base
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z = float(tw[0]), float(tw[1]), float(tw[2])
    ang.x, ang.y, ang.z = float(tw[3]), float(tw[4]), float(tw[5])
    msg.twist.covariance = sample.twist_covariance.reshape(-1)
