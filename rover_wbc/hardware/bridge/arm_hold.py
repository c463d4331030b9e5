"""The arm's safe hold on hardware: a gravity-compensated PD hold of the pose at the stop.

While the hardware bridge is in its safe stop (command watchdog trip, a fault
on the other bus, before the first command) the arm drives are still in
cyclic synchronous torque and get, at the arm rate,

    τ = g(η) + K (η_hold − η) − D η̇,

clipped to the arm's torque limits, where η_hold is the pose latched when the
stop began, g(η) the arm's gravity torques from the whole-body model with the
platform level (the hardware has no attitude measurement; on a slope the
stiffness term takes up the difference) and K, D diagonal. This is the same
hold as the simulator's (``sim_bridge`` ``arm_hold_*``). When the arm's own
bus faults, the drives' CiA 402 quick stop (damping hold inside the drive)
takes over instead, because the bus is then silent.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rover_wbc.exceptions import ConfigError, check_vector, read_only
from rover_wbc.names import ARM_JOINTS
from rover_wbc.whole_body_model import WholeBodyModel

N_ARM = len(ARM_JOINTS)

DEFAULT_STIFFNESS = (100.0, 100.0, 100.0, 20.0, 20.0, 20.0)
"""Hold stiffness K per arm joint, Nm/rad (as the simulator's default)."""
DEFAULT_DAMPING = (10.0, 10.0, 10.0, 1.0, 1.0, 1.0)
"""Hold damping D per arm joint, Nm·s/rad (as the simulator's default)."""


class ArmHold:
    """Gravity-compensated PD hold of the six arm joints (see the module docstring).

    Args:
        model: Whole-body model whose arm gravity is compensated, or None
            for no gravity compensation (pure PD hold).
        stiffness: K, Nm/rad, shape (6,), each >= 0.
        damping: D, Nm·s/rad, shape (6,), each >= 0.
        torque_limits: |τ| limit per joint, Nm, shape (6,), each > 0.

    Raises:
        ShapeError, NonFiniteError: On malformed gains or limits.
        ConfigError: On negative gains, non-positive limits or a wrong model type.
    """

    def __init__(
        self,
        model: WholeBodyModel | None,
        stiffness=DEFAULT_STIFFNESS,
        damping=DEFAULT_DAMPING,
        torque_limits=(30.5, 30.5, 30.5, 6.8, 6.8, 6.8),
    ) -> None:
        """Check the gains; the hold pose starts unset (latched by :meth:`latch`)."""
        if model is not None and not isinstance(model, WholeBodyModel):
            raise ConfigError(f'model: expected a WholeBodyModel or None, got {type(model)}')
        k = check_vector('arm_hold.stiffness', stiffness, N_ARM)
        d = check_vector('arm_hold.damping', damping, N_ARM)
        lim = check_vector('arm_hold.torque_limits', torque_limits, N_ARM)
        if (k < 0.0).any() or (d < 0.0).any():
            raise ConfigError(f'arm hold gains must be >= 0, got K = {k}, D = {d}')
        if (lim <= 0.0).any():
            raise ConfigError(f'arm hold torque limits must be > 0 Nm, got {lim}')
        self._model = model
        self._data = model.pin_model.createData() if model is not None else None
        self._q9 = np.zeros(9)
        self.stiffness = k
        """Hold stiffness K, Nm/rad, shape (6,), read-only."""
        self.damping = d
        """Hold damping D, Nm·s/rad, shape (6,), read-only."""
        self.torque_limits = lim
        """Torque limit per joint, Nm, shape (6,), read-only."""
        self._q_hold: np.ndarray | None = None

    @property
    def gravity_compensation(self) -> bool:
        """True if the arm's gravity torques are added."""
        return self._model is not None

    @property
    def q_hold(self) -> np.ndarray | None:
        """The latched hold pose η_hold, rad, shape (6,), or None before :meth:`latch`."""
        return self._q_hold

    def latch(self, q_arm) -> None:
        """Hold the arm at ``q_arm`` (rad, shape (6,)) from now on."""
        self._q_hold = read_only(np.array(check_vector('q_arm', q_arm, N_ARM)))

    def gravity(self, q_arm) -> np.ndarray:
        """Return the arm gravity torques g(η), platform level, Nm, (6,) (0 without model)."""
        q_arm = check_vector('q_arm', q_arm, N_ARM)
        if self._model is None:
            return np.zeros(N_ARM)
        self._q9[3:] = q_arm
        q_pin = self._model.pin_configuration(self._q9)
        g = pin.computeGeneralizedGravity(self._model.pin_model, self._data, q_pin)
        return np.array(g[3:3 + N_ARM])

    def torques(self, q_arm, q_dot_arm) -> np.ndarray:
        """Return the hold torques τ for the measured state, Nm, shape (6,), clipped.

        Latches ``q_arm`` first if no hold pose was latched yet.

        Raises:
            ShapeError, NonFiniteError: On malformed measurements.
        """
        q = check_vector('q_arm', q_arm, N_ARM)
        qd = check_vector('q_dot_arm', q_dot_arm, N_ARM)
        if self._q_hold is None:
            self.latch(q)
        tau = self.gravity(q) + self.stiffness * (self._q_hold - q) - self.damping * qd
        return np.clip(tau, -self.torque_limits, self.torque_limits)
