"""Shared fixtures: the default vehicle and its nominal parameter record; ROS domain ids; the
command line in a process of its own, stopped by the test."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import time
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


#: `stopped_command(args, ready, stop, wait)` -> (exit code, stderr, seconds from the stop).
StoppedCommand = Callable[..., tuple[int, str, float]]


@pytest.fixture
def stopped_command() -> StoppedCommand:
    """`airship-sil ARGS` in a process of its own, as a user runs it; once `ready()` holds
    (checked after each `wait()`, for 120 s at most), `stop(process)` (a signal, a node
    killed). Its exit code, its stderr and the seconds from the stop to its exit; the process
    is killed if the test fails first."""
    def run(args: list[str], ready: Callable[[], bool],
            stop: Callable[[subprocess.Popen[str]], None],
            wait: Callable[[], None] = lambda: time.sleep(0.02)) -> tuple[int, str, float]:
        process = subprocess.Popen([sys.executable, '-m', 'airship_sil.cli', *args],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 120
            while not ready():
                assert time.monotonic() < deadline, 'the command did not get going'
                assert process.poll() is None, process.communicate()[1]
                wait()
            stop(process)
            stopped = time.monotonic()
            _, stderr = process.communicate(timeout=60)
            return process.returncode, stderr, time.monotonic() - stopped
        finally:
            if process.poll() is None:
                process.kill()
                process.communicate()
    return run
