"""Install rover_wbc (ament_python): the core library, the bridges and the nodes."""

import glob
import os

from setuptools import find_packages, setup

PACKAGE = 'rover_wbc'


def data_tree(folder):
    """Return (share/rover_wbc/<dir>, [files]) pairs for every file under folder."""
    pairs = {}
    for path in glob.glob(os.path.join(folder, '**', '*'), recursive=True):
        if os.path.isfile(path):
            target = os.path.join('share', PACKAGE, os.path.dirname(path))
            pairs.setdefault(target, []).append(path)
    return sorted(pairs.items())


# Console scripts: each is a real executable (ros2 run rover_wbc <name>).
ENTRY_POINTS = [
    'wbc_node = rover_wbc.nodes.wbc_node:main',
    'sim_bridge = sim_bridge.node:main',
    'hardware_bridge = rover_wbc.hardware.bridge.hardware_bridge_node:main',
    'goal_sender = rover_wbc.tools.goal_sender:main',
]

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(include=['rover_wbc', 'rover_wbc.*', 'sim_bridge', 'sim_bridge.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        *data_tree('config'),
        *data_tree('launch'),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='rover_wbc maintainers',
    maintainer_email='maintainers@example.com',
    description='Passivity-based whole-body controller for a planetary rover with an arm.',
    license='BSD-3-Clause',
    tests_require=['pytest'],
    entry_points={'console_scripts': ENTRY_POINTS},
)
