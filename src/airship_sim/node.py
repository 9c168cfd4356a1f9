"""The plant simulator node: the graph's clock.

A source step: at t_k = k h it integrates the plant from t_k-1 with the command answering t_k-1
(the newest command in real time; none before the first; a command with NaN or infinite values
is rejected by the runtime and counted, never flown), then reports the measured odometry, the
truth and the applied actuators of t_k. The runtime publishes /clock and these, and
finishes after the scenario's last step. Parameters: `scenario` (packaged name or path),
optional `duration_s` and `seed` overrides, and the graph parameters of the runtime.
"""

from __future__ import annotations

from typing import Any, NoReturn

import numpy as np

from airship_model.scenario import Scenario, load_scenario
from airship_msgs import contract
from airship_runtime.step import Arrays
from airship_sim.plant import Plant


class SimulatorStep:
    """The plant core as the graph's source."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.plant = Plant(scenario)
        self.period_ns = round(self.scenario.step_s * 1e9)
        self._held = np.zeros(6)                         # real time: thrust off until commanded
        Plant.compile(self.scenario)

    @classmethod
    def from_parameters(cls, settings: dict[str, Any]) -> SimulatorStep:
        overrides = {key: settings.pop(key) for key in ('duration_s', 'seed') if key in settings}
        return cls(load_scenario(settings.pop('scenario', 'paper'), **overrides))

    def next_stamp(self, last: int | None) -> int:
        """t_k = k h, exact ns."""
        return 0 if last is None else last + self.period_ns

    def step(self, stamp: int, inputs: dict[str, Arrays]) -> dict[str, Arrays] | None:
        plant = self.plant
        command = inputs.get(contract.ACTUATORS.name)
        if command is not None:
            self._held = command['u']
        if stamp > 0:
            plant.step(self._held)
        if plant.k >= self.scenario.steps:
            return None
        measured = plant.measured_odometry()
        return {contract.CLOCK.name: {},
                contract.ODOM.name: {'eta': measured.eta, 'nu': measured.nu, 'std': measured.std},
                contract.TRUTH_ODOM.name: {'eta': plant.x[:6], 'nu': plant.x[6:12],
                                           'std': np.zeros(12)},
                contract.TRUTH_LUMPED_UNCERTAINTY.name: {
                    'lumped_uncertainty': plant.true_lumped_uncertainty(), 'std': np.zeros(6)},
                contract.APPLIED.name: {'u': plant.applied_actuators()}}

    def status(self) -> dict[str, object]:
        return {'scenario': self.scenario.name, 'seed': self.scenario.seed,
                'steps': self.scenario.steps}


def main() -> NoReturn:
    """Console entry: `python -m airship_sim.node --ros-args --params-file FILE`."""
    from airship_runtime.ros import main as run_node

    run_node('simulator', SimulatorStep.from_parameters)


if __name__ == '__main__':
    main()
