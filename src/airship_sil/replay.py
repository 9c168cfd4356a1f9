"""The replay node: a recorded bag's /clock and odometry, played into a graph without simulator.

Lockstep, in the simulator's place: it publishes step k (the recorded bytes of /clock and odom
of that stamp) only when the command answering step k-1 has arrived, and finishes after the
command of the last step. Parameters: `bag` (the bag to play) and the graph parameters.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from nav_msgs.msg import Odometry
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock

from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand
from airship_sil.bag import leading_stamp_ns
from airship_sim.config import ConfigError
from airship_sim.ros_node import Diagnostics, GraphNode, StartBarrier, run


def recorded_steps(bag: Path, namespace: str = contract.NAMESPACE) -> list[tuple[int, bytes, bytes]]:
    """(stamp ns, /clock CDR, odom CDR) of every step of `bag` that has both, in stamp order."""
    clock, odometry = contract.CLOCK.resolved(namespace), contract.ODOM.resolved(namespace)
    by_stamp: dict[int, dict[str, bytes]] = {}
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic in (clock, odometry)]
        for connection, _, raw in reader.messages(connections=connections):
            by_stamp.setdefault(leading_stamp_ns(raw), {})[connection.topic] = bytes(raw)
    return [(ns, messages[clock], messages[odometry]) for ns, messages in sorted(by_stamp.items())
            if len(messages) == 2]


def recorded_commands(bag: Path, namespace: str = contract.NAMESPACE) -> dict[int, bytes]:
    """Stamp (ns) -> CDR of every control/actuators message of `bag`."""
    with Reader(bag) as reader:
        connections = [c for c in reader.connections
                       if c.topic == contract.ACTUATORS.resolved(namespace)]
        return {leading_stamp_ns(raw): bytes(raw)
                for _, _, raw in reader.messages(connections=connections)} if connections else {}


def compare_commands(recorded: Path, replayed: Path) -> dict[str, object]:
    """Steps compared, whether the replayed commands are byte-identical to the recorded ones,
    and the largest difference per actuator (N, rad)."""
    from rclpy.serialization import deserialize_message

    from airship_sim.vehicle import ACTUATOR_NAMES

    before, after = recorded_commands(recorded), recorded_commands(replayed)
    common = sorted(set(before) & set(after))
    difference = np.zeros(6)
    for stamp_ns in common:
        u_before = convert.actuator_array(deserialize_message(before[stamp_ns], ActuatorCommand))[1]
        u_after = convert.actuator_array(deserialize_message(after[stamp_ns], ActuatorCommand))[1]
        difference = np.maximum(difference, np.abs(u_after - u_before))
    return {'steps': len(common), 'recorded_steps': len(before),
            'identical': bool(common) and len(common) == len(before) == len(after)
            and all(before[ns] == after[ns] for ns in common),
            'max_abs_difference': dict(zip(ACTUATOR_NAMES, map(float, difference)))}


class ReplayNode(GraphNode):
    def __init__(self) -> None:
        super().__init__('replay')
        if 'bag' not in self.settings:
            raise ConfigError('replay: parameter bag (the bag to play) is required')
        try:
            self.steps = recorded_steps(Path(self.settings['bag']))
        except Exception as exc:                             # rosbags raises several kinds
            raise ConfigError(f'replay: cannot read bag {self.settings["bag"]}: {exc}') from None
        if not self.steps:
            raise ConfigError(f'replay: bag {self.settings["bag"]} has no /clock and odometry to play')
        qos = contract.LOCKSTEP_QOS
        self._clock_publisher = self.create_publisher(Clock, contract.CLOCK.name, qos)
        self._odom = self.create_publisher(Odometry, contract.ODOM.name, qos)
        commands = self.create_subscription(ActuatorCommand, contract.ACTUATORS.name,
                                            self._on_command, qos)
        self._diagnostics = Diagnostics(self)
        self.k = -1
        extra = self.extra_subscribers
        StartBarrier(self, [(self._odom, 1 + extra), (self._clock_publisher, 1 + extra)],
                     [commands], self._publish_next)

    def _publish_next(self) -> None:
        self.k += 1
        stamp_ns, clock, odometry = self.steps[self.k]
        self._clock_publisher.publish(clock)
        self._odom.publish(odometry)
        self._diagnostics.maybe_publish(stamp_ns, {'step': self.k, 'steps': len(self.steps),
                                                   'sim_time_s': f'{stamp_ns / 1e9:.3f}'})

    def _on_command(self, message: ActuatorCommand) -> None:
        if self.k < 0 or convert.stamp_ns(message.header.stamp) != self.steps[self.k][0]:
            return
        if self.k + 1 >= len(self.steps):
            self.get_logger().info(f'done: {len(self.steps)} steps replayed')
            self.finished.set_result(self.k + 1)
            return
        self._publish_next()


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_sil.replay --ros-args --params-file FILE`."""
    return run(lambda: [ReplayNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
