"""The controller node (SMC or USMC, the `kind` parameter).

Step when the state estimate, the lumped uncertainty estimate and the reference of one stamp
are in: the actuator command, the commanded wrench and the controller state, stamped alike.
Inputs that do not decode, hold NaN or infinite values, or (the reference) a rotation that is not
a unit quaternion are rejected by the runtime and counted, never stepped on.
With the runtime's watchdog (`watchdog_timeout_s` > 0, for telemetry) it commands the safe state
(thrust off, surfaces neutral) while no input comes. Parameters: the controller's (see
params/controller.yaml), `vehicle` and the graph parameters of the runtime.
"""

from __future__ import annotations

from typing import Any, NoReturn

import numpy as np

from airship_controller.smc import ControllerConfig, SlidingModeController, load_controller_config
from airship_model.vehicle import Vehicle, load_vehicle
from airship_msgs import contract
from airship_runtime.step import Arrays

#: The watchdog's command: thrust off, surfaces neutral.
SAFE_COMMAND = np.zeros(6)


class ControllerStep:
    """The controller core as a step."""

    def __init__(self, vehicle: Vehicle, config: ControllerConfig) -> None:
        self.config = config
        self.kind = self.config.kind
        self.controller = SlidingModeController(vehicle, self.config)
        SlidingModeController.compile(vehicle, self.config)
        self._steps = 0
        self._saturated_steps = 0

    @classmethod
    def from_parameters(cls, settings: dict[str, Any]) -> ControllerStep:
        vehicle = load_vehicle(settings.pop('vehicle', 'default'))
        return cls(vehicle, load_controller_config(**settings))

    def step(self, stamp: int, inputs: dict[str, Arrays]) -> dict[str, Arrays]:
        estimate = inputs[contract.ESTIMATE_ODOM.name]
        reference = inputs[contract.REFERENCE.name]
        rows, saturated, any_saturated = self.controller.command_rows(
            stamp, estimate['eta'], estimate['nu'], reference['eta'], reference['eta_dot'],
            reference['eta_ddot'],
            inputs[contract.ESTIMATE_LUMPED_UNCERTAINTY.name]['lumped_uncertainty'])
        self._steps += 1
        self._saturated_steps += any_saturated
        command, wrench, sliding_surface, tracking_error, eta_d = rows
        return {contract.ACTUATORS.name: {'u': command},
                contract.WRENCH.name: {'wrench': wrench},
                contract.CONTROLLER_STATE.name: {
                    'sliding_surface': sliding_surface, 'tracking_error': tracking_error,
                    'eta_d': eta_d, 'saturated': saturated}}

    def safe_outputs(self) -> dict[str, Arrays]:
        return {contract.ACTUATORS.name: {'u': SAFE_COMMAND}}

    def status(self) -> dict[str, object]:
        return {'controller': self.kind,
                'saturated_fraction': f'{self._saturated_steps / max(self._steps, 1):.3f}'}


def main() -> NoReturn:
    """Console entry: `python -m airship_controller.node --ros-args --params-file FILE`."""
    from airship_runtime.ros import main as run_node

    run_node('controller', ControllerStep.from_parameters)


if __name__ == '__main__':
    main()
