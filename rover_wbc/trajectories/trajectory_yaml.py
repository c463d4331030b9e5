"""Validated loader for trajectory YAML files (format: docs/trajectories.md).

Every error is a :class:`~rover_wbc.exceptions.TrajectoryError` whose message
names the file, the key path (e.g. ``waypoints[2].position``) and, when the
input was YAML text, the line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import math
import os

import numpy as np
import yaml

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.names import GENERALIZED_COORDS, ODOM_FRAME
from rover_wbc.trajectories.joint_trajectory import JointTrajectory, check_names
from rover_wbc.trajectories.so3 import check_rotation, quaternion_xyzw_to_matrix
from rover_wbc.trajectories.task_trajectory import (
    DEFAULT_NULL_SPACE_JOINTS,
    TaskTrajectory,
    check_null_space_joints,
    check_poses,
)
from rover_wbc.trajectories.trajectory import check_frame

TASK_KEYS = frozenset(
    ('type', 'frame_id', 'relative_to', 'hold_final', 'boundary', 'null_space_joints',
     'waypoints', 'description')
)
TASK_WAYPOINT_KEYS = frozenset(('time', 'position', 'quaternion_xyzw', 'twist', 'accel',
                                'null_space'))
JOINT_KEYS = frozenset(
    ('type', 'frame_id', 'relative_to', 'hold_final', 'boundary', 'names', 'unwrap',
     'waypoints', 'description')
)
JOINT_WAYPOINT_KEYS = frozenset(('time', 'positions', 'velocities', 'accelerations'))
AMBIGUOUS_ORIENTATION_KEYS = frozenset(
    ('orientation', 'quaternion', 'quat', 'rpy', 'euler', 'rotation', 'rotation_vector', 'ypr')
)
RELATIVE_TASK_MODES = ('none', 'start', 'start_ee')
RELATIVE_JOINT_MODES = ('none', 'start')


def _line_map(text: str) -> dict[tuple, int]:
    """Map key paths (tuples of keys and indices) to 1-based line numbers."""
    lines: dict[tuple, int] = {}
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return lines

    def walk(node, path):
        lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                key = key_node.value
                lines[path + (key,)] = key_node.start_mark.line + 1
                walk(value_node, path + (key,))
                lines[path + (key,)] = key_node.start_mark.line + 1
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                walk(item, path + (i,))

    if root is not None:
        walk(root, ())
    return lines


class _Context:
    """Error reporting with file name, key path and line."""

    def __init__(self, source: str, lines: dict[tuple, int]) -> None:
        self.source = source
        self.lines = lines

    def error(self, path: tuple, message: str) -> TrajectoryError:
        where = ''
        for i, part in enumerate(path):
            where += f'[{part}]' if isinstance(part, int) else (f'.{part}' if i else str(part))
        line = None
        p = tuple(path)
        while p and line is None:
            line = self.lines.get(p)
            p = p[:-1]
        at = f' (line {line})' if line is not None else ''
        key = f' {where}' if where else ''
        return TrajectoryError(f'{self.source}:{key}{at}: {message}')

    def mapping(self, path: tuple, value, allowed: frozenset) -> Mapping:
        if not isinstance(value, Mapping):
            raise self.error(path, f'expected a mapping, got {type(value).__name__}')
        for key in value:
            if key in AMBIGUOUS_ORIENTATION_KEYS:
                raise self.error(
                    path + (key,),
                    f'orientation key {key!r} is not accepted (its convention would be '
                    'ambiguous); give the orientation as quaternion_xyzw: [x, y, z, w]',
                )
            if key not in allowed:
                raise self.error(
                    path + (key,), f'unknown key {key!r}; expected one of {sorted(allowed)}'
                )
        return value

    def number(self, path: tuple, value) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(path, f'expected a number, got {value!r}')
        v = float(value)
        if not math.isfinite(v):
            raise self.error(path, f'expected a finite number, got {value!r}')
        return v

    def vector(self, path: tuple, value, size: int, what: str) -> np.ndarray:
        if not isinstance(value, Sequence) or isinstance(value, str):
            raise self.error(path, f'expected a list of {size} numbers ({what}), got {value!r}')
        if len(value) != size:
            raise self.error(
                path, f'expected {size} numbers ({what}), got {len(value)}: {list(value)!r}'
            )
        return np.array([self.number(path + (i,), v) for i, v in enumerate(value)])

    def boolean(self, path: tuple, value) -> bool:
        if not isinstance(value, bool):
            raise self.error(path, f'expected true or false, got {value!r}')
        return value

    def choice(self, path: tuple, value, options: Sequence[str]) -> str:
        if value not in options:
            raise self.error(path, f'expected one of {list(options)}, got {value!r}')
        return value

    def waypoint_list(self, data: Mapping) -> list:
        if 'waypoints' not in data:
            raise self.error(('waypoints',), 'missing required key')
        wps = data['waypoints']
        if not isinstance(wps, list):
            raise self.error(('waypoints',), f'expected a list, got {type(wps).__name__}')
        if len(wps) < 2:
            raise self.error(('waypoints',), f'need at least 2 waypoints, got {len(wps)}')
        return wps

    def times(self, wps: list, t0: float) -> np.ndarray:
        times = []
        for i, wp in enumerate(wps):
            if 'time' not in wp:
                raise self.error(('waypoints', i, 'time'), 'missing required key')
            t = self.number(('waypoints', i, 'time'), wp['time'])
            if times and t <= times[-1]:
                raise self.error(
                    ('waypoints', i, 'time'),
                    f'times must be strictly increasing: {t:g} s does not come after '
                    f'{times[-1]:g} s of waypoint {i - 1}',
                )
            times.append(t)
        return t0 + np.array(times)

    def all_or_none(self, wps: list, key: str) -> bool:
        present = [key in wp for wp in wps]
        if any(present) and not all(present):
            missing = present.index(False)
            raise self.error(
                ('waypoints', missing),
                f'{key!r} is given for some waypoints but not this one (give it for all or none)',
            )
        return all(present)


def _read_source(source) -> tuple[Mapping, str, dict]:
    if isinstance(source, Mapping):
        return source, '<dict>', {}
    if not isinstance(source, str | os.PathLike):
        raise TrajectoryError(
            f'load_trajectory_yaml: expected a path or a mapping, got {type(source).__name__}'
        )
    path = os.fspath(source)
    try:
        with open(path, encoding='utf-8') as f:
            text = f.read()
    except OSError as exc:
        raise TrajectoryError(f'{path}: cannot read trajectory file ({exc})') from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise TrajectoryError(f'{path}: invalid YAML ({exc})') from exc
    if not isinstance(data, Mapping):
        raise TrajectoryError(f'{path}: expected a mapping at the top level')
    return data, path, _line_map(text)


def load_trajectory_yaml(
    source,
    allowed_frames: Sequence[str] = (ODOM_FRAME,),
    *,
    start_pose=None,
    start_q=None,
    start_q_y=None,
    t0: float = 0.0,
) -> TaskTrajectory | JointTrajectory:
    """Load and validate a task or joint trajectory from YAML (docs/trajectories.md).

    Args:
        source: Path of a YAML file, or an already parsed mapping.
        allowed_frames: Frames accepted for ``frame_id``.
        start_pose: Start end-effector pose (4, 4) in the frame, needed for a
            task file with ``relative_to: start`` or ``start_ee``.
        start_q: Start configuration (9,), needed for a joint file with
            ``relative_to: start``.
        start_q_y: Start null-space joint positions (k,), needed for a relative
            task file whose waypoints carry ``null_space`` offsets.
        t0: Added to every waypoint time [s].

    Returns:
        A :class:`TaskTrajectory` (``type: task``) or :class:`JointTrajectory`.

    Raises:
        TrajectoryError: Naming the file, key and line of the first problem.
    """
    data, name, lines = _read_source(source)
    ctx = _Context(name, lines)
    t0 = float(t0)
    if not math.isfinite(t0):
        raise TrajectoryError(f'{name}: t0 {t0} is not finite')
    kind = data.get('type')
    if kind is None:
        raise ctx.error(('type',), "missing required key (expected 'task' or 'joint')")
    ctx.choice(('type',), kind, ('task', 'joint'))
    frame_id = data.get('frame_id', ODOM_FRAME)
    try:
        check_frame(frame_id, allowed_frames)
    except TrajectoryError as exc:
        raise ctx.error(('frame_id',), str(exc)) from exc
    if kind == 'task':
        return _load_task(ctx, data, frame_id, allowed_frames, start_pose, start_q_y, t0)
    return _load_joint(ctx, data, frame_id, allowed_frames, start_q, t0)


def _common(ctx: _Context, data: Mapping) -> tuple[bool, str]:
    hold_final = ctx.boolean(('hold_final',), data.get('hold_final', True))
    boundary = ctx.choice(('boundary',), data.get('boundary', 'clamped'), ('clamped', 'natural'))
    return hold_final, boundary


def _load_task(ctx, data, frame_id, allowed_frames, start_pose, start_q_y, t0) -> TaskTrajectory:
    ctx.mapping((), data, TASK_KEYS)
    hold_final, boundary = _common(ctx, data)
    mode = ctx.choice(('relative_to',), data.get('relative_to', 'none'), RELATIVE_TASK_MODES)
    try:
        joints = check_null_space_joints(data.get('null_space_joints', DEFAULT_NULL_SPACE_JOINTS))
    except TrajectoryError as exc:
        raise ctx.error(('null_space_joints',), str(exc)) from exc
    wps = ctx.waypoint_list(data)
    for i, wp in enumerate(wps):
        ctx.mapping(('waypoints', i), wp, TASK_WAYPOINT_KEYS)
    times = ctx.times(wps, t0)
    has_twist = ctx.all_or_none(wps, 'twist')
    has_accel = ctx.all_or_none(wps, 'accel')
    has_ns = ctx.all_or_none(wps, 'null_space')
    if has_accel and not has_twist:
        raise ctx.error(('waypoints', 0, 'accel'), "'accel' needs 'twist' on every waypoint")
    if mode != 'none':
        if start_pose is None:
            raise ctx.error(('relative_to',), f'relative_to: {mode} needs the caller to pass '
                                              'start_pose')
        T_s = check_poses('start_pose', [start_pose])[0]
    k = len(joints)
    if has_ns and mode != 'none':
        if start_q_y is None:
            raise ctx.error(('waypoints', 0, 'null_space'),
                            'relative null_space offsets need the caller to pass start_q_y')
        q_y_s = np.asarray(start_q_y, dtype=float)
        if q_y_s.shape != (k,) or not np.isfinite(q_y_s).all():
            raise TrajectoryError(f'{ctx.source}: start_q_y must be {k} finite numbers')

    n = len(wps)
    poses = np.zeros((n, 4, 4))
    twists = np.zeros((n, 6)) if has_twist else None
    accels = np.zeros((n, 6)) if has_accel else None
    q_y = np.zeros((n, k)) if has_ns else None
    for i, wp in enumerate(wps):
        base = ('waypoints', i)
        if 'position' not in wp:
            raise ctx.error(base + ('position',), 'missing required key')
        p = ctx.vector(base + ('position',), wp['position'], 3, 'x, y, z in m')
        if 'quaternion_xyzw' in wp:
            q = ctx.vector(base + ('quaternion_xyzw',), wp['quaternion_xyzw'], 4, 'x, y, z, w')
            try:
                R = quaternion_xyzw_to_matrix(q, name='quaternion_xyzw')
            except TrajectoryError as exc:
                raise ctx.error(base + ('quaternion_xyzw',), str(exc)) from exc
        elif mode == 'none':
            raise ctx.error(base + ('quaternion_xyzw',),
                            'missing orientation (required unless relative_to is start/start_ee)')
        else:
            R = np.eye(3)
        tw = ctx.vector(base + ('twist',), wp['twist'], 6, 'vx, vy, vz, wx, wy, wz') if (
            has_twist) else None
        ac = ctx.vector(base + ('accel',), wp['accel'], 6, 'ax, ay, az, alx, aly, alz') if (
            has_accel) else None
        if mode == 'start':
            poses[i, :3, :3] = check_rotation('start orientation', R @ T_s[:3, :3])
            poses[i, :3, 3] = T_s[:3, 3] + p
        elif mode == 'start_ee':
            R_s = T_s[:3, :3]
            poses[i, :3, :3] = check_rotation('start orientation', R_s @ R)
            poses[i, :3, 3] = T_s[:3, 3] + R_s @ p
            if tw is not None:
                tw = np.concatenate((R_s @ tw[:3], R_s @ tw[3:]))
            if ac is not None:
                ac = np.concatenate((R_s @ ac[:3], R_s @ ac[3:]))
        else:
            poses[i, :3, :3] = R
            poses[i, :3, 3] = p
        poses[i, 3, 3] = 1.0
        if tw is not None:
            twists[i] = tw
        if ac is not None:
            accels[i] = ac
        if has_ns:
            q = ctx.vector(base + ('null_space',), wp['null_space'], k,
                           f'rad for arm joints {list(joints)}')
            q_y[i] = q + q_y_s if mode != 'none' else q
    try:
        return TaskTrajectory(
            times, poses, twists=twists, accels=accels, q_y=q_y, null_space_joints=joints,
            hold_final=hold_final, frame_id=frame_id, allowed_frames=allowed_frames,
            boundary=boundary,
        )
    except TrajectoryError as exc:
        raise TrajectoryError(f'{ctx.source}: {exc}') from exc


def _load_joint(ctx, data, frame_id, allowed_frames, start_q, t0) -> JointTrajectory:
    ctx.mapping((), data, JOINT_KEYS)
    hold_final, boundary = _common(ctx, data)
    mode = ctx.choice(('relative_to',), data.get('relative_to', 'none'), RELATIVE_JOINT_MODES)
    unwrap = ctx.boolean(('unwrap',), data.get('unwrap', True))
    if 'names' not in data:
        raise ctx.error(('names',), f'missing required key (the 9 names {GENERALIZED_COORDS})')
    try:
        names = check_names(data['names'])
    except TrajectoryError as exc:
        raise ctx.error(('names',), str(exc)) from exc
    wps = ctx.waypoint_list(data)
    for i, wp in enumerate(wps):
        ctx.mapping(('waypoints', i), wp, JOINT_WAYPOINT_KEYS)
    times = ctx.times(wps, t0)
    has_v = ctx.all_or_none(wps, 'velocities')
    has_a = ctx.all_or_none(wps, 'accelerations')
    if has_a and not has_v:
        raise ctx.error(('waypoints', 0, 'accelerations'),
                        "'accelerations' needs 'velocities' on every waypoint")
    order = [names.index(c) for c in GENERALIZED_COORDS]
    n = len(wps)
    q = np.zeros((n, 9))
    qd = np.zeros((n, 9)) if has_v else None
    qdd = np.zeros((n, 9)) if has_a else None
    for i, wp in enumerate(wps):
        base = ('waypoints', i)
        if 'positions' not in wp:
            raise ctx.error(base + ('positions',), 'missing required key')
        q[i] = ctx.vector(base + ('positions',), wp['positions'], 9, 'one per name')[order]
        if has_v:
            qd[i] = ctx.vector(base + ('velocities',), wp['velocities'], 9, 'one per name')[order]
        if has_a:
            qdd[i] = ctx.vector(base + ('accelerations',), wp['accelerations'], 9,
                                'one per name')[order]
    if mode == 'start':
        if start_q is None:
            raise ctx.error(('relative_to',),
                            'relative_to: start needs the caller to pass start_q')
        q_s = np.asarray(start_q, dtype=float)
        if q_s.shape != (9,) or not np.isfinite(q_s).all():
            raise TrajectoryError(f'{ctx.source}: start_q must be 9 finite numbers')
        c, s = math.cos(q_s[2]), math.sin(q_s[2])
        Rp = np.array(((c, -s), (s, c)))
        q[:, :2] = q[:, :2] @ Rp.T
        q += q_s
        if has_v:
            qd[:, :2] = qd[:, :2] @ Rp.T
        if has_a:
            qdd[:, :2] = qdd[:, :2] @ Rp.T
    try:
        return JointTrajectory(
            times, q, velocities=qd, accelerations=qdd, hold_final=hold_final,
            frame_id=frame_id, allowed_frames=allowed_frames, boundary=boundary, unwrap=unwrap,
        )
    except TrajectoryError as exc:
        raise TrajectoryError(f'{ctx.source}: {exc}') from exc
