"""sim_bridge: the ROS 2 node that stands in for the rover hardware.

Run it as ``sim_bridge`` (console script) or ``python -m sim_bridge.node``,
e.g. ``python -m sim_bridge.node --ros-args --params-file config/sim_bridge.yaml``.

Topics (relative names; docs/simulation.md and the ROS interface contract):

* out: ``joint_states`` (sensor_msgs/JointState, 14 joints), ``odom``
  (nav_msgs/Odometry, wheel odometry with covariance), ``ground_truth/odom``
  (nav_msgs/Odometry, true base pose and twist, for evaluation only),
  ``/clock`` (rosgraph_msgs/Clock, simulation time);
* in: ``steering_command``, ``wheel_command``, ``arm_torque_command``
  (rover_wbc_msgs), ``disturbance`` (rover_wbc_msgs/Disturbance);
* services: ``~/reset`` (std_srvs/Trigger), ``~/resume`` (std_srvs/Trigger).

Time modes (parameter ``time_mode``):

* ``realtime``: a wall-clock timer paces the simulation at
  ``real_time_factor`` × real time; joint_states and odom are published at
  ``state_rate`` Hz of simulation time, /clock at ``clock_rate`` Hz; the
  command watchdog measures command ages in simulation time.
* ``lockstep``: after publishing the state for time t_k the simulation
  waits until it has received all three commands whose header.stamp equals
  t_k, then advances one control period and publishes /clock and the next
  state. If the set is not complete within ``lockstep.timeout`` seconds of
  wall time, it steps with the safe stop and warns (once per outage).

The node's own timers run on the steady wall clock; it is the source of
simulation time and does not use ``use_sim_time`` itself.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time

from nav_msgs.msg import Odometry
from rcl_interfaces.msg import (
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from rover_wbc.bridge.bridge_node import STATE_QOS, BridgeNode, float_descriptor
from rover_wbc.bridge.state_messages import fill_odometry, set_stamp_ns
from rover_wbc.exceptions import RoverWbcError
from rover_wbc.names import BASE_FRAME, EE_FRAME
from rover_wbc_msgs.msg import Disturbance
from sim_bridge.plant_config import READY_ARM_Q, PlantConfig
from sim_bridge.rover_plant import RoverPlant
from sim_bridge.sim_backend import SimBackend
from sim_bridge.terrain import TERRAINS, terrain_from_name

NODE_NAME = 'sim_bridge'
TIME_MODES = ('realtime', 'lockstep')
DISTURBANCE_FRAMES = (BASE_FRAME, EE_FRAME)
MAX_CATCH_UP_STEPS = 50
"""Most control periods one realtime tick may simulate to catch up (50 ms at 1 kHz)."""
_TERRAIN_FIELDS = (
    ('friction', 'Coulomb friction coefficient of the wheel-ground contact', 1e-3, 5.0),
    ('contact_timeconst', 'Contact solref time constant, s (larger = softer)', 0.002, 1.0),
    ('rolling_resistance', 'Rolling resistance coefficient c_rr (force per load)', 0.0, 1.0),
    ('grouser_torque_amplitude', 'Grouser drive torque ripple at static load, Nm', 0.0, 20.0),
    ('grouser_force_amplitude', 'Grouser vertical force ripple at static load, N', 0.0, 500.0),
)


def _ro(description: str, kind: int) -> ParameterDescriptor:
    return ParameterDescriptor(type=kind, description=description, read_only=True)


def _int_descriptor(description: str, lo: int, hi: int, read_only: bool) -> ParameterDescriptor:
    return ParameterDescriptor(
        type=ParameterType.PARAMETER_INTEGER,
        description=description,
        read_only=read_only,
        integer_range=[IntegerRange(from_value=lo, to_value=hi, step=1)],
    )


class SimBridgeNode(BridgeNode):
    """The simulator bridge node (see the module docstring).

    Args:
        **kwargs: Passed to ``rclpy.node.Node`` (e.g. ``parameter_overrides``).

    Raises:
        RoverWbcError: If a parameter is invalid (ConfigError with the reason).
    """

    def __init__(self, **kwargs) -> None:
        """Declare the parameters, build the plant and start the chosen time mode."""
        self._params = {}
        super().__init__(
            NODE_NAME,
            self._make_backend,
            watchdog_timeout=0.1,
            auto_resume=True,
            **kwargs,
        )
        p = self._params
        backend = self.backend
        self._sim = backend
        self._time_mode = p['time_mode']
        period = backend.period
        self._period = period
        self._state_every = max(1, int(round(1.0 / (p['state_rate'] * period))))
        self._clock_every = max(1, int(round(1.0 / (p['clock_rate'] * period))))
        gt_rate = p['ground_truth_rate']
        self._truth_every = 0 if gt_rate <= 0.0 else max(1, int(round(1.0 / (gt_rate * period))))
        self._rtf = p['real_time_factor']
        self._lockstep_timeout = p['lockstep.timeout']

        self._pub_clock = self.create_publisher(ClockMsg, '/clock', STATE_QOS)
        self._pub_truth = self.create_publisher(Odometry, 'ground_truth/odom', STATE_QOS)
        self._clock_msg = ClockMsg()
        self._truth_msg = Odometry()
        self.create_subscription(Disturbance, 'disturbance', self._on_disturbance, STATE_QOS)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_state_k = -1
        self._last_clock_k = -1
        self._last_truth_k = -1
        self.steps_behind_dropped = 0
        """Control periods the realtime mode could not simulate in time and skipped."""

        self._viewer = None
        if p['viewer']:
            self._start_viewer()

        self.publish_sim_state(force=True)
        if self._time_mode == 'realtime':
            self._wall0 = None  # set on the first tick
            self._steps0 = backend.steps
            self._timer = self.create_timer(period, self._on_realtime_tick, clock=self._steady)
        else:
            self._last_publish_wall = time.monotonic()
            self._pending_ns = backend.time_ns
            self._timer = self.create_timer(
                min(0.01, self._lockstep_timeout / 4), self._on_lockstep_timer, clock=self._steady
            )
        if self._viewer is not None:
            self.create_timer(1.0 / 30.0, self._sync_viewer, clock=self._steady)
        terrain = backend.plant.terrain
        self.get_logger().info(
            f'sim_bridge up: {self._time_mode}, control period {period * 1e3:.3f} ms, '
            f'terrain {terrain.name!r} (mu {terrain.friction}, c_rr {terrain.rolling_resistance},'
            f' {terrain.grouser_count} grousers), state every {self._state_every} period(s)'
        )

    def _make_backend(self, node) -> SimBackend:
        """Backend factory for BridgeNode: declare the parameters, build the plant."""
        self._params = _declare_parameters(self)
        return SimBackend(RoverPlant(config=self._params['plant_config']))

    # --- time base ----------------------------------------------------------------

    @property
    def sim(self) -> SimBackend:
        """The simulator backend."""
        return self._sim

    @property
    def time_mode(self) -> str:
        """'realtime' or 'lockstep'."""
        return self._time_mode

    def command_time(self) -> float:
        """Command ages are measured in simulation time."""
        return self._sim.time

    def state_stamp_ns(self, state) -> int:
        """State messages carry the simulation time of the sample."""
        return self._sim.time_ns

    # --- publishing -------------------------------------------------------------------

    def publish_sim_state(self, force: bool = False) -> None:
        """Publish /clock, state and ground truth if due (/clock and state now if ``force``)."""
        sim = self._sim
        k = sim.steps
        t_ns = sim.time_ns
        clock_due = force or k // self._clock_every > self._last_clock_k
        state_due = force or k // self._state_every > self._last_state_k
        truth_due = self._truth_every and k // self._truth_every > self._last_truth_k
        if clock_due:
            set_stamp_ns(self._clock_msg.clock, t_ns)
            self._pub_clock.publish(self._clock_msg)
            self._last_clock_k = k // self._clock_every
        if state_due or truth_due:
            state = sim.read(with_ground_truth=bool(truth_due))
            if state_due:
                self.publish_state(state, t_ns)
                self._last_state_k = k // self._state_every
            if truth_due:
                fill_odometry(self._truth_msg, state.ground_truth, t_ns)
                self._pub_truth.publish(self._truth_msg)
                self._last_truth_k = k // self._truth_every

    # --- realtime mode ------------------------------------------------------------------

    def _on_realtime_tick(self) -> None:
        sim = self._sim
        if self._wall0 is None:
            self._wall0 = time.monotonic()
        target = self._steps0 + int((time.monotonic() - self._wall0) * self._rtf / self._period)
        n = target - sim.steps
        if n <= 0:
            return
        if n > MAX_CATCH_UP_STEPS:
            dropped = n - MAX_CATCH_UP_STEPS
            self.steps_behind_dropped += dropped
            self._steps0 -= dropped
            n = MAX_CATCH_UP_STEPS
            self.get_logger().warn(
                f'simulation slower than {self._rtf}x real time: skipped '
                f'{self.steps_behind_dropped} control periods so far',
                throttle_duration_sec=5.0,
            )
        for _ in range(n):
            self.apply_commands(sim.time)
            sim.cycle()
            self.publish_sim_state()  # each message on its grid of simulation time

    # --- lockstep mode ------------------------------------------------------------------

    def on_command(self, channel: str, setpoint) -> None:
        """In lockstep, step as soon as the three commands for the pending stamp are in."""
        if self._time_mode != 'lockstep':
            return
        pending = self._pending_ns
        for s in self._setpoints.values():
            if s is None or s.stamp_ns != pending:
                return
        self._lockstep_step(complete=True)

    def _lockstep_step(self, complete: bool) -> None:
        sim = self._sim
        if complete:
            self.apply_commands(sim.time)
        else:
            self.trip_watchdog(
                f'lockstep: no complete command set for t = {sim.time:.3f} s within '
                f'{self._lockstep_timeout} s'
            )
        sim.cycle()
        self.publish_sim_state(force=True)
        self._pending_ns = sim.time_ns
        self._last_publish_wall = time.monotonic()

    def _on_lockstep_timer(self) -> None:
        if time.monotonic() - self._last_publish_wall > self._lockstep_timeout:
            self._lockstep_step(complete=False)

    # --- disturbances, reset, parameters --------------------------------------------

    def _on_disturbance(self, msg: Disturbance) -> None:
        frame = msg.wrench.header.frame_id
        f, t = msg.wrench.wrench.force, msg.wrench.wrench.torque
        duration = msg.duration.sec + msg.duration.nanosec * 1e-9
        if frame not in DISTURBANCE_FRAMES:
            self.get_logger().warn(
                f'disturbance dropped: frame_id {frame!r} is not one of {DISTURBANCE_FRAMES}'
            )
            return
        try:
            self._sim.apply_wrench(frame, (f.x, f.y, f.z), (t.x, t.y, t.z), duration)
        except RoverWbcError as exc:
            self.get_logger().warn(f'disturbance dropped: {exc}')
            return
        self.get_logger().info(
            f'disturbance on {frame}: force ({f.x:.1f}, {f.y:.1f}, {f.z:.1f}) N, torque '
            f'({t.x:.1f}, {t.y:.1f}, {t.z:.1f}) Nm for {duration:.3f} s'
        )

    def _on_reset(self, request, response):
        self._sim.reset()
        self.clear_commands()
        self._stopped = True  # the plant is in its safe stop after a reset
        self.publish_sim_state(force=True)
        if self._time_mode == 'lockstep':
            self._pending_ns = self._sim.time_ns
            self._last_publish_wall = time.monotonic()
        else:
            self._wall0 = time.monotonic()
            self._steps0 = self._sim.steps
        response.success = True
        response.message = f'reset to the start state at t = {self._sim.time:.3f} s'
        self.get_logger().info(response.message)
        return response

    def _on_set_parameters(self, params) -> SetParametersResult:
        terrain = self._sim.plant.terrain
        changes = {}
        for p in params:
            if p.name.startswith('terrain.'):
                field = p.name[len('terrain.'):]
                changes[field] = p.value
            elif p.name == 'real_time_factor':
                if not p.value > 0.0:
                    return SetParametersResult(successful=False, reason='real_time_factor <= 0')
                self._rtf = float(p.value)
                self._wall0 = time.monotonic()
                self._steps0 = self._sim.steps
            elif p.name == 'lockstep.timeout':
                if not p.value > 0.0:
                    return SetParametersResult(successful=False, reason='lockstep.timeout <= 0')
                self._lockstep_timeout = float(p.value)
        if changes:
            try:
                name = terrain.name if terrain.name.endswith('*') else f'{terrain.name}*'
                new = terrain.replace(name=name, **changes)
            except RoverWbcError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            self._sim.set_terrain(new)
        return SetParametersResult(successful=True)

    # --- viewer ----------------------------------------------------------------------------

    def _start_viewer(self) -> None:
        if not os.environ.get('DISPLAY') and not os.environ.get('WAYLAND_DISPLAY'):
            self.get_logger().warn('viewer requested but no display found: running headless')
            return
        try:
            import mujoco.viewer

            plant = self._sim.plant
            self._viewer = mujoco.viewer.launch_passive(plant.model, plant.data)
        except Exception as exc:  # noqa: BLE001 - any viewer failure leaves us headless
            self.get_logger().warn(f'viewer could not start ({exc}); running headless')
            self._viewer = None

    def _sync_viewer(self) -> None:
        if self._viewer is not None:
            if self._viewer.is_running():
                self._viewer.sync()
            else:
                self._viewer = None

    def destroy_node(self) -> None:
        """Close the viewer, then destroy the node."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
        super().destroy_node()


