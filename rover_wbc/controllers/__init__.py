"""The control laws of the whole-body controller and their building blocks.

Families (one abstract base each):

* :class:`~rover_wbc.controllers.base.WholeBodyLaw`: joint-space tracking
  (eq. 10-11), task-space tracking (eq. 37-54), end-of-trajectory regulation
  (Section III.C) and the safe stop.
* :class:`~rover_wbc.controllers.damping.Damping`: scalar and
  double-diagonalization damping H.
* :class:`~rover_wbc.controllers.wheel_ground_compensation.WheelGroundCompensation`:
  τ_wgc models (none, rolling resistance, momentum observer).
* :class:`~rover_wbc.controllers.platform_interface.PlatformInterface`:
  platform torque and velocity modes.

:class:`~rover_wbc.controllers.kinematic_condition.KinematicParameterResolver`
solves the platform rows of every kinematic condition for (v, β, κ) and holds
the v → 0 policy; :class:`~rover_wbc.controllers.context.ControllerContext`
is the state the laws share.
"""

from rover_wbc.controllers.base import WholeBodyLaw, pose_error
from rover_wbc.controllers.context import ControllerContext
from rover_wbc.controllers.coordinate_splitting import solve_split
from rover_wbc.controllers.damping import (
    Damping,
    DoubleDiagonalizationDamping,
    ScalarDamping,
    make_damping,
)
from rover_wbc.controllers.joint_space_tracking import JointSpaceTracking
from rover_wbc.controllers.kinematic_condition import (
    KinematicParameterResolver,
    PlatformReference,
    wrap_angle,
)
from rover_wbc.controllers.platform_interface import (
    PlatformInterface,
    PlatformOutput,
    SteeringMemory,
)
from rover_wbc.controllers.platform_torque_mode import PlatformTorqueMode
from rover_wbc.controllers.platform_velocity_mode import PlatformVelocityMode
from rover_wbc.controllers.regulation import TaskSpaceRegulation
from rover_wbc.controllers.safe_stop import SafeStop
from rover_wbc.controllers.task_space_tracking import TaskSpaceTracking
from rover_wbc.controllers.wheel_ground_compensation import (
    MomentumObserver,
    NoWheelGroundCompensation,
    RollingResistance,
    WgcInput,
    WheelGroundCompensation,
    make_wheel_ground_compensation,
)

__all__ = [
    'ControllerContext',
    'Damping',
    'DoubleDiagonalizationDamping',
    'JointSpaceTracking',
    'KinematicParameterResolver',
    'MomentumObserver',
    'NoWheelGroundCompensation',
    'PlatformInterface',
    'PlatformOutput',
    'PlatformReference',
    'PlatformTorqueMode',
    'PlatformVelocityMode',
    'RollingResistance',
    'SafeStop',
    'SteeringMemory',
    'ScalarDamping',
    'TaskSpaceRegulation',
    'TaskSpaceTracking',
    'WgcInput',
    'WheelGroundCompensation',
    'WholeBodyLaw',
    'make_damping',
    'make_wheel_ground_compensation',
    'pose_error',
    'solve_split',
    'wrap_angle',
]
