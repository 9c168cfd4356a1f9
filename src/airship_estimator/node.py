"""The lumped-uncertainty observer node (UKF).

Subscribes the odometry and the actuator commands; publishes the state estimate and the lumped
uncertainty estimate stamped like the odometry they answer. In lockstep, odometry k is fused
only once the command answering odometry k-1 has arrived (DDS does not order messages across
topics), so that the result is the same whatever the delivery order.
Parameters: the observer's (see params/observer.yaml), `vehicle` (name or path) and the graph
parameters of `GraphNode`.
"""

from __future__ import annotations

import sys
from collections import deque

import numpy as np
from nav_msgs.msg import Odometry

from airship_estimator.ukf import LumpedUncertaintyObserver, load_observer_config
from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand, LumpedUncertainty
from airship_sim.ros_node import Diagnostics, GraphNode, StartBarrier, run, warm_up
from airship_sim.vehicle import load_vehicle


def _exercise(observer: LumpedUncertaintyObserver) -> None:
    """Two fusions: the first initialises, the second predicts and updates."""
    for t in (0.0, observer.config.nominal_step_s):
        observer.observe(t, np.zeros(6), np.zeros(6))


class ObserverNode(GraphNode):
    """Owns the observer core; subscribes odometry only once its outputs reach the controller."""

    def __init__(self) -> None:
        super().__init__('observer')
        vehicle = load_vehicle(self.settings.pop('vehicle', 'default'))
        self.observer = LumpedUncertaintyObserver(vehicle, load_observer_config(**self.settings))
        warm_up(self.observer, _exercise)
        qos = contract.LOCKSTEP_QOS
        self._estimate = self.create_publisher(Odometry, contract.ESTIMATE_ODOM.name, qos)
        self._lumped = self.create_publisher(LumpedUncertainty,
                                             contract.ESTIMATE_LUMPED_UNCERTAINTY.name, qos)
        commands = self.create_subscription(ActuatorCommand, contract.ACTUATORS.name,
                                            self._on_command, qos)
        self._diagnostics = Diagnostics(self)
        self._pending: deque[Odometry] = deque()
        self._last_odometry_ns: int | None = None
        self._last_command_ns: int | None = None
        extra = self.extra_subscribers
        StartBarrier(self, [(self._estimate, 1 + extra), (self._lumped, 1 + extra)], [commands],
                     lambda: self.create_subscription(Odometry, contract.ODOM.name,
                                                      self._on_odometry, qos))

    def _on_command(self, message: ActuatorCommand) -> None:
        _, command = convert.actuator_array(message)
        self.observer.command(command)
        self._last_command_ns = convert.stamp_ns(message.header.stamp)
        self._drain()

    def _on_odometry(self, message: Odometry) -> None:
        self._pending.append(message)
        self._drain()

    def _drain(self) -> None:
        """Fuse pending odometry whose previous step's command has arrived."""
        while self._pending and (self._last_odometry_ns is None
                                 or self._last_command_ns == self._last_odometry_ns):
            message = self._pending.popleft()
            t, eta, nu, std = convert.odometry_arrays(message)
            estimate = self.observer.observe(t, eta, nu, std)
            self._last_odometry_ns = convert.stamp_ns(message.header.stamp)
            self._estimate.publish(convert.odometry_message(t, estimate.eta, estimate.nu,
                                                            estimate.state_covariance))
            self._lumped.publish(convert.lumped_uncertainty_message(
                t, estimate.lumped_uncertainty, estimate.lumped_uncertainty_covariance))
            self._diagnostics.maybe_publish(self._last_odometry_ns, {
                'innovation_nis': f'{estimate.innovation_nis:.2f}',
                'covariance_resets': estimate.covariance_resets})


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_estimator.node --ros-args --params-file FILE`."""
    return run(lambda: [ObserverNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
