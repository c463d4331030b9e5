"""The numbers the paper reports for its experiments, for side-by-side tables.

Source: Lakatos et al., "Passivity-based whole-body tracking control of a
planetary rover" (DLR; ../shared/seed/passivity-based-rover-wbc.txt),
Section IV. All of them were measured on the real LRU2 rover with wheel
odometry, not in simulation: Exp. 1 on volcanic soil (Fig. 8), Exp. 2 and 3
on the rover with its Jaco2 arm (the paper does not name the ground of Exp. 2
and 3). The values are copied from the text and kept in SI units here; the
``quoted`` string is the paper's own wording.

Exp. 3 has no numeric result in the paper (Fig. 20 and 21 are qualitative:
translational errors "in the magnitude of centimeters" that diminish when the
push ends; rotational errors that do not converge after the release).
"""

from __future__ import annotations

import dataclasses
import math

from rover_wbc.exceptions import ConfigError


@dataclasses.dataclass(frozen=True)
class PaperValue:
    """One reported figure.

    Attributes:
        experiment: 'exp1', 'exp2' or 'exp3'.
        key: Metric key matching the JSON ``metrics`` object (e.g. 'rmse_x_m').
        value: The value in SI units (m or rad).
        platform_mode: 'torque', 'velocity' or None where the paper does not split.
        quoted: The paper's own figure and unit, e.g. '1.0 cm'.
        source: Where it is stated (table, figure or section).
    """

    experiment: str
    key: str
    value: float
    platform_mode: str | None
    quoted: str
    source: str


PAPER_CONDITIONS = {
    'exp1': 'paper: real LRU2 rover, volcanic soil, wheel odometry (Sec. IV.B, Fig. 8)',
    'exp2': 'paper: real LRU2 rover with Jaco2 arm, ground not named, odometry (Sec. IV.C.1)',
    'exp3': 'paper: real LRU2 rover, manual pushes; no numeric result (Figs. 20-21)',
}
"""What the paper's numbers were measured on, per experiment."""

_DEG = math.pi / 180.0

PAPER_VALUES: tuple[PaperValue, ...] = (
    # Table 2: RMSE and maximum errors for Exp. 1 (platform torque control).
    PaperValue('exp1', 'rmse_x_m', 0.010, 'torque', '1.0 cm', 'Table 2'),
    PaperValue('exp1', 'rmse_y_m', 0.004, 'torque', '0.4 cm', 'Table 2'),
    PaperValue('exp1', 'rmse_theta_rad', 0.3 * _DEG, 'torque', '0.3 deg', 'Table 2'),
    PaperValue('exp1', 'max_x_m', 0.018, 'torque', '1.8 cm', 'Table 2'),
    PaperValue('exp1', 'max_y_m', 0.013, 'torque', '1.3 cm', 'Table 2'),
    PaperValue('exp1', 'max_theta_rad', 0.7 * _DEG, 'torque', '0.7 deg', 'Table 2'),
    # Sec. IV.C.1 and Fig. 13: end-effector RMSE of Exp. 2.
    PaperValue('exp2', 'rmse_trans_m', 0.022, 'velocity', '2.2 cm', 'Sec. IV.C.1, Fig. 13'),
    PaperValue('exp2', 'rmse_rot_rad', 4.6 * _DEG, 'velocity', '4.6 deg (Euler)',
               'Sec. IV.C.1, Fig. 13'),
    PaperValue('exp2', 'rmse_trans_m', 0.048, 'torque', '4.8 cm', 'Sec. IV.C.1, Fig. 13'),
    PaperValue('exp2', 'rmse_rot_rad', 9.9 * _DEG, 'torque', '9.9 deg (Euler)',
               'Sec. IV.C.1, Fig. 13'),
)
"""Every numeric result of Section IV."""

PAPER_TORQUE_TO_VELOCITY_RATIO = 2.2
"""Exp. 2: "the total tracking error ... approximately 2.2 times larger for platform
torque control" (Sec. IV.C.1)."""


def paper_values(experiment: str, platform_mode: str | None = None) -> dict[str, PaperValue]:
    """Return the paper's figures of one experiment as ``{key: PaperValue}``.

    Args:
        experiment: 'exp1', 'exp2' or 'exp3'.
        platform_mode: For Exp. 2, which of the two runs ('torque' or
            'velocity'); figures without a mode are always included. Exp. 1 was
            run with platform torque control only; its figures are returned for
            either mode (the caller's table says which mode the paper used).

    Raises:
        ConfigError: On an unknown experiment or platform mode.
    """
    if experiment not in PAPER_CONDITIONS:
        raise ConfigError(f'unknown experiment {experiment!r}; expected one of '
                          f'{sorted(PAPER_CONDITIONS)}')
    if platform_mode not in (None, 'torque', 'velocity'):
        raise ConfigError(f'platform_mode: expected torque or velocity, got {platform_mode!r}')
    out = {}
    for pv in PAPER_VALUES:
        if pv.experiment != experiment:
            continue
        if experiment == 'exp2' and platform_mode is not None and pv.platform_mode not in (
            None, platform_mode
        ):
            continue
        out[pv.key] = pv
    return out
