"""The trajectory generator node: the reference of each tick.

Step at the stamp of each /clock tick (in telemetry: of each state estimate, so only accepted
odometry gets a reference), answering with the reference at the time since the first stamp.
Parameters: `scenario` (packaged name or path; its trajectory section is used) and the graph
parameters of the runtime.
"""

from __future__ import annotations

from typing import Any, NoReturn

from airship_controller.trajectory import make_trajectory
from airship_model.scenario import Trajectory, load_scenario
from airship_msgs import contract
from airship_runtime.step import Arrays


class TrajectoryStep:
    """The trajectory core as a step."""

    def __init__(self, trajectory: Trajectory) -> None:
        self.trajectory = make_trajectory(trajectory)
        self._start: int | None = None

    @classmethod
    def from_parameters(cls, settings: dict[str, Any]) -> TrajectoryStep:
        return cls(load_scenario(settings.pop('scenario', 'paper')).trajectory)

    def step(self, stamp: int, inputs: dict[str, Arrays]) -> dict[str, Arrays]:
        if self._start is None:
            self._start = stamp
        reference = self.trajectory.reference((stamp - self._start) / 1e9)
        return {contract.REFERENCE.name: {'eta': reference.eta, 'eta_dot': reference.eta_dot,
                                          'eta_ddot': reference.eta_ddot}}

    def status(self) -> dict[str, object]:
        return {}


def main() -> NoReturn:
    """Console entry: `python -m airship_controller.trajectory_node --ros-args ...`."""
    from airship_runtime.ros import main as run_node

    run_node('trajectory_generator', TrajectoryStep.from_parameters)


if __name__ == '__main__':
    main()
