"""The simulated rover: MuJoCo physics plus steering, drive and arm actuator models (ROS-free).

Typical use (controller in the same process)::

    from sim_bridge import RoverPlant, PlantConfig, SOIL
    plant = RoverPlant(config=PlantConfig(terrain=SOIL, seed=3))
    state = plant.robot_state()                 # rover_wbc.robot_state.RobotState
    for _ in range(1000):
        command, _ = controller.step(state)     # a WholeBodyCommand
        plant.set_command(command)
        plant.step()                            # one control period (1 ms)
        state = plant.robot_state()

Actuator models (docs/simulation.md has the derivations and numbers):

* Steering servo, per wheel: the set point φ_c (clipped to the steering
  range) and its optional rate feed-forward φ̇_c drive a second-order
  reference model ``φ̈_m = ω_n²(φ_c − φ_m) + 2ζω_n(φ̇_c − φ̇_m)`` whose
  acceleration is clipped to an acceleration limit, whose rate is clipped to
  the steering rate limit and whose position is clipped to the range; a
  stiff inner position loop (MuJoCo actuator, torque-limited)
  ``τ = k_p(φ_m − φ) + k_d(φ̇_m − φ̇)`` makes the joint follow φ_m. So the
  steering angle lags the command (the paper's Assumption 2, φ ≡ φ_ref, is
  not built in) and scrub torques from the ground load the servo.
* Drives: torque mode applies the commanded torque (clipped to the effort
  limit); velocity mode runs a PI rate loop ``τ = k_v(ω_c − ω) + k_i∫(ω_c − ω)``
  like a drive's internal loop (rate clipped to the wheel rate limit, the
  integral clamped to the effort limit, torque clipped to the effort limit).
* Arm: joint torques clipped to the effort limits; in the safe stop a
  gravity-compensated PD hold of the pose at the stop.
* Terrain: friction and contact softness on the ground geom, rolling
  resistance and grouser ripple as drive torques/wheel forces
  (:mod:`sim_bridge.terrain`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from rover_wbc.description import RobotDescription
from rover_wbc.exceptions import ConfigError, check_scalar, check_vector, read_only
from rover_wbc.names import EE_FRAME
from rover_wbc.robot_state import PlatformMode, RobotState, WholeBodyCommand
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.wheel_odometry import WheelOdometry
from sim_bridge.plant_config import PlantConfig
from sim_bridge.plant_state import PlantState
from sim_bridge.rover_model import RoverModel, build_rover_model
from sim_bridge.terrain import Terrain

GRAVITY = 9.81
"""Gravitational acceleration used for the static wheel load N_0, m/s²."""

_STEER = slice(0, 4)
_DRIVE = slice(4, 8)
_ARM = slice(8, 14)


def _quat_to_matrix(q_wxyz: np.ndarray) -> np.ndarray:
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, q_wxyz)
    return out.reshape(3, 3)


def _yaw_of_quat(q_wxyz: np.ndarray) -> float:
    w, x, y, z = q_wxyz.tolist()
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class RoverPlant:
    """MuJoCo simulation of the rover with its actuator and sensor models.

    Commands are held until replaced; :meth:`step` advances one or more
    control periods. After construction and after :meth:`reset` the plant is
    in the safe stop (steering holding, drives zero, arm holding) until the
    first command.

    Args:
        description: The robot description (default: ``RobotDescription.default()``);
            the MuJoCo model is built from its URDF.
        config: Plant configuration (default: ``PlantConfig()``).

    Raises:
        ConfigError: On an invalid description or configuration.
    """

    def __init__(
        self, description: RobotDescription | None = None, config: PlantConfig | None = None
    ) -> None:
        """Build the model and reset to the configured start state."""
        config = PlantConfig() if config is None else config
        if not isinstance(config, PlantConfig):
            raise ConfigError(f'config: expected a PlantConfig, got {type(config).__name__}')
        self._config = config
        self._rm: RoverModel = build_rover_model(description, config)
        self._m = self._rm.model
        self._d = mujoco.MjData(self._m)
        geometry = self._rm.description.geometry
        self._geometry = geometry
        self._kinematics = SteeringKinematics(geometry)
        self._odometry = WheelOdometry(self._kinematics)

        self._steer_lo, self._steer_hi = geometry.steering_range
        self._steer_rate_limit = (
            geometry.steering_rate_limit
            if config.steering_rate_limit is None
            else config.steering_rate_limit
        )
        self._steer_acc_limit = config.steering_acceleration_limit
        self._wheel_rate_limit = geometry.wheel_rate_limit
        self._wheel_radius = geometry.wheel_radius
        self._omega_n = 2.0 * math.pi * config.steering_bandwidth
        self._zeta = config.steering_damping_ratio
        self._kp_s = config.steering_stiffness
        self._kd_s = (
            2.0
            * config.steering_inner_damping_ratio
            * np.sqrt(config.steering_stiffness * self._rm.steering_inertia)
        )
        self._kv_d = config.drive_velocity_gain
        self._ki_d = config.drive_integral_gain
        self._kp_arm = np.array(config.arm_hold_stiffness)
        self._kd_arm = np.array(config.arm_hold_damping)
        self._effort = np.array(self._rm.effort_limit)
        self._n0 = self._rm.total_mass * GRAVITY / 4.0
        self._geom_wheel = self._rm.geom_wheel.tolist()
        self._ft_force = np.zeros(3)
        self._ft_zero = np.zeros(3)
        self._dt = config.control_period
        self._substeps = config.substeps

        self._act = np.array(self._rm.actuator_ids)
        self._qadr = np.array(self._rm.qpos_adr)
        self._dadr = np.array(self._rm.dof_adr)
        self._drive_dofs = self._dadr[_DRIVE]
        self._arm_dofs = self._dadr[_ARM]
        self._drive_qadr = self._qadr[_DRIVE]
        # Steering: inner position loop as affine bias, ctrl = kp·φ_m + kd·φ̇_m.
        bias = self._m.actuator_biasprm
        bias[self._act[_STEER], 1] = -self._kp_s
        bias[self._act[_STEER], 2] = -self._kd_s

        if not np.array_equal(self._act, np.arange(14)):
            raise ConfigError(f'robot model: unexpected actuator order {self._act}')
        self._drive_limit_value = float(self._effort[_DRIVE].min())
        self._kd_s_list = self._kd_s.tolist()
        self._qfrc_dirty = True
        self._terrain = config.terrain
        self._terrain_active = self._terrain_needs_load(config.terrain)
        self._wrenches: list = []
        self.reset()

    @staticmethod
    def _terrain_needs_load(terrain: Terrain) -> bool:
        return terrain.rolling_resistance > 0.0 or terrain.has_grousers

    # --- properties -------------------------------------------------------------

    @property
    def config(self) -> PlantConfig:
        """The plant configuration."""
        return self._config

    @property
    def description(self) -> RobotDescription:
        """The robot description the model was built from."""
        return self._rm.description

    @property
    def rover_model(self) -> RoverModel:
        """The compiled MuJoCo model with its indices."""
        return self._rm

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model (for viewers and analysis; do not modify)."""
        return self._m

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo data (for viewers and analysis; do not modify)."""
        return self._d

    @property
    def kinematics(self) -> SteeringKinematics:
        """Steering kinematics of the simulated rover's geometry."""
        return self._kinematics

    @property
    def time(self) -> float:
        """Simulation time, s (0 after reset)."""
        return self._steps * self._dt

    @property
    def step_count(self) -> int:
        """Control periods since the last reset."""
        return self._steps

    @property
    def control_period(self) -> float:
        """Control period, s."""
        return self._dt

    @property
    def terrain(self) -> Terrain:
        """The current terrain."""
        return self._terrain

    @property
    def drive_mode(self) -> PlatformMode:
        """The current drive mode."""
        return self._drive_mode

    @property
    def safe_stopped(self) -> bool:
        """True from :meth:`safe_stop` (or reset) until the next command."""
        return self._safe_stopped

    @property
    def steering_rate_limit(self) -> float:
        """Steering rate limit of the servo model, rad/s."""
        return self._steer_rate_limit

    @property
    def steering_reference_rate(self) -> np.ndarray:
        """Rate of the steering servos' reference model, rad/s, shape (4,) (a copy)."""
        return read_only(np.array(self._phi_m_dot))

    @property
    def steering_bandwidth(self) -> float:
        """Stated −3 dB bandwidth of the steering servo, Hz."""
        return self._config.steering_bandwidth

    # --- reset ------------------------------------------------------------------

    def reset(
        self,
        *,
        seed: int | None = None,
        base_pose=None,
        arm_q=None,
        steering=None,
    ) -> None:
        """Put the rover at its start state and let it settle on the ground.

        The rover is placed with its wheels touching the ground, held (steering
        at its start angles, drives braked, arm holding) for
        ``config.settle_time``, then the clock is set to 0, the wheel odometry
        is set to the true planar pose, and the plant stays in the safe stop
        until the first command. External wrenches are cleared.

        Args:
            seed: Noise and grouser-phase seed (default ``config.seed``).
            base_pose: Start pose (x, y, θ) in the world frame, m and rad
                (default ``config.initial_base_pose``).
            arm_q: Start arm joint angles, rad, shape (6,) (default ``config.initial_arm_q``).
            steering: Start steering angles, rad, shape (4,) (default
                ``config.initial_steering``), inside the steering range.

        Raises:
            ShapeError, NonFiniteError: On malformed arguments.
            ConfigError: If a steering angle is outside the range.
        """
        cfg = self._config
        seed = cfg.seed if seed is None else int(seed)
        pose = check_vector(
            'base_pose', cfg.initial_base_pose if base_pose is None else base_pose, 3
        )
        arm = check_vector('arm_q', cfg.initial_arm_q if arm_q is None else arm_q, 6)
        steer = check_vector(
            'steering', cfg.initial_steering if steering is None else steering, 4
        )
        if np.any(steer < self._steer_lo) or np.any(steer > self._steer_hi):
            raise ConfigError(
                f'steering: start angles {steer} outside the range '
                f'[{self._steer_lo}, {self._steer_hi}]'
            )
        m, d = self._m, self._d
        mujoco.mj_resetData(m, d)
        g = self._geometry
        d.qpos[0:3] = (pose[0], pose[1], g.wheel_axle_height + g.wheel_radius)
        d.qpos[3:7] = (math.cos(pose[2] / 2), 0.0, 0.0, math.sin(pose[2] / 2))
        d.qpos[self._qadr[_STEER]] = steer
        d.qpos[self._qadr[_ARM]] = arm
        mujoco.mj_forward(m, d)

        self._rng = np.random.default_rng(seed)
        self._grouser_phase = self._rng.uniform(0.0, 2.0 * math.pi, 4)
        self._wrenches = []
        self._steps = 0
        # Servo and drive-loop states are lists of floats: 4-element numpy
        # arithmetic costs more in call overhead than it saves.
        self._phi_m = steer.tolist()
        self._phi_m_dot = [0.0] * 4
        self._steer_cmd = steer.tolist()
        self._steer_ff = [0.0] * 4
        self._drive_torque_cmd = [0.0] * 4
        self._drive_rate_cmd = [0.0] * 4
        self._drive_int = [0.0] * 4
        self._arm_torque_cmd = np.zeros(6)
        self._arm_hold_q = np.array(arm)
        self._arm_hold = True
        self._normal = np.zeros(4)
        self._set_drive_mode(PlatformMode.VELOCITY)
        self._set_arm_hold(True, arm)
        self._safe_stopped = True

        n_settle = int(round(cfg.settle_time / self._dt))
        for _ in range(n_settle):
            self._advance()
        mujoco.mj_forward(m, d)
        d.time = 0.0
        self._steps = 0
        self._set_drive_mode(cfg.drive_mode)
        self._drive_int = [0.0] * 4
        self._yaw = float(_yaw_of_quat(d.qpos[3:7]))
        self._yaw_prev = self._yaw
        self._measure()
        true_pose = (float(d.qpos[0]), float(d.qpos[1]), self._yaw)
        self._odometry.reset(pose_odom=true_pose, stamp=0.0)
        self._odom_estimate = self._odometry.estimate

    # --- commands ---------------------------------------------------------------

    def set_command(self, command: WholeBodyCommand) -> None:
        """Apply a whole-body command (held until replaced); leaves the safe stop.

        Steering angles and rates go to the steering servos; the drives take
        ``wheel_torques`` in torque mode or ``wheel_rates`` in velocity mode
        (``command.platform_mode``); arm torques go to the arm.

        Raises:
            ConfigError: If ``command`` is not a WholeBodyCommand.
        """
        if not isinstance(command, WholeBodyCommand):
            raise ConfigError(
                f'command: expected a WholeBodyCommand, got {type(command).__name__}'
            )
        self.set_steering(command.steering_angles, command.steering_rates)
        if command.platform_mode is PlatformMode.TORQUE:
            self.set_drive_torques(command.wheel_torques)
        else:
            self.set_drive_rates(command.wheel_rates)
        self.set_arm_torques(command.arm_torques)

    def set_steering(self, angles, rates=None) -> None:
        """Set the steering set points φ_c (rad, (4,)) and rate feed-forward (rad/s, (4,)).

        Angles outside the steering range are clipped to it.

        Raises:
            ShapeError, NonFiniteError: On malformed input.
        """
        angles = check_vector('steering angles', angles, 4)
        ff = np.zeros(4) if rates is None else check_vector('steering rates', rates, 4)
        self._steer_cmd = np.clip(angles, self._steer_lo, self._steer_hi).tolist()
        self._steer_ff = np.clip(ff, -self._steer_rate_limit, self._steer_rate_limit).tolist()
        self._safe_stopped = False

    def set_drive_torques(self, torques) -> None:
        """Switch the drives to torque mode and command torques, Nm, shape (4,).

        Raises:
            ShapeError, NonFiniteError: On malformed input.
        """
        torques = check_vector('wheel torques', torques, 4)
        self._set_drive_mode(PlatformMode.TORQUE)
        self._drive_torque_cmd = np.clip(
            torques, -self._effort[_DRIVE], self._effort[_DRIVE]
        ).tolist()
        self._safe_stopped = False

    def set_drive_rates(self, rates) -> None:
        """Switch the drives to velocity mode and command wheel rates, rad/s, shape (4,).

        Rates beyond the wheel rate limit are clipped to it.

        Raises:
            ShapeError, NonFiniteError: On malformed input.
        """
        rates = check_vector('wheel rates', rates, 4)
        self._set_drive_mode(PlatformMode.VELOCITY)
        lim = self._wheel_rate_limit
        self._drive_rate_cmd = np.clip(rates, -lim, lim).tolist()
        self._safe_stopped = False

    def set_arm_torques(self, torques) -> None:
        """Command the arm joint torques, Nm, shape (6,) (clipped to the effort limits).

        Ends the arm's safe hold.

        Raises:
            ShapeError, NonFiniteError: On malformed input.
        """
        torques = check_vector('arm torques', torques, 6)
        self._arm_torque_cmd = np.clip(torques, -self._effort[_ARM], self._effort[_ARM])
        if self._arm_hold:
            self._set_arm_hold(False)
        self._safe_stopped = False

    def safe_stop(self) -> None:
        """Engage the safe stop: steering holds, drives zero, arm holds its pose.

        Steering: the set point becomes the servo's current reference (no
        rate feed-forward), so the wheels stop turning and hold. Drives: zero
        torque in torque mode, zero rate (braking, effort-limited) in velocity
        mode. Arm: gravity-compensated PD hold of the current joint angles
        (``config.arm_hold_*``). Held until the next command.
        """
        self._steer_cmd = list(self._phi_m)
        self._steer_ff = [0.0] * 4
        self._drive_torque_cmd = [0.0] * 4
        self._drive_rate_cmd = [0.0] * 4
        if not self._arm_hold:
            self._set_arm_hold(True, self._d.qpos[self._qadr[_ARM]])
        self._safe_stopped = True

    def set_drive_mode(self, mode: PlatformMode) -> None:
        """Switch the drive mode with a zero command (torque 0 or rate 0)."""
        mode = PlatformMode(mode)
        self._set_drive_mode(mode)
        self._drive_torque_cmd = [0.0] * 4
        self._drive_rate_cmd = [0.0] * 4

    # --- disturbances and terrain ---------------------------------------------

    def apply_wrench(self, frame: str, force_world, torque_world, duration: float) -> None:
        """Apply an external wrench to a body for a duration (paper Exp. 3 pushes).

        The force (N) and torque (Nm) are given in world axes and act at the
        origin of the body frame ``frame`` (e.g. ``'base_link'`` or
        ``'j2n6s300_end_effector'``) from now for ``duration`` seconds of
        simulation time. Several wrenches add up.

        Raises:
            ConfigError: If the body does not exist or the duration is not > 0.
            ShapeError, NonFiniteError: On malformed vectors.
        """
        body = mujoco.mj_name2id(self._m, mujoco.mjtObj.mjOBJ_BODY, str(frame))
        if body < 0:
            raise ConfigError(f'wrench frame: no body {frame!r} in the rover model')
        force = np.array(check_vector('force', force_world, 3))
        torque = np.array(check_vector('torque', torque_world, 3))
        duration = check_scalar('duration', duration)
        if duration <= 0.0:
            raise ConfigError(f'wrench duration: must be > 0 s, got {duration}')
        self._wrenches.append((body, force, torque, self.time + duration))

    def clear_wrenches(self) -> None:
        """Remove every active external wrench."""
        self._wrenches = []

    @property
    def active_wrenches(self) -> int:
        """Number of external wrenches currently applied."""
        return len(self._wrenches)

    def set_terrain(self, terrain: Terrain) -> None:
        """Change the terrain (friction, contact softness, rolling resistance, grousers).

        Raises:
            ConfigError: If ``terrain`` is not a Terrain.
        """
        if not isinstance(terrain, Terrain):
            raise ConfigError(f'terrain: expected a Terrain, got {type(terrain).__name__}')
        gid = self._rm.ground_geom
        self._m.geom_friction[gid, 0] = terrain.friction
        self._m.geom_solref[gid] = (terrain.contact_timeconst, terrain.contact_dampratio)
        self._terrain = terrain
        self._terrain_active = self._terrain_needs_load(terrain)

    # --- stepping ---------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advance ``n`` control periods with the held commands.

        Raises:
            ConfigError: If ``n`` is not a positive integer.
        """
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ConfigError(f'step: n must be a positive integer, got {n!r}')
        for _ in range(int(n)):
            self._advance()
            self._steps += 1
            self._measure()

    def _set_drive_mode(self, mode: PlatformMode) -> None:
        ids = self._act[_DRIVE]
        if mode is PlatformMode.VELOCITY:
            if getattr(self, '_drive_mode', None) is not PlatformMode.VELOCITY:
                # Bumpless: start the integral at the torque applied so far.
                applied = self._d.actuator_force[ids]
                self._drive_int = np.clip(
                    applied, -self._effort[_DRIVE], self._effort[_DRIVE]
                ).tolist()
            self._m.actuator_biasprm[ids, 2] = -self._kv_d
        else:
            self._m.actuator_biasprm[ids, 2] = 0.0
        self._drive_mode = mode

    def _set_arm_hold(self, hold: bool, q_hold=None) -> None:
        ids = self._act[_ARM]
        if hold:
            self._arm_hold_q = np.array(q_hold, dtype=float)
            self._m.actuator_biasprm[ids, 1] = -self._kp_arm
            self._m.actuator_biasprm[ids, 2] = -self._kd_arm
        else:
            self._m.actuator_biasprm[ids, 1] = 0.0
            self._m.actuator_biasprm[ids, 2] = 0.0
        self._arm_hold = hold

    def _advance(self) -> None:
        """One control period: actuator models, then the physics substeps."""
        m, d, dt = self._m, self._d, self._dt
        ctrl = d.ctrl  # actuators are in ALL_JOINTS order (checked in __init__)

        # Steering reference model (rate- and range-limited second-order filter).
        w2, c2 = self._omega_n * self._omega_n, 2.0 * self._zeta * self._omega_n
        al, rl = self._steer_acc_limit, self._steer_rate_limit
        lo, hi = self._steer_lo, self._steer_hi
        kp, kd = self._kp_s, self._kd_s_list
        phi_m, phi_m_dot = self._phi_m, self._phi_m_dot
        cmd, ff = self._steer_cmd, self._steer_ff
        out = [0.0] * 4
        for i in range(4):
            a = w2 * (cmd[i] - phi_m[i]) + c2 * (ff[i] - phi_m_dot[i])
            a = al if a > al else (-al if a < -al else a)
            v = phi_m_dot[i] + a * dt
            v = rl if v > rl else (-rl if v < -rl else v)
            p = phi_m[i] + v * dt
            if p > hi:
                p, v = hi, 0.0
            elif p < lo:
                p, v = lo, 0.0
            phi_m[i] = p
            phi_m_dot[i] = v
            out[i] = kp * p + kd[i] * v
        ctrl[0:4] = out

        # Drives.
        if self._drive_mode is PlatformMode.VELOCITY:
            w_cmd = self._drive_rate_cmd
            w = d.qvel.take(self._drive_dofs).tolist()
            integral = self._drive_int
            gain = self._ki_d * dt
            lim = self._drive_limit_value
            kv = self._kv_d
            for i in range(4):
                v = integral[i] + gain * (w_cmd[i] - w[i])
                integral[i] = lim if v > lim else (-lim if v < -lim else v)
                out[i] = kv * w_cmd[i] + integral[i]
            ctrl[4:8] = out
        else:
            ctrl[4:8] = self._drive_torque_cmd

        # Arm.
        if self._arm_hold:
            hold = self._kp_arm * self._arm_hold_q
            if self._config.arm_hold_gravity_compensation:
                hold += d.qfrc_bias[self._arm_dofs]
            ctrl[8:14] = hold
        else:
            ctrl[8:14] = self._arm_torque_cmd

        external = self._terrain_active or bool(self._wrenches)
        if not external and self._qfrc_dirty:
            d.qfrc_applied[:] = 0.0
            self._qfrc_dirty = False
        for _ in range(self._substeps):
            if external:
                self._apply_external()
            mujoco.mj_step(m, d)

    def _apply_external(self) -> None:
        """Terrain torques and external wrenches into qfrc_applied (each physics step)."""
        m, d = self._m, self._d
        qfrc = d.qfrc_applied
        qfrc[:] = 0.0
        self._qfrc_dirty = True
        terrain = self._terrain
        if self._terrain_active:
            # Per wheel in plain floats (4 values; numpy calls cost more than the arithmetic).
            normal = self._normal_forces().tolist()
            tau = [0.0] * 4
            if terrain.rolling_resistance > 0.0:
                w = d.qvel.take(self._drive_dofs).tolist()
                k = terrain.rolling_resistance
                r = self._wheel_radius
                rate = terrain.rolling_resistance_rate
                tau = [t - k * n * r * math.tanh(wi / rate) for t, n, wi in zip(tau, normal, w)]
            if terrain.has_grousers:
                angle = d.qpos.take(self._drive_qadr).tolist()
                count, n0 = terrain.grouser_count, self._n0
                ripple = [(n / n0) * math.sin(count * a + ph)
                          for n, a, ph in zip(normal, angle, self._grouser_phase.tolist())]
                amp = terrain.grouser_torque_amplitude
                tau = [t + amp * rp for t, rp in zip(tau, ripple)]
                if terrain.grouser_force_amplitude > 0.0:
                    force, zero = self._ft_force, self._ft_zero
                    for i, body in enumerate(self._rm.wheel_bodies):
                        force[2] = terrain.grouser_force_amplitude * ripple[i]
                        mujoco.mj_applyFT(m, d, force, zero, d.xpos[body], int(body), qfrc)
            qfrc[self._drive_dofs] += tau
        if self._wrenches:
            now = self.time
            self._wrenches = [w for w in self._wrenches if w[3] > now + 1e-12]
            for body, force, torque, _ in self._wrenches:
                point = np.array(d.xpos[body])
                mujoco.mj_applyFT(m, d, force, torque, point, int(body), qfrc)

    def _normal_forces(self) -> np.ndarray:
        """Return the normal contact force on each wheel (last physics step), N, shape (4,)."""
        d = self._d
        normal = [0.0] * 4
        if d.ncon:
            contact = d.contact
            gw = self._geom_wheel
            f = d.efc_force
            # Summed in contact order, as np.bincount would.
            for (g1, g2), adr in zip(contact.geom.tolist(), contact.efc_address.tolist()):
                w = gw[g1] if gw[g1] > gw[g2] else gw[g2]
                if w >= 0 and adr >= 0:
                    normal[w] += float(f[adr])
        normal = np.array(normal)
        self._normal = normal
        return normal

    def _measure(self) -> None:
        """Sample the joint sensors (with noise) and update the wheel odometry."""
        d, cfg = self._d, self._config
        q = d.qpos.take(self._qadr)  # take: a fresh copy
        v = d.qvel.take(self._dadr)
        e = d.qfrc_actuator.take(self._dadr)
        if cfg.noise_joint_position > 0.0:
            q += cfg.noise_joint_position * self._rng.standard_normal(14)
        if cfg.noise_joint_velocity > 0.0:
            v += cfg.noise_joint_velocity * self._rng.standard_normal(14)
        if cfg.noise_joint_effort > 0.0:
            e += cfg.noise_joint_effort * self._rng.standard_normal(14)
        self._meas_q, self._meas_v, self._meas_e = q, v, e
        self._cache = {}
        yaw = _yaw_of_quat(d.qpos[3:7])
        self._yaw += _wrap(yaw - self._yaw_prev)
        self._yaw_prev = yaw
        if self._steps and self._steps % cfg.odometry_decimation == 0:
            # Integrate now; the estimate is built when a state is read (_odometry_estimate).
            self._odometry.advance(self.time, q[_STEER], v[_DRIVE])
            self._odom_estimate = None

    def _odometry_estimate(self):
        """Return the wheel odometry estimate of the last update (built on first use)."""
        est = self._odom_estimate
        if est is None:
            est = self._odom_estimate = self._odometry.estimate
        return est

    # --- state --------------------------------------------------------------------

    def state(self) -> PlantState:
        """Return the current measurements and ground truth (see :class:`PlantState`).

        The snapshot is computed once per control period (later calls in the
        same period return the same object).
        """
        cached = self._cache.get('state')
        if cached is not None:
            return cached
        m, d, rm = self._m, self._d, self._rm
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comVel(m, d)
        R_world_base = _quat_to_matrix(d.qpos[3:7])
        T_world_base = np.eye(4)
        T_world_base[:3, :3] = R_world_base
        T_world_base[:3, 3] = d.qpos[0:3]
        twist_base = np.empty(6)
        twist_base[:3] = R_world_base.T @ d.qvel[0:3]
        twist_base[3:] = d.qvel[3:6]
        T_world_ee = np.eye(4)
        T_world_ee[:3, :3] = d.site_xmat[rm.ee_site].reshape(3, 3)
        T_world_ee[:3, 3] = d.site_xpos[rm.ee_site]
        vel = np.empty(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, rm.ee_site, vel, 0)
        twist_ee = np.concatenate([vel[3:], vel[:3]])
        a = rm.imu_accel_adr
        g = rm.imu_gyro_adr
        state = PlantState(
            stamp=self.time,
            joint_position=read_only(self._meas_q.copy()),
            joint_velocity=read_only(self._meas_v.copy()),
            joint_effort=read_only(self._meas_e.copy()),
            odometry=self._odometry_estimate(),
            imu_linear_acceleration=read_only(d.sensordata[a : a + 3].copy()),
            imu_angular_velocity=read_only(d.sensordata[g : g + 3].copy()),
            T_world_base=read_only(T_world_base),
            twist_base=read_only(twist_base),
            pose_planar=read_only(np.array([d.qpos[0], d.qpos[1], self._yaw])),
            T_world_ee=read_only(T_world_ee),
            twist_ee_world=read_only(twist_ee),
            wheel_normal_forces=read_only(self._normal_forces().copy()),
            steering_reference=read_only(np.array(self._phi_m)),
            drive_mode=self._drive_mode,
            safe_stopped=self._safe_stopped,
        )
        self._cache['state'] = state
        return state

    def robot_state(self, source: str = 'odometry') -> RobotState:
        """Return the controller's view of the rover, as a bridge would build it.

        Args:
            source: ``'odometry'`` (platform pose and velocity from wheel
                odometry, as on the real rover) or ``'ground_truth'``.

        Returns:
            A :class:`RobotState` with q = (x, y, θ, arm angles) and q̇ with
            the platform velocity in the odom frame (computed once per
            control period and source).

        Raises:
            ConfigError: On an unknown source.
        """
        cached = self._cache.get(source)
        if cached is not None:
            return cached
        q = self._meas_q
        v = self._meas_v
        if source == 'odometry':
            est = self._odometry_estimate()
            pose = est.pose_odom
            twist = est.twist_body
        elif source == 'ground_truth':
            d = self._d
            pose = np.array([d.qpos[0], d.qpos[1], self._yaw])
            R = _quat_to_matrix(d.qpos[3:7])
            lin = R.T @ d.qvel[0:3]
            twist = np.array([lin[0], lin[1], d.qvel[5]])
        else:
            raise ConfigError(f"source: expected 'odometry' or 'ground_truth', got {source!r}")
        x, y, th = pose.tolist()
        vx, vy, om = twist.tolist()
        c, s = math.cos(th), math.sin(th)
        q_full = np.array([x, y, th, *q[_ARM].tolist()])
        q_dot = np.array([c * vx - s * vy, s * vx + c * vy, om, *v[_ARM].tolist()])
        state = RobotState(
            stamp=self.time,
            q=q_full,
            q_dot=q_dot,
            steering_angles=q[_STEER],
            wheel_rates=v[_DRIVE],
            arm_efforts=self._meas_e[_ARM],
        )
        self._cache[source] = state
        return state

    def body_frame_twist(self) -> np.ndarray:
        """Return the true planar twist (vx, vy, ω) of ``base_link`` in its own axes, (3,)."""
        d = self._d
        lin = _quat_to_matrix(d.qpos[3:7]).T @ d.qvel[0:3]
        return read_only(np.array([lin[0], lin[1], d.qvel[5]]))

    def __repr__(self) -> str:
        """Return a short description."""
        return (
            f'RoverPlant(t={self.time:.3f} s, terrain={self._terrain.name!r}, '
            f'drive_mode={self._drive_mode.value}, ee={EE_FRAME!r})'
        )
