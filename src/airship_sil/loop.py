"""The closed loop in one process: the graph's step functions and join rules, without ROS.

Step k at t_k = k h: the plant reports odometry of t_k; the trajectory gives the reference of t_k;
the observer predicts from t_k-1 with the command of step k-1 and updates with the odometry; the
controller answers with the command of step k; the plant integrates to t_k+1 with it.
Every signal of every step is logged in the cores' frames (NED, FRD, SI).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from airship_controller.node import ControllerStep
from airship_controller.smc import ControllerConfig, load_controller_config
from airship_controller.trajectory import TrajectoryGenerator
from airship_controller.trajectory_node import TrajectoryStep
from airship_estimator.node import ObserverStep
from airship_estimator.ukf import ObserverConfig, load_observer_config
from airship_model.scenario import Scenario
from airship_runtime.inprocess import run_in_process
from airship_runtime.step import Step
from airship_runtime.topology import topology
from airship_sil.runlog import SOURCES_OF_SIGNALS, RunLog, wrap_pose_angles
from airship_sim.node import SimulatorStep


def loop_steps(scenario: Scenario, controller_config: ControllerConfig,
               observer_config: ObserverConfig) -> dict[str, Step]:
    """The step functions of the simulation graph's nodes, by node name."""
    simulator = SimulatorStep(scenario)
    vehicle = simulator.plant.vehicle
    return {'simulator': simulator, 'observer': ObserverStep(vehicle, observer_config),
            'controller': ControllerStep(vehicle, controller_config),
            'trajectory_generator': TrajectoryStep(scenario)}


def run_closed_loop(scenario: Scenario, controller_config: ControllerConfig,
                    observer_config: ObserverConfig,
                    progress: Callable[[float], None] | None = None) -> RunLog:
    """Fly `scenario` through the graph's steps and join rules in this process; the log of
    every step."""
    steps = loop_steps(scenario, controller_config, observer_config)
    trajectory: TrajectoryGenerator = steps['trajectory_generator'].trajectory
    log = RunLog.allocate(controller_config.kind, scenario.steps, trajectory.observation_points)
    period_ns = round(scenario.step_s * 1e9)
    report_every = max(1, round(1.0 / scenario.step_s))
    columns: dict[str, list[tuple[np.ndarray, str]]] = {}
    for signal, (topic, key) in SOURCES_OF_SIGNALS.items():
        columns.setdefault(topic, []).append((log.signals[signal], key))

    def record(topic: str, stamp: int, arrays: dict[str, np.ndarray]) -> None:
        k = stamp // period_ns
        for column, key in columns.get(topic, ()):
            column[k] = arrays[key]
        if topic == '/clock':
            log.signals['t'][k] = stamp / 1e9
            if progress is not None and k % report_every == 0:
                progress(stamp / 1e9)

    start = time.perf_counter()
    run_in_process(topology('simulator', retimed=scenario.reference_retiming.enabled), steps,
                   record)
    log.wall_time_s = time.perf_counter() - start
    wrap_pose_angles(log.signals)
    log.covariance_resets = steps['observer'].observer.covariance_resets
    return log


def run_scenario(scenario: Scenario, controller: str,
                 progress: Callable[[float], None] | None = None) -> RunLog:
    """Fly `scenario` with the packaged parameters and controller kind `smc` or `usmc`."""
    config = load_controller_config(kind=controller)
    return run_closed_loop(scenario, config, load_observer_config(), progress)
