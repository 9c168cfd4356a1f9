"""The closed loop in one process: the graph's step functions and join rules, without ROS.

Step k at t_k = k h: the plant reports odometry of t_k; the trajectory gives the reference of t_k;
the observer predicts from t_k-1 with the command of step k-1 and updates with the odometry; the
controller answers with the command of step k; the plant integrates to t_k+1 with it.
Every signal of every step is logged in the cores' frames (NED, FRD, SI).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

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
from airship_sim.node import SimulatorStep

#: Logged signals and their widths; all in the cores' frames and SI units.
SIGNALS = {
    't': 1,
    'true_eta': 6, 'true_nu': 6, 'measured_eta': 6, 'measured_nu': 6,
    'reference_eta': 6, 'reference_eta_dot': 6, 'controller_eta_d': 6,
    'estimate_eta': 6, 'estimate_nu': 6,
    'estimate_lumped_uncertainty': 6, 'estimate_lumped_uncertainty_std': 6,
    'true_lumped_uncertainty': 6,
    'command': 6, 'applied': 6, 'wrench': 6, 'sliding_surface': 6, 'tracking_error': 6,
    'saturated': 6,
}


@dataclass
class RunLog:
    """Signals of one run, one row per step (arrays of shape (steps, width))."""

    controller: str
    signals: dict[str, np.ndarray]
    observation_points: dict[str, float]
    wall_time_s: float = 0.0
    covariance_resets: int = 0
    extra: dict[str, object] = field(default_factory=dict)

    @classmethod
    def allocate(cls, controller: str, steps: int, observation_points: dict[str, float]) -> RunLog:
        signals = {name: np.zeros((steps, width)) for name, width in SIGNALS.items()}
        return cls(controller, signals, observation_points)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def tracked_from(self) -> str:
        """Whose pose the tracking errors are of: 'truth' (simulated runs), or 'estimate' (the
        observer's, for bags of real flights, which have no truth)."""
        return str(self.extra.get('tracked_from', 'truth'))

    def tracked_eta(self) -> np.ndarray:
        """The pose (NED, rad) that tracking is judged on: true, or estimated (see
        `tracked_from`)."""
        return self['true_eta'] if self.tracked_from == 'truth' else self['estimate_eta']

    def save(self, path: Path) -> None:
        """Write the signals to a compressed .npz file."""
        np.savez_compressed(path, **self.signals)


#: Where each logged signal comes from: (topic, array of its decoded message). The in-process
#: loop and the bag reader both fill the log through this table.
SOURCES_OF_SIGNALS: dict[str, tuple[str, str]] = {
    'true_eta': ('truth/odom', 'eta'), 'true_nu': ('truth/odom', 'nu'),
    'measured_eta': ('odom', 'eta'), 'measured_nu': ('odom', 'nu'),
    'reference_eta': ('reference', 'eta'), 'reference_eta_dot': ('reference', 'eta_dot'),
    'controller_eta_d': ('control/state', 'eta_d'),
    'estimate_eta': ('estimate/odom', 'eta'), 'estimate_nu': ('estimate/odom', 'nu'),
    'estimate_lumped_uncertainty': ('estimate/lumped_uncertainty', 'lumped_uncertainty'),
    'estimate_lumped_uncertainty_std': ('estimate/lumped_uncertainty', 'std'),
    'true_lumped_uncertainty': ('truth/lumped_uncertainty', 'lumped_uncertainty'),
    'command': ('control/actuators', 'u'), 'applied': ('actuators/applied', 'u'),
    'wrench': ('control/wrench', 'wrench'),
    'sliding_surface': ('control/state', 'sliding_surface'),
    'tracking_error': ('control/state', 'tracking_error'),
    'saturated': ('control/state', 'saturated'),
}
#: Signals of poses whose angles are logged wrapped to [-pi, pi) (the trajectory's heading is
#: continuous; a quaternion on the wire is not).
WRAPPED_POSES = ('reference_eta', 'controller_eta_d')


def wrap_pose_angles(signals: dict[str, np.ndarray]) -> None:
    """Wrap the angle columns of WRAPPED_POSES in place."""
    for name in WRAPPED_POSES:
        signals[name][:, 3:6] = (signals[name][:, 3:6] + np.pi) % (2.0 * np.pi) - np.pi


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
