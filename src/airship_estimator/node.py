"""The lumped-uncertainty observer node (UKF).

Step at the stamp of each odometry: the command answering the previous odometry (lockstep; the
newest command in real time and telemetry) goes to the core, then the odometry is fused; the
state estimate and the lumped uncertainty estimate go out stamped like the odometry. Odometry
that does not decode, holds NaN or infinite values, a non-unit quaternion, other frames than
odom/base_link, or a stamp not after the last one is rejected by the runtime and counted.
Parameters: the observer's (see params/observer.yaml), `vehicle` (name or path) and the graph
parameters of the runtime.
"""

from __future__ import annotations

from typing import Any, NoReturn

from airship_estimator.ukf import (
    LumpedUncertaintyObserver,
    ObserverConfig,
    ObserverEstimate,
    load_observer_config,
)
from airship_model.vehicle import Vehicle, load_vehicle
from airship_msgs import contract
from airship_runtime.step import Arrays


class ObserverStep:
    """The observer core as a step."""

    def __init__(self, vehicle: Vehicle, config: ObserverConfig) -> None:
        self.observer = LumpedUncertaintyObserver(vehicle, config)
        self._estimate: ObserverEstimate | None = None
        LumpedUncertaintyObserver.compile(vehicle, self.observer.config)

    @classmethod
    def from_parameters(cls, settings: dict[str, Any]) -> ObserverStep:
        vehicle = load_vehicle(settings.pop('vehicle', 'default'))
        return cls(vehicle, load_observer_config(**settings))

    def step(self, stamp: int, inputs: dict[str, Arrays]) -> dict[str, Arrays]:
        command = inputs.get(contract.ACTUATORS.name)
        if command is not None:
            self.observer.command(command['u'])
        odometry = inputs[contract.ODOM.name]
        estimate = self.observer.observe(stamp, odometry['eta'], odometry['nu'], odometry['std'])
        self._estimate = estimate
        return {contract.ESTIMATE_ODOM.name: {
                    'eta': estimate.eta, 'nu': estimate.nu,
                    'covariance': estimate.state_covariance},
                contract.ESTIMATE_LUMPED_UNCERTAINTY.name: {
                    'lumped_uncertainty': estimate.lumped_uncertainty,
                    'covariance': estimate.lumped_uncertainty_covariance}}

    def prepare(self) -> None:
        """The prediction for the next odometry, made while it is on its way."""
        self.observer.predict_ahead()

    def status(self) -> dict[str, object]:
        estimate = self._estimate
        return {'innovation_nis': f'{estimate.innovation_nis if estimate else 0.0:.2f}',
                'covariance_resets': estimate.covariance_resets if estimate else 0}


def main() -> NoReturn:
    """Console entry: `python -m airship_estimator.node --ros-args --params-file FILE`."""
    from airship_runtime.ros import main as run_node

    run_node('observer', ObserverStep.from_parameters)


if __name__ == '__main__':
    main()
