"""The trajectory generator node: on every /clock tick, the reference of that time.

Parameters: `scenario` (packaged name or path; its trajectory section is used) and the graph
parameters of `GraphNode`.
"""

from __future__ import annotations

import sys

from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from airship_controller.trajectory import make_trajectory
from airship_msgs import contract, convert
from airship_sim.ros_node import GraphNode, StartBarrier, run
from airship_sim.scenario import load_scenario


class TrajectoryNode(GraphNode):
    """Owns the trajectory core; subscribes /clock only once the reference reaches its readers."""

    def __init__(self) -> None:
        super().__init__('trajectory_generator')
        scenario = load_scenario(self.settings.pop('scenario', 'paper'))
        self.trajectory = make_trajectory(scenario.trajectory)
        self._reference = self.create_publisher(MultiDOFJointTrajectory, contract.REFERENCE.name,
                                                contract.LOCKSTEP_QOS)
        StartBarrier(self, [(self._reference, 1 + self.extra_subscribers)], [], self._subscribe)

    def _subscribe(self) -> None:
        self.create_subscription(Clock, contract.CLOCK.name, self._on_clock, contract.LOCKSTEP_QOS)

    def _on_clock(self, message: Clock) -> None:
        t = convert.seconds(message.clock)
        reference = self.trajectory.reference(t)
        self._reference.publish(convert.reference_message(t, reference.eta, reference.eta_dot,
                                                          reference.eta_ddot))


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_controller.trajectory_node --ros-args ...`."""
    return run(lambda: [TrajectoryNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