def _declare_parameters(node: SimBridgeNode) -> dict:
    """Declare the sim_bridge parameters (with descriptors) and return their values."""
    d = node.declare_parameter
    string = ParameterType.PARAMETER_STRING
    boolean = ParameterType.PARAMETER_BOOL
    darray = ParameterType.PARAMETER_DOUBLE_ARRAY
    out = {}
    out['time_mode'] = d(
        'time_mode', 'realtime', _ro(f'Time mode: one of {TIME_MODES}', string)
    ).value
    if out['time_mode'] not in TIME_MODES:
        raise _config_error(f'time_mode: expected one of {TIME_MODES}, got {out["time_mode"]!r}')
    control_period = d(
        'control_period', 0.001,
        float_descriptor('Control period (command hold, state sample), s', 1e-4, 0.01, True),
    ).value
    substeps = d(
        'substeps', 1,
        _int_descriptor('Physics steps per control period (physics dt <= 1 ms)', 1, 100, True),
    ).value
    out['state_rate'] = d(
        'state_rate', 1000.0,
        float_descriptor('joint_states and odom rate (realtime), Hz', 1.0, 10000.0, True),
    ).value
    out['clock_rate'] = d(
        'clock_rate', 1000.0,
        float_descriptor('/clock rate (realtime; lockstep: every step), Hz', 1.0, 10000.0,
                         True),
    ).value
    out['ground_truth_rate'] = d(
        'ground_truth_rate', 100.0,
        float_descriptor('ground_truth/odom rate, Hz (0: off)', 0.0, 10000.0, True),
    ).value
    out['real_time_factor'] = d(
        'real_time_factor', 1.0,
        float_descriptor('Realtime mode: simulated seconds per wall second', 0.01, 100.0),
    ).value
    out['lockstep.timeout'] = d(
        'lockstep.timeout', 1.0,
        float_descriptor('Lockstep: wall time to wait for a complete command set, s',
                         1e-3, 60.0),
    ).value
    terrain_name = d(
        'terrain', 'rigid', _ro(f'Terrain preset: one of {sorted(TERRAINS)}', string)
    ).value
    try:
        terrain = terrain_from_name(terrain_name)
    except RoverWbcError as exc:
        raise _config_error(str(exc)) from None
    changes = {}
    for field, text, lo, hi in _TERRAIN_FIELDS:
        changes[field] = d(
            f'terrain.{field}', float(getattr(terrain, field)),
            float_descriptor(f'{text} (default: the preset)', lo, hi),
        ).value
    changes['grouser_count'] = d(
        'terrain.grouser_count', int(terrain.grouser_count),
        _int_descriptor('Grousers per wheel (0: no ripple; default: the preset)', 0, 200,
                        False),
    ).value
    steering_bw = d(
        'steering.bandwidth', 8.0,
        float_descriptor('Steering servo -3 dB bandwidth, Hz', 0.1, 100.0, True),
    ).value
    steering_rl = d(
        'steering.rate_limit', 0.0,
        float_descriptor('Steering rate limit, rad/s (0: the robot description)', 0.0,
                         100.0, True),
    ).value
    drive_mode = d(
        'drive.mode', 'velocity',
        _ro('Drive mode before the first wheel command: torque or velocity', string),
    ).value
    drive_kv = d(
        'drive.velocity_gain', 20.0,
        float_descriptor('Drive rate loop proportional gain, Nm s/rad', 0.01, 1000.0, True),
    ).value
    drive_ki = d(
        'drive.integral_gain', 200.0,
        float_descriptor('Drive rate loop integral gain, Nm/rad', 0.0, 10000.0, True),
    ).value
    noise = {}
    for key, text in (
        ('joint_position', 'Joint position noise std, rad'),
        ('joint_velocity', 'Joint velocity noise std, rad/s'),
        ('joint_effort', 'Joint effort noise std, Nm'),
    ):
        noise[key] = d(
            f'noise.{key}', 0.0, float_descriptor(text, 0.0, 100.0, True)
        ).value
    seed = d('seed', 0, _int_descriptor('Noise and grouser-phase seed', 0, 2**31 - 1,
                                        True)).value
    base_pose = d(
        'initial.base_pose', [0.0, 0.0, 0.0],
        _ro('Start pose (x, y, theta) in odom, m and rad', darray),
    ).value
    arm_q = d(
        'initial.arm_q', list(READY_ARM_Q),
        _ro('Start arm joint angles, rad (6)', darray),
    ).value
    steering = d(
        'initial.steering', [0.0, 0.0, 0.0, 0.0],
        _ro('Start steering angles, rad (4)', darray),
    ).value
    settle = d(
        'settle_time', 0.5,
        float_descriptor('Settling time before t = 0, s', 0.0, 10.0, True),
    ).value
    out['viewer'] = d(
        'viewer', False, _ro('Open the MuJoCo viewer (needs a display)', boolean)
    ).value
    try:
        terrain = terrain.replace(**changes)
        out['plant_config'] = PlantConfig(
            control_period=control_period,
            substeps=substeps,
            steering_bandwidth=steering_bw,
            steering_rate_limit=None if steering_rl == 0.0 else steering_rl,
            drive_mode=drive_mode,
            drive_velocity_gain=drive_kv,
            drive_integral_gain=drive_ki,
            noise_joint_position=noise['joint_position'],
            noise_joint_velocity=noise['joint_velocity'],
            noise_joint_effort=noise['joint_effort'],
            seed=seed,
            settle_time=settle,
            initial_arm_q=tuple(arm_q),
            initial_base_pose=tuple(base_pose),
            initial_steering=tuple(steering),
            terrain=terrain,
        )
    except RoverWbcError as exc:
        raise _config_error(str(exc)) from None
    if not math.isfinite(out['real_time_factor']):
        raise _config_error('real_time_factor: not finite')
    return out


def _config_error(message: str):
    from rover_wbc.exceptions import ConfigError

    return ConfigError(f'sim_bridge parameters: {message}')


def _raise_keyboard_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def main(args=None) -> int:
    """Run the sim_bridge node until Ctrl-C, SIGTERM or shutdown; returns the exit status."""
    # SIGTERM (e.g. from a process manager) ends the node as cleanly as Ctrl-C.
    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        node = SimBridgeNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RoverWbcError as exc:
        print(f'sim_bridge: {exc}', file=sys.stderr)
        status = 1
    except Exception:
        # A signal shuts the context down while a callback may still publish
        # (rcl then raises "context is invalid"): that is a normal shutdown.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
