"""Physics of the simulated rover: driving by eq. 58, odometry, wrenches, determinism."""

import numpy as np
import pytest

from rover_wbc.description import RobotDescription
from rover_wbc.exceptions import ConfigError, ShapeError
from rover_wbc.names import ALL_JOINTS, ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS
from rover_wbc.robot_state import PlatformMode, RobotState, WholeBodyCommand
from sim_bridge import SOIL, PlantConfig, RoverPlant

TWIST_TOLERANCE = 0.03
"""Largest relative error ‖twist − σ·v‖ / ‖σ·v‖ on rigid ground (3 %)."""
ODOMETRY_DRIFT_PER_METRE = 0.02
"""Largest wheel odometry position error per metre driven on rigid ground (2 cm/m)."""


def _drive(plant: RoverPlant, beta: float, kappa: float, v: float) -> None:
    """Steer to eq. 58 for (β, κ) with the drives braked, then roll at v·ρ_i/r."""
    kin = plant.kinematics
    sol = kin.steering_angles(beta, kappa)
    plant.set_steering(sol.angles)
    plant.set_drive_rates(np.zeros(4))
    plant.set_arm_torques(np.zeros(6))
    plant.safe_stop()  # arm holds its pose; drives zero; then steer:
    plant.set_steering(sol.angles)
    plant.step(1000)
    plant.set_drive_rates(kin.wheel_rates(v, sol))


@pytest.mark.parametrize(
    ('beta', 'kappa', 'v'),
    [
        (0.0, 0.0, 0.2),
        (0.6, 0.0, 0.2),
        (np.pi / 2, 0.0, 0.15),
        (0.3, 0.8, 0.2),
        (-0.2, -1.2, -0.15),
    ],
)
def test_body_twist_follows_eq58_on_rigid_ground(plant, beta, kappa, v):
    _drive(plant, beta, kappa, v)
    plant.step(500)  # drives reach speed
    start = plant.state()
    twists = []
    for _ in range(1500):
        plant.step()
        twists.append(plant.body_frame_twist())
    end = plant.state()
    expected = np.array([np.cos(beta), np.sin(beta), kappa]) * v
    measured = np.mean(twists, axis=0)
    rel = np.linalg.norm(measured - expected) / np.linalg.norm(expected)
    assert rel < TWIST_TOLERANCE, (measured, expected)

    true_delta = end.pose_planar - start.pose_planar
    odo_delta = end.odometry.pose_odom - start.odometry.pose_odom
    distance = end.odometry.distance - start.odometry.distance
    assert distance == pytest.approx(abs(v) * 1.5, rel=0.05)
    err = np.linalg.norm(odo_delta[:2] - true_delta[:2])
    assert err < ODOMETRY_DRIFT_PER_METRE * distance
    assert abs(odo_delta[2] - true_delta[2]) < 0.02 * max(distance, 1.0)


def test_start_state(plant):
    s = plant.state()
    assert s.stamp == 0.0
    assert s.safe_stopped
    assert s.joint_position.shape == (14,) and s.joint_velocity.shape == (14,)
    assert s.joint_names == ALL_JOINTS
    np.testing.assert_allclose(s.arm_position, plant.config.initial_arm_q, atol=1e-3)
    # Standing on four wheels that carry the whole weight.
    total = plant.rover_model.total_mass * 9.81
    assert s.wheel_normal_forces.sum() == pytest.approx(total, rel=0.02)
    assert np.all(s.wheel_normal_forces > 0.15 * total)
    np.testing.assert_allclose(s.odometry.pose_odom, s.pose_planar, atol=1e-9)
    rs = plant.robot_state()
    assert isinstance(rs, RobotState)
    np.testing.assert_allclose(rs.q[3:], s.arm_position)
    with pytest.raises(ConfigError):
        plant.robot_state('imu')


def test_safe_hold_keeps_the_rover_still(plant):
    s0 = plant.state()
    plant.step(1000)
    s1 = plant.state()
    np.testing.assert_allclose(s1.pose_planar, s0.pose_planar, atol=1e-4)
    np.testing.assert_allclose(s1.arm_position, s0.arm_position, atol=2e-3)


