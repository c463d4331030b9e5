"""package.xml declares every ROS package and Python library the code imports.

Every module under rover_wbc/, sim_bridge/ and launch/ is parsed (not imported)
and its top-level imports are classified: standard library, this project,
a ROS package (known to the ament index of the active environment), or a
third-party Python library. ROS packages must appear as a dependency in
package.xml; third-party libraries must appear in package.xml (by rosdep key)
and be pinned in requirements/python.txt.
"""

import ast
import os
import pathlib
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SOURCE_DIRS = ('rover_wbc', 'sim_bridge', 'launch')
PROJECT = {'rover_wbc', 'sim_bridge', 'rover_wbc_msgs'}
# Test fixtures that the benchmark scripts load from a source checkout (they
# say so when run from an install): project code, not a dependency.
SOURCE_TREE_FIXTURES = {p.stem for p in (ROOT / 'test').rglob('*.py')}

# Python import name -> (rosdep key in package.xml, pip name in requirements/python.txt).
PYTHON_LIBS = {
    'numpy': ('python3-numpy', 'numpy'),
    'yaml': ('python3-yaml', 'PyYAML'),
    'scipy': ('python3-scipy', 'scipy'),
    'matplotlib': ('python3-matplotlib', 'matplotlib'),
    'can': ('python3-can', 'python-can'),
    'canopen': ('python3-canopen-pip', 'canopen'),
    'pinocchio': ('pinocchio', 'pin'),
    'mujoco': ('python3-mujoco-pip', 'mujoco'),
    'pysoem': ('python3-pysoem-pip', 'pysoem'),
    'mcap': ('python3-mcap-pip', 'mcap'),
}
# ROS Python packages whose import name is their package name; the ament index
# of the environment decides for anything else.
KNOWN_ROS = {'rclpy', 'launch', 'launch_ros', 'launch_testing', 'ament_index_python'}


def ros_packages_in_index() -> set:
    """Return the package names registered in every prefix of AMENT_PREFIX_PATH."""
    names = set()
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        index = pathlib.Path(prefix, 'share', 'ament_index', 'resource_index', 'packages')
        if index.is_dir():
            names.update(p.name for p in index.iterdir())
    return names


def declared_dependencies() -> set:
    """Return every dependency name in package.xml."""
    tree = ET.parse(ROOT / 'package.xml')
    tags = ('depend', 'exec_depend', 'build_depend', 'test_depend', 'buildtool_depend')
    return {e.text.strip() for tag in tags for e in tree.getroot().iter(tag)}


def pinned_requirements() -> set:
    """Return the lower-cased distribution names pinned in requirements/python.txt."""
    names = set()
    for line in (ROOT / 'requirements' / 'python.txt').read_text().splitlines():
        line = line.split('#')[0].strip()
        if line:
            names.add(line.split('==')[0].split('[')[0].strip().lower())
    return names


def imported_modules(path: pathlib.Path) -> set:
    """Return the top-level module names that a source file imports."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name.split('.')[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split('.')[0])
    return names


def source_files():
    """Yield every Python source file of the installed packages and launch files."""
    for d in SOURCE_DIRS:
        yield from sorted((ROOT / d).rglob('*.py'))


def classify(module: str, ros_index: set) -> str:
    """Return 'stdlib', 'project', 'ros', 'python' or 'unknown' for an import name."""
    if module in sys.stdlib_module_names or module == '__future__':
        return 'stdlib'
    if module in PROJECT or module in SOURCE_TREE_FIXTURES:
        return 'project'
    if module in KNOWN_ROS or module in ros_index:
        return 'ros'
    if module in PYTHON_LIBS:
        return 'python'
    return 'unknown'


def check_imports(files, declared, pinned, ros_index):
    """Return a list of human-readable problems with the imports of files."""
    problems = []
    for path in files:
        rel = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
        for module in sorted(imported_modules(path)):
            kind = classify(module, ros_index)
            if kind == 'ros' and module not in declared:
                problems.append(f'{rel}: imports ROS package {module!r}, '
                                'not declared in package.xml')
            elif kind == 'python':
                key, pip_name = PYTHON_LIBS[module]
                if key not in declared:
                    problems.append(f'{rel}: imports {module!r}; add <exec_depend>{key}'
                                    '</exec_depend> to package.xml')
                if pip_name.lower() not in pinned:
                    problems.append(f'{rel}: imports {module!r}; pin {pip_name} in '
                                    'requirements/python.txt')
            elif kind == 'unknown':
                problems.append(f'{rel}: imports {module!r}, which is neither the standard '
                                'library, a ROS package nor a known dependency')
    return problems


def test_every_import_is_declared():
    problems = check_imports(source_files(), declared_dependencies(), pinned_requirements(),
                             ros_packages_in_index())
    assert not problems, '\n'.join(problems)


def test_an_undeclared_ros_import_is_caught(tmp_path):
    """The check fails for a module importing a ROS package package.xml lacks."""
    ros_index = ros_packages_in_index()
    if 'tf2_msgs' not in ros_index:
        ros_index = ros_index | {'tf2_msgs'}
    bad = tmp_path / 'bad.py'
    bad.write_text('import rclpy\nfrom tf2_msgs.msg import TFMessage\nimport numpy\n')
    problems = check_imports([bad], declared_dependencies(), pinned_requirements(), ros_index)
    assert any("'tf2_msgs'" in p and 'package.xml' in p for p in problems), problems
    assert not any("'rclpy'" in p or "'numpy'" in p for p in problems), problems


def test_ros_packages_are_found_in_the_index():
    """The environment's ament index knows the ROS packages the code uses."""
    index = ros_packages_in_index()
    if not index:
        pytest.skip('AMENT_PREFIX_PATH is not set: source scripts/env.sh')
    for name in ('rclpy', 'sensor_msgs', 'nav_msgs', 'rover_wbc_msgs'):
        assert name in index, f'{name} missing from the ament index'
