"""Shared fixtures: the default vehicle and its nominal parameter record."""

from __future__ import annotations

import numpy as np
import pytest

from airship_sim import model
from airship_sim.vehicle import Vehicle, load_vehicle


@pytest.fixture(scope='session')
def vehicle() -> Vehicle:
    return load_vehicle()


@pytest.fixture(scope='session')
def params(vehicle: Vehicle) -> np.void:
    return model.plant_params(vehicle)
