"""A ring of the graph's topology whose nodes do no computation: the middleware's share.

The same topics, types, QoS, start barriers and executor as the real nodes; each node answers
with prebuilt messages restamped with the stamp it answers. Run one role per process
(`python benchmarks/null_ring.py ROLE STEPS --ros-args ...`) or all four in one (`composed`).
The null simulator prints `steps_per_s=<figure>` when done.
"""

from __future__ import annotations

import sys
import time

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand, ControllerState, LumpedUncertainty
from airship_sim.ros_node import GraphNode, StartBarrier, run

QOS = contract.LOCKSTEP_QOS


class NullSimulator(GraphNode):
    def __init__(self, steps: int) -> None:
        super().__init__('simulator')
        self.steps, self.k = steps, 0
        self._outputs = [(self.create_publisher(type_, topic.name, QOS), type_())
                         for type_, topic in ((Odometry, contract.ODOM), (Odometry, contract.TRUTH_ODOM),
                                              (LumpedUncertainty, contract.TRUTH_LUMPED_UNCERTAINTY),
                                              (ActuatorCommand, contract.APPLIED))]
        self._clock_publisher = self.create_publisher(Clock, contract.CLOCK.name, QOS)
        commands = self.create_subscription(ActuatorCommand, contract.ACTUATORS.name, self._on_command, QOS)
        StartBarrier(self, [(self._outputs[0][0], 1), (self._clock_publisher, 1)], [commands], self._start)

    def _start(self) -> None:
        self._started_at = time.perf_counter()
        self._publish()

    def _publish(self) -> None:
        stamp = convert.stamp(self.k * 0.002)
        self._clock_publisher.publish(Clock(clock=stamp))
        for publisher, message in self._outputs:
            message.header.stamp = stamp
            publisher.publish(message)

    def _on_command(self, message: ActuatorCommand) -> None:
        if convert.stamp_ns(message.header.stamp) != self.k * 2_000_000:
            return
        self.k += 1
        if self.k >= self.steps:
            print(f'steps_per_s={self.steps / (time.perf_counter() - self._started_at):.1f}', flush=True)
            self.finished.set_result(self.k)
            return
        self._publish()


class NullObserver(GraphNode):
    def __init__(self) -> None:
        super().__init__('observer')
        self._estimate = self.create_publisher(Odometry, contract.ESTIMATE_ODOM.name, QOS)
        self._lumped = self.create_publisher(LumpedUncertainty, contract.ESTIMATE_LUMPED_UNCERTAINTY.name, QOS)
        self._messages = (Odometry(), LumpedUncertainty())
        commands = self.create_subscription(ActuatorCommand, contract.ACTUATORS.name, lambda _: None, QOS)
        StartBarrier(self, [(self._estimate, 1), (self._lumped, 1)], [commands],
                     lambda: self.create_subscription(Odometry, contract.ODOM.name, self._on_odometry, QOS))

    def _on_odometry(self, message: Odometry) -> None:
        for publisher, output in zip((self._estimate, self._lumped), self._messages):
            output.header.stamp = message.header.stamp
            publisher.publish(output)


class NullTrajectory(GraphNode):
    def __init__(self) -> None:
        super().__init__('trajectory_generator')
        self._reference = self.create_publisher(MultiDOFJointTrajectory, contract.REFERENCE.name, QOS)
        self._message = MultiDOFJointTrajectory(points=[MultiDOFJointTrajectoryPoint()])
        StartBarrier(self, [(self._reference, 1)], [],
                     lambda: self.create_subscription(Clock, contract.CLOCK.name, self._on_clock, QOS))

    def _on_clock(self, message: Clock) -> None:
        self._message.header.stamp = message.clock
        self._reference.publish(self._message)


class NullController(GraphNode):
    def __init__(self) -> None:
        super().__init__('controller')
        self._outputs = [(self.create_publisher(type_, topic.name, QOS), type_())
                         for type_, topic in ((ActuatorCommand, contract.ACTUATORS),
                                              (WrenchStamped, contract.WRENCH),
                                              (ControllerState, contract.CONTROLLER_STATE))]
        self._inputs: dict[int, int] = {}
        StartBarrier(self, [(self._outputs[0][0], 2)], [], self._subscribe)

    def _subscribe(self) -> None:
        for type_, topic in ((Odometry, contract.ESTIMATE_ODOM),
                             (LumpedUncertainty, contract.ESTIMATE_LUMPED_UNCERTAINTY),
                             (MultiDOFJointTrajectory, contract.REFERENCE)):
            self.create_subscription(type_, topic.name, self._on_input, QOS)

    def _on_input(self, message: object) -> None:
        stamp_ns = convert.stamp_ns(message.header.stamp)
        self._inputs[stamp_ns] = self._inputs.get(stamp_ns, 0) + 1
        if self._inputs[stamp_ns] == 3:
            del self._inputs[stamp_ns]
            for publisher, output in self._outputs:
                output.header.stamp = message.header.stamp
                publisher.publish(output)


def main() -> int:
    role, steps = sys.argv[1], int(sys.argv[2])
    builders = {'simulator': lambda: [NullSimulator(steps)], 'observer': lambda: [NullObserver()],
                'controller': lambda: [NullController()], 'trajectory_generator': lambda: [NullTrajectory()],
                'composed': lambda: [NullObserver(), NullController(), NullTrajectory(), NullSimulator(steps)]}
    return run(builders[role], sys.argv)


if __name__ == '__main__':
    sys.exit(main())
