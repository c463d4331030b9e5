"""End-of-trajectory regulation of a static end-effector pose (Section III.C).

When the task reference stops (ẋ_des ≡ 0) the steering parameters are
locked, ϕ_ref ≡ ϕ̄ (ϕ̇_ref = 0): the platform becomes an artificial holonomic
"virtual joint" moving along σ_b(ϕ̄), and the robot has n − r = 7 DOF. In the
body frame S_b(ϕ̄) is then constant, so the regulation laws are those of a
holonomic 7-DOF arm:

* ``kinematic`` (first variant): keep the kinematic condition and solve
  J S(ϕ̄) v_ref = −Ω_x x̃ for v_ref ∈ R⁷ only, with the single regulation
  null-space joint (default joint 6) as the seventh row,
  η̇_6,ref = −L₆ q̃₆; joints 4 and 5 join the task
  (:func:`~rover_wbc.controllers.coordinate_splitting.solve_split`); the
  derivative uses J̇_t = J̇_ν S_b since S_b(ϕ̄) is constant. Then
  V̇ = −sᵀHs − x̃ᵀK_xΩ_x x̃ − G₆L₆q̃₆² as in eq. 54. v_ref is clipped to
  v_ref_max.
* ``impedance`` (second variant): v_ref = 0, v̇_ref = 0, i.e. the impedance
  law τ = g − τ_wgc − H v − SᵀJᵀK_x x̃ − τ_y (LaSalle: convergence to
  s = v = 0, x̃ = 0).

Both keep the stiffness G₆ on joint 6 only; the null-space energy therefore
jumps at the switch from tracking (three null-space joints) to regulation
(Fig. 17 of the paper).
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.controllers.coordinate_splitting import solve_split
from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.controllers.task_space_tracking import (
    TaskErrors,
    _TaskSpaceLaw,
    _wrap_vec,
)
from rover_wbc.robot_state import Phase, RobotState

VARIANTS = ('kinematic', 'impedance')


class TaskSpaceRegulation(_TaskSpaceLaw):
    """Regulation of the final pose with locked steering (Section III.C), both variants.

    Args:
        ctx: Shared controller context.
        variant: ``'kinematic'``, ``'impedance'``, or None to follow
            ``config.regulation.variant`` (read at every step).
    """

    def __init__(self, ctx, variant: str | None = None) -> None:
        """Attach to the context; see the class docstring."""
        super().__init__(ctx)
        if variant is not None and variant not in VARIANTS:
            raise ValueError(f'variant: expected one of {VARIANTS}, got {variant!r}')
        self.variant = variant

    def step(self, state: RobotState, reference, phase: Phase):
        """See :meth:`WholeBodyLaw.step` (reference: TaskReference; its twist is ignored)."""
        ctx = self.ctx
        model = ctx.model
        ctx.update_model(state)
        beta, kappa = ctx.resolver.beta, ctx.resolver.kappa
        err = TaskErrors(ctx, reference, static=True)  # ẋ_des ≡ 0: b = −Ω_x x̃
        j6 = ctx.reg_joint
        qy_des, _, _ = self._null_space_reference(reference, (j6,))
        iq = 2 + j6
        qy_t = _wrap_vec(np.array([model.q[iq] - qy_des[0]]))
        l6 = ctx.reg_l
        g6 = ctx.reg_g
        variant = self.variant or ctx.config.regulation.variant
        v_ref = np.zeros(7)
        v_ref_dot = np.zeros(7)
        singular = False
        v_sat = False
        if variant == 'kinematic':
            Jt = ctx.task_jacobian(model.J_nu, beta, kappa)
            Jt_dot = ctx.task_jacobian(model.J_dot_nu, beta, kappa)
            x_idx = np.array([i for i in range(7) if i != j6])
            v_ref, v_ref_dot, singular = solve_split(
                Jt, Jt_dot, x_idx, np.array([j6]), err.b, err.b_dot,
                np.array([-l6 * float(qy_t[0])]), np.array([-l6 * float(model.q_dot[iq])]),
            )
            vmax = ctx.config.limits.v_ref_max
            if abs(v_ref[0]) > vmax:
                v_ref[0] = math.copysign(vmax, v_ref[0])
                v_ref_dot[0] = 0.0
                v_sat = True
        pref = PlatformReference(
            float(v_ref[0]), beta, kappa, float(v_ref_dot[0]), 0.0, 0.0, v_sat, False, False,
            False,
        )
        return self._finish(
            state, reference, phase, err, pref, v_ref, v_ref_dot,
            (j6,), qy_t, np.array([l6]), np.array([g6]), singular, variant == 'kinematic',
        )


__all__ = ['TaskSpaceRegulation', 'VARIANTS']
