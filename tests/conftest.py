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


@pytest.fixture(scope='session')
def expected_scheduling() -> str:
    """What a graph's node reports as its scheduler: SCHED_FIFO at the runner's priority where
    this machine grants it (a child process tries), else SCHED_OTHER."""
    import subprocess
    import sys

    from airship_sil.graph import RT_PRIORITY

    probe = f'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param({RT_PRIORITY}))'
    child = subprocess.run([sys.executable, '-c', probe], check=False, capture_output=True,
                           timeout=60)
    granted = child.returncode == 0
    return f'SCHED_FIFO {RT_PRIORITY}' if granted else 'SCHED_OTHER'
