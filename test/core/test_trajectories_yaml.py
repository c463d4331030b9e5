"""The trajectory YAML loader: example files and every kind of bad input."""

import pathlib

import numpy as np
import pytest
import yaml

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.names import GENERALIZED_COORDS
from rover_wbc.trajectories import JointTrajectory, TaskTrajectory, load_trajectory_yaml
from rover_wbc.trajectories.so3 import exp3, make_pose, quaternion_xyzw_to_matrix

CONFIG = pathlib.Path(__file__).resolve().parents[2] / 'config' / 'trajectories'
EXAMPLES = sorted(CONFIG.glob('*.yaml'))
START_POSE = make_pose(exp3((2.8, 0.3, -0.4)), (0.7, -0.2, 0.55))
START_Q = np.array((1.0, -2.0, 0.7, 0.1, 3.0, 1.2, -0.5, 0.4, 2.9))
START_Q_Y = np.array((-0.5, 0.4, 2.9))


def test_there_are_example_files():
    names = {p.name for p in EXAMPLES}
    assert {'exp2_cartesian.yaml', 'square.yaml', 'joint_example.yaml'} <= names


@pytest.mark.parametrize('path', EXAMPLES, ids=lambda p: p.name)
def test_every_example_loads_and_is_within_default_limits(path):
    traj = load_trajectory_yaml(path, start_pose=START_POSE, start_q=START_Q,
                                start_q_y=START_Q_Y, t0=5.0)
    assert traj.start_time == 5.0
    assert traj.frame_id == 'odom'
    # Within the controller's default limits (v_ref 0.5 m/s) and the arm's 48 deg/s.
    traj.check_limits(v_max=0.5, omega_max=0.8)
    data = yaml.safe_load(path.read_text())
    if data.get('relative_to', 'none') != 'none':
        start = traj.sample(5.0)
        if isinstance(traj, TaskTrajectory):
            np.testing.assert_allclose(start.T_odom_ee, START_POSE, atol=1e-6)
        else:
            np.testing.assert_allclose(start.q, START_Q, atol=1e-12)
    assert traj.sample(traj.end_time).stopped


def test_relative_task_file_follows_the_start_pose():
    data = yaml.safe_load((CONFIG / 'square.yaml').read_text())
    traj = load_trajectory_yaml(data, start_pose=START_POSE, start_q_y=START_Q_Y)
    corner = traj.sample(8.0)
    np.testing.assert_allclose(corner.position, START_POSE[:3, 3] + (0.3, 0.3, 0.0), atol=1e-9)
    R90 = quaternion_xyzw_to_matrix((0, 0, 0.7071068, 0.7071068))
    np.testing.assert_allclose(corner.rotation, R90 @ START_POSE[:3, :3], atol=1e-6)
    np.testing.assert_allclose(corner.q_y, START_Q_Y, atol=1e-12)
    np.testing.assert_allclose(corner.twist_odom, 0.0, atol=1e-9)


def test_start_ee_mode_moves_in_the_tool_frame():
    data = {
        'type': 'task', 'relative_to': 'start_ee',
        'waypoints': [{'time': 0, 'position': [0, 0, 0]},
                      {'time': 2, 'position': [0, 0, 0.1]}],
    }
    traj = load_trajectory_yaml(data, start_pose=START_POSE)
    np.testing.assert_allclose(traj.sample(2.0).position,
                               START_POSE[:3, 3] + 0.1 * START_POSE[:3, 2], atol=1e-12)


def test_absolute_task_file():
    traj = load_trajectory_yaml(CONFIG / 'approach_absolute.yaml')
    np.testing.assert_allclose(traj.sample(5.0).position, (1.2, 0.1, 0.6), atol=1e-12)
    np.testing.assert_allclose(traj.sample(0.0).rotation, np.diag((1.0, -1.0, -1.0)),
                               atol=1e-12)
    assert traj.has_null_space and traj.null_space_joints == (4, 5, 6)


def test_relative_joint_file_offsets_in_platform_frame():
    traj = load_trajectory_yaml(CONFIG / 'joint_example.yaml', start_q=START_Q)
    assert isinstance(traj, JointTrajectory)
    end = traj.sample(traj.end_time).q
    c, s = np.cos(START_Q[2]), np.sin(START_Q[2])
    np.testing.assert_allclose(end[:2], START_Q[:2] + (0.5 * c - 0.07 * s, 0.5 * s + 0.07 * c),
                               atol=1e-12)
    assert end[2] == pytest.approx(START_Q[2] + 0.3)


def _task(**extra):
    d = {
        'type': 'task', 'frame_id': 'odom',
        'waypoints': [
            {'time': 0.0, 'position': [0, 0, 0], 'quaternion_xyzw': [0, 0, 0, 1]},
            {'time': 1.0, 'position': [0.1, 0, 0], 'quaternion_xyzw': [0, 0, 0, 1]},
        ],
    }
    d.update(extra)
    return d


def _joint(**extra):
    d = {'type': 'joint', 'names': list(GENERALIZED_COORDS),
         'waypoints': [{'time': 0.0, 'positions': [0.0] * 9},
                       {'time': 1.0, 'positions': [0.1] * 9}]}
    d.update(extra)
    return d


def _wp(i, **kw):
    d = _task()
    d['waypoints'][i].update(kw)
    return d


def _wp_del(i, key):
    d = _task()
    del d['waypoints'][i][key]
    return d


