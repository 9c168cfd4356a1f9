"""Shared fixtures: the default vehicle and its nominal parameter record; ROS domain ids."""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable

import numpy as np
import pytest

from airship_model import model
from airship_model.vehicle import Vehicle, load_vehicle


@pytest.fixture(scope='session')
def vehicle() -> Vehicle:
    return load_vehicle()


@pytest.fixture(scope='session')
def params(vehicle: Vehicle) -> np.void:
    return model.plant_params(vehicle)


@pytest.fixture(scope='session')
def domain_ids() -> Callable[[], int]:
    """A new ROS domain id per call: 100-219, 8 per test session, the block chosen by the
    process id so that two sessions on one machine do not meet."""
    ids = itertools.count(100 + (os.getpid() % 15) * 8)
    return lambda: next(ids)
