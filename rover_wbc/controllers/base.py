"""Abstract base of the whole-body control laws."""

from __future__ import annotations

import abc

import numpy as np

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.controllers.context import ControllerContext
from rover_wbc.robot_state import ControlMode, Phase, RobotState, WholeBodyCommand


def pose_error(T: np.ndarray, T_des: np.ndarray) -> np.ndarray:
    """Task error x̃ (6,): p − p_des (m) then log(R·R_desᵀ) (rad), odom axes."""
    from rover_wbc.controllers.orientation_error import rotation_vector

    out = np.empty(6)
    out[:3] = T[:3, 3] - T_des[:3, 3]
    out[3:] = rotation_vector(T[:3, :3] @ T_des[:3, :3].T)
    return out


class WholeBodyLaw(abc.ABC):
    """A control law of the whole-body controller: state and reference in, command out.

    Concrete laws share one :class:`ControllerContext`, so switching between
    them keeps β_ref, κ_ref, the steering hysteresis and the τ_wgc state.
    """

    control_mode: ControlMode

    def __init__(self, ctx: ControllerContext) -> None:
        """Attach the law to the shared context."""
        self.ctx = ctx

    @abc.abstractmethod
    def step(
        self, state: RobotState, reference, phase: Phase
    ) -> tuple[WholeBodyCommand, ControllerDiagnostics]:
        """Compute one cycle.

        The caller has already set ``ctx.dt`` (:meth:`ControllerContext.advance_time`).

        Args:
            state: Measured state.
            reference: The law's reference (TaskReference or JointReference).
            phase: Phase reported in the diagnostics.

        Returns:
            The actuator command and the diagnostics of this cycle.
        """


__all__ = ['WholeBodyLaw', 'pose_error']
