"""The trajectory generator node: on every /clock tick, the reference of that time.

With `time_source: odometry` (telemetry, no /clock) it answers every odometry message instead,
stamped like it, with the reference of the time since the first odometry. Parameters:
`scenario` (packaged name or path; its trajectory section is used), `time_source` (clock |
odometry), `odometry_qos` (lockstep | sensor_data) and the graph parameters of `GraphNode`.
"""

from __future__ import annotations

import sys

from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from airship_controller.trajectory import make_trajectory
from airship_msgs import contract, convert
from airship_sim.config import ConfigError
from airship_sim.ros_node import GraphNode, StartBarrier, node_qos, run
from airship_sim.scenario import load_scenario


class TrajectoryNode(GraphNode):
    """Owns the trajectory core; subscribes /clock only once the reference reaches its readers."""

    def __init__(self) -> None:
        super().__init__('trajectory_generator')
        scenario = load_scenario(self.settings.pop('scenario', 'paper'))
        self.trajectory = make_trajectory(scenario.trajectory)
        self.time_source = str(self.settings.pop('time_source', 'clock'))
        if self.time_source not in ('clock', 'odometry'):
            raise ConfigError(f'time_source: {self.time_source!r} is not one of clock, odometry')
        self._odometry_qos = node_qos(self.settings.pop('odometry_qos', 'lockstep'), 'odometry_qos')
        self._start_ns: int | None = None
        self._reference = self.create_publisher(MultiDOFJointTrajectory, contract.REFERENCE.name,
                                                contract.LOCKSTEP_QOS)
        StartBarrier(self, [(self._reference, 1 + self.extra_subscribers)], [], self._subscribe)

    def _subscribe(self) -> None:
        if self.time_source == 'clock':
            self.create_subscription(Clock, contract.CLOCK.name,
                                     lambda message: self._answer(message.clock, 0),
                                     contract.LOCKSTEP_QOS)
        else:
            self.create_subscription(Odometry, contract.ODOM.name, self._on_odometry,
                                     self._odometry_qos)

    def _on_odometry(self, message: Odometry) -> None:
        if self._start_ns is None:
            self._start_ns = convert.stamp_ns(message.header.stamp)
        self._answer(message.header.stamp, self._start_ns)

    def _answer(self, stamp: Time, start_ns: int) -> None:
        """Publish, stamped `stamp`, the reference at (stamp - start_ns) seconds."""
        stamp_ns = convert.stamp_ns(stamp)
        reference = self.trajectory.reference((stamp_ns - start_ns) / convert.NANOSECONDS)
        message = convert.reference_message(stamp_ns / convert.NANOSECONDS, reference.eta,
                                            reference.eta_dot, reference.eta_ddot)
        message.header.stamp = stamp
        self._reference.publish(message)


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_controller.trajectory_node --ros-args ...`."""
    return run(lambda: [TrajectoryNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
