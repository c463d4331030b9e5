"""MuJoCo simulation of the rover and the sim_bridge ROS 2 node that stands in for the hardware.

The plant (:class:`RoverPlant`) is ROS-free: import it without rclpy to run a
controller against the simulated rover in one process. The node lives in
:mod:`sim_bridge.node` (``python -m sim_bridge.node``).
"""

from sim_bridge.plant_config import KINOVA_HOME, PlantConfig
from sim_bridge.plant_state import PlantState
from sim_bridge.rover_model import RoverModel, build_rover_model
from sim_bridge.rover_plant import RoverPlant
from sim_bridge.sim_backend import SimBackend
from sim_bridge.terrain import RIGID, SOIL, TERRAINS, Terrain, terrain_from_name

__all__ = [
    'KINOVA_HOME',
    'RIGID',
    'SOIL',
    'TERRAINS',
    'PlantConfig',
    'PlantState',
    'RoverModel',
    'RoverPlant',
    'SimBackend',
    'Terrain',
    'build_rover_model',
    'terrain_from_name',
]