BAD_DICTS = [
    ({'waypoints': []}, 'type: missing required key'),
    (_task(type='spline'), r"type: expected one of \['task', 'joint'\]"),
    (_task(frame_id='map'), "frame_id .*'map' is not one of the allowed frames"),
    (_task(colour='red'), "unknown key 'colour'"),
    (_task(waypoints=[{'time': 0, 'position': [0, 0, 0], 'quaternion_xyzw': [0, 0, 0, 1]}]),
     'need at least 2 waypoints'),
    (_task(waypoints='none'), 'waypoints: expected a list'),
    ({'type': 'task'}, 'waypoints: missing required key'),
    (_wp(1, time=0.0), r'waypoints\[1\]\.time: times must be strictly increasing'),
    (_wp(1, time='soon'), r'waypoints\[1\]\.time: expected a number'),
    (_wp(1, time=float('nan')), 'finite'),
    (_wp_del(0, 'time'), r'waypoints\[0\]\.time: missing required key'),
    (_wp_del(1, 'position'), r'waypoints\[1\]\.position: missing required key'),
    (_wp(1, position=[0, 0]), r'waypoints\[1\]\.position: expected 3 numbers'),
    (_wp(1, position=[0, 0, True]), r'waypoints\[1\]\.position\[2\]: expected a number'),
    (_wp(0, quaternion_xyzw=[0, 0, 0, 2]), 'quaternion norm is 2'),
    (_wp_del(1, 'quaternion_xyzw'), 'missing orientation'),
    (_wp(1, rpy=[0, 0, 1]), "orientation key 'rpy' is not accepted.*quaternion_xyzw"),
    (_wp(1, orientation=[0, 0, 0, 1]), "orientation key 'orientation' is not accepted"),
    (_wp(1, twist=[0] * 6), "'twist' is given for some waypoints but not this one"),
    (_task(waypoints=[{'time': 0, 'position': [0, 0, 0], 'quaternion_xyzw': [0, 0, 0, 1],
                       'twist': [0] * 6},
                      {'time': 1, 'position': [0, 0, 0], 'quaternion_xyzw': [0, 0, 0, 1],
                       'twist': [0] * 5}]),
     r'waypoints\[1\]\.twist: expected 6 numbers'),
    (_task(null_space_joints=[4, 9]), 'null_space_joints'),
    (_task(hold_final='yes'), 'hold_final: expected true or false'),
    (_task(boundary='loose'), 'boundary: expected one of'),
    (_task(relative_to='world'), 'relative_to: expected one of'),
    (_task(relative_to='start'), 'needs the caller to pass start_pose'),
    (_joint(names=list(GENERALIZED_COORDS[:8])), r"names.*missing \['j2n6s300_joint_6'\]"),
    (_joint(names=None), 'names'),
    (_joint(relative_to='start'), 'needs the caller to pass start_q'),
    (_joint(unwrap=1), 'unwrap: expected true or false'),
    (_joint(waypoints=[{'time': 0.0, 'positions': [0.0] * 8},
                       {'time': 1.0, 'positions': [0.0] * 9}]),
     r'waypoints\[0\]\.positions: expected 9 numbers'),
    (_joint(waypoints=[{'time': 0.0, 'positions': [0.0] * 9, 'accelerations': [0.0] * 9},
                       {'time': 1.0, 'positions': [0.0] * 9, 'accelerations': [0.0] * 9}]),
     "'accelerations' needs 'velocities'"),
    (_joint(waypoints=[{'time': 0.0, 'position': [0.0] * 9},
                       {'time': 1.0, 'positions': [0.0] * 9}]), "unknown key 'position'"),
]


@pytest.mark.parametrize('data, match', BAD_DICTS)
def test_bad_input_is_rejected_with_the_key(data, match):
    with pytest.raises(TrajectoryError, match=match):
        load_trajectory_yaml(data)


def test_relative_null_space_needs_start_q_y():
    d = _task(relative_to='start')
    for wp in d['waypoints']:
        wp['null_space'] = [0, 0, 0]
    with pytest.raises(TrajectoryError, match='start_q_y'):
        load_trajectory_yaml(d, start_pose=START_POSE)


def test_error_names_file_and_line(tmp_path):
    text = (CONFIG / 'square.yaml').read_text().replace('[0.3, 0.3, 0.0]', '[0.3, 0.3]')
    bad_line = next(i for i, ln in enumerate(text.splitlines(), 1) if '[0.3, 0.3]' in ln)
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    with pytest.raises(TrajectoryError) as info:
        load_trajectory_yaml(path, start_pose=START_POSE, start_q_y=START_Q_Y)
    msg = str(info.value)
    assert str(path) in msg
    assert f'waypoints[2].position (line {bad_line})' in msg
    assert 'expected 3 numbers' in msg


def test_unreadable_and_invalid_yaml(tmp_path):
    with pytest.raises(TrajectoryError, match='cannot read'):
        load_trajectory_yaml(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('type: [task\n')
    with pytest.raises(TrajectoryError, match='invalid YAML'):
        load_trajectory_yaml(bad)
    bad.write_text('- 1\n- 2\n')
    with pytest.raises(TrajectoryError, match='mapping at the top level'):
        load_trajectory_yaml(bad)
    with pytest.raises(TrajectoryError, match='expected a path or a mapping'):
        load_trajectory_yaml(42)


def test_allowed_frames_are_passed_through():
    traj = load_trajectory_yaml(_task(frame_id='map'), allowed_frames=('odom', 'map'))
    assert traj.frame_id == 'map'


def test_hold_final_and_boundary_are_passed_through():
    traj = load_trajectory_yaml(_task(hold_final=False, boundary='natural'))
    assert traj.hold_final is False
    assert np.linalg.norm(traj.sample(0.0).twist_odom) > 0.0  # natural: free end velocity
    assert load_trajectory_yaml(_joint()).hold_final is True
