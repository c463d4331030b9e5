"""Robot description of the rover: geometry, Jaco2 arm data and the generated URDF.

Typical use::

    from rover_wbc.description import RobotDescription
    desc = RobotDescription.default()          # or RobotDescription.from_yaml(path)
    model = pinocchio.buildModelFromXML(desc.urdf_xml, pinocchio.JointModelPlanar())
    spec = mujoco.MjSpec.from_string(desc.urdf_xml)
"""

from rover_wbc.description import jaco2
from rover_wbc.description.robot_description import DEFAULT_CONFIG, RobotDescription
from rover_wbc.description.rover_geometry import RoverGeometry
from rover_wbc.description.urdf_builder import (
    ARM_BASE_JOINT,
    ARM_BASE_LINK,
    ARM_LINKS,
    EE_JOINT,
    ROBOT_NAME,
    STEERING_LINKS,
    WHEEL_LINKS,
    build_urdf,
)

__all__ = [
    'ARM_BASE_JOINT',
    'ARM_BASE_LINK',
    'ARM_LINKS',
    'DEFAULT_CONFIG',
    'EE_JOINT',
    'ROBOT_NAME',
    'RobotDescription',
    'RoverGeometry',
    'STEERING_LINKS',
    'WHEEL_LINKS',
    'build_urdf',
    'jaco2',
]
