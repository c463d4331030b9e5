"""Shared fixtures for the core (ROS-free) tests."""

import numpy as np
import pytest

from rover_wbc.description import RobotDescription, RoverGeometry


@pytest.fixture(scope='session')
def geometry() -> RoverGeometry:
    """Return the default rover geometry."""
    return RoverGeometry()


@pytest.fixture(scope='session')
def description(geometry) -> RobotDescription:
    """Return the robot description of the default geometry."""
    return RobotDescription(geometry)


@pytest.fixture()
def rng() -> np.random.Generator:
    """Return a seeded random generator (deterministic tests)."""
    return np.random.default_rng(20261213)


# --- whole-body model and controller fixtures (dynamics/controller engineer) ---


@pytest.fixture(scope='session')
def wb_model(description):
    """Return a WholeBodyModel of the default description (shared: call update first)."""
    from rover_wbc.whole_body_model import WholeBodyModel

    return WholeBodyModel(description)
