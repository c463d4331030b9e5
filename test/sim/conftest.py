"""Fixtures of the simulator tests: one MuJoCo rover per session, reset for each test."""

import pytest

from sim_bridge import RIGID, PlantConfig, RoverPlant


@pytest.fixture(scope='session')
def shared_plant() -> RoverPlant:
    """Build the default rover plant (rigid ground) once per test session."""
    return RoverPlant(config=PlantConfig())


@pytest.fixture()
def plant(shared_plant) -> RoverPlant:
    """Return the shared plant, reset to its start state on rigid ground."""
    shared_plant.set_terrain(RIGID)
    shared_plant.reset()
    yield shared_plant
    shared_plant.set_terrain(RIGID)
