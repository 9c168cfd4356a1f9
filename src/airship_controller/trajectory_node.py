"""The trajectory generator node: the reference of each tick.

Step at the stamp of each /clock tick (in telemetry: of each state estimate, so only accepted
odometry gets a reference), answering with the reference at the time since the first stamp.
With the scenario's `reference_retiming` on, the node also reads the observer's estimates (of the
step before; in telemetry, of the same) and re-times the path (`retiming`).
Parameters: `scenario` (packaged name or path; its trajectory and reference_retiming sections
are used) and the graph parameters of the runtime.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NoReturn

from airship_controller.trajectory import make_trajectory
from airship_model.scenario import Scenario, load_scenario
from airship_msgs import contract
from airship_runtime.step import Arrays

if TYPE_CHECKING:
    from airship_controller.retiming import ReferenceRetimer


class TrajectoryStep:
    """The trajectory core as a step; with `reference_retiming` on, the re-timed path, planned
    with the state estimate and lumped uncertainty of the step before."""

    def __init__(self, scenario: Scenario) -> None:
        self.trajectory = make_trajectory(scenario.trajectory)
        self.trajectory.path.reference_rows(0.0)     # numba loads its kernel now, not in step 1
        self.retimer: ReferenceRetimer | None = None
        if scenario.reference_retiming.enabled:    # only then the node imports the planner
            from airship_controller import retiming
            from airship_model import model

            self.retimer = retiming.ReferenceRetimer(
                self.trajectory.path, scenario.reference_retiming,
                model.plant_params(scenario.load_vehicle()))
        self._start: int | None = None

    @classmethod
    def from_parameters(cls, settings: dict[str, Any]) -> TrajectoryStep:
        return cls(load_scenario(settings.pop('scenario', 'paper')))

    def step(self, stamp: int, inputs: dict[str, Arrays]) -> dict[str, Arrays]:
        if self._start is None:
            self._start = stamp
        t = (stamp - self._start) / 1e9
        if self.retimer is None:
            eta, eta_dot, eta_ddot = self.trajectory.path.reference_rows(t)
        else:
            state = inputs.get(contract.ESTIMATE_ODOM.name)
            lumped = inputs.get(contract.ESTIMATE_LUMPED_UNCERTAINTY.name)
            reference = self.retimer.reference(
                t, None if state is None else state['eta'], None if state is None else state['nu'],
                None if lumped is None else lumped['lumped_uncertainty'])
            eta, eta_dot, eta_ddot = reference.eta, reference.eta_dot, reference.eta_ddot
        return {contract.REFERENCE.name: {'eta': eta, 'eta_dot': eta_dot, 'eta_ddot': eta_ddot}}

    def status(self) -> dict[str, object]:
        return {}


def main() -> NoReturn:
    """Console entry: `python -m airship_controller.trajectory_node --ros-args ...`."""
    from airship_runtime.ros import main as run_node

    run_node('trajectory_generator', TrajectoryStep.from_parameters)


if __name__ == '__main__':
    main()