def test_safe_stop_stops_drives_and_holds_steering(plant):
    _drive(plant, 0.4, 0.0, 0.2)
    plant.step(800)
    moving = plant.state()
    assert np.all(np.abs(moving.wheel_rates) > 1.5)
    plant.safe_stop()
    plant.step(1000)
    stopped = plant.state()
    assert stopped.safe_stopped
    np.testing.assert_allclose(stopped.wheel_rates, 0.0, atol=0.02)
    np.testing.assert_allclose(stopped.steering_angles, moving.steering_angles, atol=0.03)
    assert np.linalg.norm(plant.body_frame_twist()[:2]) < 0.005
    # In torque mode the safe stop means zero drive torque.
    plant.set_drive_torques(np.full(4, 2.0))
    plant.step(10)
    plant.safe_stop()
    plant.step(5)
    np.testing.assert_allclose(plant.state().joint_effort[4:8], 0.0, atol=1e-9)
    assert plant.drive_mode is PlatformMode.TORQUE


def test_wrench_on_base_pushes_the_rover(plant):
    plant.set_drive_torques(np.zeros(4))  # free-rolling wheels
    plant.set_steering(np.zeros(4))
    plant.step(10)
    x0 = plant.state().pose_planar
    plant.apply_wrench('base_link', [120.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.3)
    assert plant.active_wrenches == 1
    plant.step(400)
    assert plant.active_wrenches == 0
    dx = plant.state().pose_planar - x0
    assert dx[0] > 0.03
    assert abs(dx[1]) < 0.1 * dx[0]
    plant.apply_wrench('base_link', [-240.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.3)
    plant.step(300)
    assert plant.body_frame_twist()[0] < 0.0


def test_wrench_on_end_effector_pushes_the_hand_down(plant):
    z0 = plant.state().T_world_ee[2, 3]
    plant.apply_wrench('j2n6s300_end_effector', [0.0, 0.0, -40.0], [0.0, 0.0, 0.0], 1.0)
    plant.step(300)
    z1 = plant.state().T_world_ee[2, 3]
    assert z1 < z0 - 0.005
    with pytest.raises(ConfigError):
        plant.apply_wrench('no_such_link', [0, 0, 1], [0, 0, 0], 1.0)
    with pytest.raises(ConfigError):
        plant.apply_wrench('base_link', [0, 0, 1], [0, 0, 0], 0.0)


def test_whole_body_command_and_limits(plant):
    cmd = WholeBodyCommand(
        steering_angles=np.full(4, 5.0),  # beyond the range: clipped
        steering_rates=np.zeros(4),
        platform_mode=PlatformMode.TORQUE,
        wheel_torques=np.full(4, 100.0),  # beyond the effort limit: clipped
        wheel_rates=np.zeros(4),
        arm_torques=np.zeros(6),
    )
    plant.set_command(cmd)
    plant.step(20)
    s = plant.state()
    limit = plant.description.geometry.drive_torque_limit
    np.testing.assert_allclose(s.joint_effort[4:8], limit, rtol=1e-9)
    assert plant.drive_mode is PlatformMode.TORQUE
    assert not s.safe_stopped
    with pytest.raises(ShapeError):
        plant.set_steering(np.zeros(3))
    with pytest.raises(ConfigError):
        plant.set_command('go')
    with pytest.raises(ConfigError):
        plant.step(0)


def test_reset_restores_the_start(plant):
    _drive(plant, 0.0, 0.0, 0.2)
    plant.step(500)
    assert plant.state().pose_planar[0] > 0.05
    plant.reset(base_pose=(1.0, -2.0, 0.5))
    s = plant.state()
    assert plant.time == 0.0
    np.testing.assert_allclose(s.pose_planar, (1.0, -2.0, 0.5), atol=1e-3)
    np.testing.assert_allclose(s.odometry.pose_odom, s.pose_planar, atol=1e-9)
    with pytest.raises(ConfigError):
        plant.reset(steering=(3.0, 0.0, 0.0, 0.0))


def _noisy_soil_run(plant: RoverPlant, seed: int) -> np.ndarray:
    plant.reset(seed=seed)
    _drive(plant, 0.2, 0.5, 0.15)
    plant.step(400)
    s = plant.state()
    return np.concatenate([s.joint_position, s.joint_velocity, s.odometry.pose_odom,
                           s.pose_planar])


def test_deterministic_for_a_seed():
    config = PlantConfig(
        terrain=SOIL,
        noise_joint_position=1e-3,
        noise_joint_velocity=1e-2,
        noise_joint_effort=0.1,
        settle_time=0.2,
    )
    plant = RoverPlant(config=config)
    a = _noisy_soil_run(plant, seed=7)
    b = _noisy_soil_run(plant, seed=7)
    c = _noisy_soil_run(plant, seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    other = RoverPlant(config=config)
    np.testing.assert_array_equal(_noisy_soil_run(other, seed=7), a)


def test_soil_rolling_resistance_and_grousers(plant):
    plant.set_terrain(SOIL.replace(grouser_count=0))
    _drive(plant, 0.0, 0.0, 0.1)
    plant.step(1000)
    efforts = []
    for _ in range(1000):
        plant.step()
        efforts.append(plant.state().joint_effort[4:8].sum())
    r = plant.description.geometry.wheel_radius
    weight = plant.rover_model.total_mass * 9.81
    expected = SOIL.rolling_resistance * weight * r
    assert np.mean(efforts) == pytest.approx(expected, rel=0.15)

    # Grousers: a ripple at n·v / (2π r) in the wheel torques.
    v = 0.1
    plant.set_terrain(SOIL.replace(rolling_resistance=0.0, grouser_torque_amplitude=2.0))
    plant.step(500)
    samples = []
    for _ in range(4000):
        plant.step()
        samples.append(plant.data.qfrc_applied[plant.rover_model.drive_dofs[0]])
    samples = np.asarray(samples) - np.mean(samples)
    spectrum = np.abs(np.fft.rfft(samples * np.hanning(samples.size)))
    freqs = np.fft.rfftfreq(samples.size, plant.control_period)
    peak = freqs[np.argmax(spectrum[1:]) + 1]
    assert peak == pytest.approx(SOIL.grouser_frequency(v, r), abs=0.3)


def test_model_matches_pinocchio():
    pin = pytest.importorskip('pinocchio')
    desc = RobotDescription.default()
    plant_model = RoverPlant(desc, PlantConfig(settle_time=0.0)).rover_model
    m = plant_model.model
    pmodel = pin.buildModelFromXML(desc.urdf_xml, pin.JointModelFreeFlyer())
    total_pin = sum(pmodel.inertias[i].mass for i in range(1, pmodel.njoints))
    assert plant_model.total_mass == pytest.approx(total_pin, rel=1e-12)
    import mujoco

    for name in STEER_JOINTS + DRIVE_JOINTS + ARM_JOINTS:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        body = m.jnt_bodyid[jid]
        inertia = pmodel.inertias[pmodel.getJointId(name)]
        assert m.body_mass[body] == pytest.approx(inertia.mass, rel=1e-12)
        np.testing.assert_allclose(m.body_ipos[body], inertia.lever, atol=1e-9)
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, m.body_iquat[body])
        R = R.reshape(3, 3)
        I_mj = R @ np.diag(m.body_inertia[body]) @ R.T
        np.testing.assert_allclose(I_mj, inertia.inertia, atol=1e-9)
        # The MuJoCo joint sits at the body frame origin, as the URDF joint frame.
        np.testing.assert_allclose(m.jnt_pos[jid], 0.0, atol=1e-12)


def test_config_validation():
    with pytest.raises(ConfigError):
        PlantConfig(control_period=0.002, substeps=1)
    with pytest.raises(ConfigError):
        PlantConfig(steering_bandwidth=-1.0)
    with pytest.raises(ConfigError):
        PlantConfig(initial_arm_q=(0.0,) * 5)
    with pytest.raises(ConfigError):
        PlantConfig(drive_mode='fast')
    with pytest.raises(ConfigError):
        PlantConfig().replace(no_such_field=1)
    cfg = PlantConfig.from_dict({'terrain': 'soil', 'substeps': 2})
    assert cfg.terrain == SOIL and cfg.physics_timestep == pytest.approx(0.0005)
    with pytest.raises(ConfigError):
        SOIL.replace(friction=0.0)
    with pytest.raises(ConfigError):
        SOIL.replace(grouser_count=2.5)
