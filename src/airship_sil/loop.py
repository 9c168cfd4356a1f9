"""The closed loop in one process, stepping exactly as the node graph does (no ROS).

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

from airship_controller.smc import ControllerConfig, SlidingModeController, load_controller_config
from airship_controller.trajectory import TrajectoryGenerator, make_trajectory
from airship_estimator.ukf import LumpedUncertaintyObserver, ObserverConfig, load_observer_config
from airship_sim.plant import Plant
from airship_sim.scenario import Scenario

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

    def save(self, path: Path) -> None:
        """Write the signals to a compressed .npz file."""
        np.savez_compressed(path, **self.signals)


def run_closed_loop(scenario: Scenario, controller_config: ControllerConfig,
                    observer_config: ObserverConfig,
                    progress: Callable[[float], None] | None = None) -> RunLog:
    """Fly `scenario` with the controller and observer cores; the log of every step."""
    plant = Plant(scenario)
    trajectory: TrajectoryGenerator = make_trajectory(scenario.trajectory)
    observer = LumpedUncertaintyObserver(plant.vehicle, observer_config)
    controller = SlidingModeController(plant.vehicle, controller_config)
    log = RunLog.allocate(controller_config.kind, scenario.steps, trajectory.observation_points)
    s = log.signals
    report_every = max(1, round(1.0 / scenario.step_s))
    start = time.perf_counter()
    for k in range(scenario.steps):
        odometry = plant.measured_odometry()
        reference = trajectory.reference(odometry.t)
        estimate = observer.observe(odometry.t, odometry.eta, odometry.nu, odometry.std)
        output = controller.command(odometry.t, estimate.eta, estimate.nu, reference,
                                    estimate.lumped_uncertainty)
        observer.command(output.command)
        s['t'][k] = odometry.t
        s['true_eta'][k] = plant.x[:6]
        s['true_nu'][k] = plant.x[6:12]
        s['measured_eta'][k] = odometry.eta
        s['measured_nu'][k] = odometry.nu
        s['reference_eta'][k] = reference.eta
        s['reference_eta_dot'][k] = reference.eta_dot
        s['controller_eta_d'][k] = output.eta_d
        s['estimate_eta'][k] = estimate.eta
        s['estimate_nu'][k] = estimate.nu
        s['estimate_lumped_uncertainty'][k] = estimate.lumped_uncertainty
        s['estimate_lumped_uncertainty_std'][k] = np.sqrt(np.diag(estimate.lumped_uncertainty_covariance))
        s['true_lumped_uncertainty'][k] = plant.true_lumped_uncertainty()
        s['command'][k] = output.command
        s['applied'][k] = plant.applied_actuators()
        s['wrench'][k] = output.wrench
        s['sliding_surface'][k] = output.sliding_surface
        s['tracking_error'][k] = output.tracking_error
        s['saturated'][k] = output.saturated
        plant.step(output.command)
        if progress is not None and k % report_every == 0:
            progress(plant.t)
    log.wall_time_s = time.perf_counter() - start
    log.covariance_resets = observer.covariance_resets
    return log


def run_scenario(scenario: Scenario, controller: str,
                 progress: Callable[[float], None] | None = None) -> RunLog:
    """Fly `scenario` with the packaged parameters and controller kind `smc` or `usmc`."""
    config = load_controller_config(kind=controller)
    return run_closed_loop(scenario, config, load_observer_config(), progress)
