"""After the colcon build, executables and messages are where ROS expects them."""

import ast
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
INSTALL = ROOT / 'install'


def registered_executables() -> list:
    """Return the console-script names registered in setup.py."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == 'ENTRY_POINTS' for t in node.targets
        ):
            return [ast.literal_eval(e).split('=')[0].strip() for e in node.value.elts]
    raise AssertionError('setup.py has no ENTRY_POINTS list')


@pytest.fixture(scope='module')
def install():
    if not (INSTALL / 'setup.bash').is_file():
        pytest.skip('no install/ yet: run scripts/setup_env.sh')
    return INSTALL


def test_colcon_sees_both_packages():
    env = dict(os.environ, COLCON_DEFAULTS_FILE=str(ROOT / 'colcon_defaults.yaml'))
    out = subprocess.run(['colcon', 'list'], cwd=ROOT, env=env, capture_output=True,
                         text=True, check=True).stdout
    rows = {line.split()[0]: line.split()[-1] for line in out.splitlines() if line.strip()}
    assert rows.get('rover_wbc') == '(ros.ament_python)', out
    assert rows.get('rover_wbc_msgs') == '(ros.ament_cmake)', out


def test_executables_are_where_ros2_run_looks(install):
    lib = install / 'rover_wbc' / 'lib' / 'rover_wbc'
    for name in registered_executables():
        exe = lib / name
        assert exe.is_file(), f'{exe} missing: ros2 run rover_wbc {name} would fail'
        assert os.access(exe, os.X_OK), f'{exe} is not executable'


def test_config_is_installed(install):
    share = install / 'rover_wbc' / 'share' / 'rover_wbc'
    assert (share / 'package.xml').is_file()
    for path in (ROOT / 'config').rglob('*.yaml'):
        rel = path.relative_to(ROOT)
        assert (share / rel).is_file(), f'{rel} not installed into share/rover_wbc'


def test_messages_import_after_sourcing_the_overlay(install):
    script = (f'source {install}/setup.bash && python -c '
              '"import rover_wbc_msgs.msg as m, rover_wbc_msgs.srv as s; '
              'print(m.TaskTrajectory.__name__, s.SetPlatformMode.__name__)"')
    out = subprocess.run(['bash', '-c', script], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert 'TaskTrajectory SetPlatformMode' in out.stdout
