"""The launch file starts installed executables with parameter files that exist.

The structural checks run everywhere (the file is parsed, not executed). Where
launch_ros imports (a full ROS 2 install), the launch description is also
built and its nodes inspected.
"""

import ast
import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
LAUNCH = ROOT / 'launch' / 'rover_wbc_sim.launch.py'


def _registered_executables():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == 'ENTRY_POINTS' for t in node.targets
        ):
            return {ast.literal_eval(e).split('=')[0].strip() for e in node.value.elts}
    return set()


def _keyword_strings(name):
    """Return the string constants passed as keyword `name` anywhere in the launch file."""
    tree = ast.parse(LAUNCH.read_text())
    return [kw.value.value for call in ast.walk(tree) if isinstance(call, ast.Call)
            for kw in call.keywords
            if kw.arg == name and isinstance(kw.value, ast.Constant)]


def test_launch_file_names_registered_executables():
    executables = _keyword_strings('executable')
    assert executables == ['sim_bridge', 'wbc_node'], executables
    missing = set(executables) - _registered_executables()
    assert not missing, f'launch file starts executables setup.py does not register: {missing}'


def test_launch_file_parameter_files_exist():
    text = LAUNCH.read_text()
    assert "'sim_bridge.yaml'" in text
    assert (ROOT / 'config' / 'sim_bridge.yaml').is_file()
    default_config = [v for v in _keyword_strings('default_value') if v.endswith('.yaml')]
    assert default_config, 'no default controller parameter file'
    for name in default_config:
        assert (ROOT / 'config' / name).is_file(), f'config/{name} missing'


@pytest.mark.skipif(importlib.util.find_spec('launch_ros') is None,
                    reason='launch_ros is not installed (it is not on the package index; '
                           'it comes with an apt-installed ROS 2 Jazzy)')
def test_launch_description_builds():
    spec = importlib.util.spec_from_file_location('rover_wbc_sim_launch', LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    names = [type(e).__name__ for e in description.entities]
    assert names.count('DeclareLaunchArgument') == 3
    assert 'OpaqueFunction' in names
