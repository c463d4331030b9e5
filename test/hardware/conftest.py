"""Shared fixtures of the hardware-bridge tests (EtherCAT and CAN); append, do not reorder."""

from __future__ import annotations

import dataclasses
import os
import sys

import pytest

_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)   # the emulators and their esc_* helpers live here


# ---------------------------------------------------------------------------- EtherCAT ----
@pytest.fixture(scope='session')
def ethercat_config():
    """Return the repository's config/ethercat_bus.yaml, validated."""
    from rover_wbc.hardware.ethercat.bus_config import default_config_path, load_bus_config

    return load_bus_config(default_config_path())


@pytest.fixture(scope='session')
def ethercat_emulated_config(ethercat_config):
    """Return the bus configuration for the emulator: the repository's, 20 ms receive timeout.

    The long receive timeout keeps a stall of the shared test machine from
    losing frames (a lost frame counts as a wrong working counter); a dropped
    slave still returns every frame, so the fault tests are not slowed down.
    """
    return dataclasses.replace(ethercat_config, receive_timeout_us=20000)


@pytest.fixture(scope='session')
def ethercat_netns_ok():
    """Skip unless a network namespace with a veth pair can be created (root, iproute2)."""
    from ethercat_emulator import netns_unavailable_reason

    reason = netns_unavailable_reason()
    if reason:
        pytest.skip(reason)
    return True


@pytest.fixture
def ethercat_bus_factory(ethercat_netns_ok):
    """Yield ``make(specs) -> EmulatedBus``; every bus made is closed (netns deleted) after."""
    from ethercat_emulator import EmulatedBus

    made = []

    def make(specs):
        bus = EmulatedBus(specs)
        made.append(bus)
        return bus

    yield make
    for bus in made:
        bus.close()
