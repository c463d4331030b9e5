"""Fixtures of the wbc_node tests: a seeded generator, ROS set-up, subprocess helpers."""

import os

import numpy as np
import pytest


@pytest.fixture()
def rng() -> np.random.Generator:
    """Return a seeded random generator (deterministic tests)."""
    return np.random.default_rng(20261213)


@pytest.fixture(scope='module')
def ros_domain(request):
    """Set a ROS_DOMAIN_ID private to this test module (from the pid and the module name)."""
    seed = sum(ord(c) for c in request.module.__name__)
    domain = 1 + (os.getpid() * 7 + seed) % 100
    old = os.environ.get('ROS_DOMAIN_ID')
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    yield domain
    if old is None:
        os.environ.pop('ROS_DOMAIN_ID', None)
    else:
        os.environ['ROS_DOMAIN_ID'] = old
