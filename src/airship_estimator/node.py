"""The lumped-uncertainty observer node (UKF).

Subscribes the odometry and the actuator commands; publishes the state estimate and the lumped
uncertainty estimate stamped like the odometry they answer. In lockstep, odometry k is fused
only once the command answering odometry k-1 has arrived (DDS does not order messages across
topics), so that the result is the same whatever the delivery order. With `lockstep: false`
(telemetry) each odometry is fused on arrival with the newest command, the time step taken
from the stamps. Odometry with NaN or infinite values, a non-unit quaternion, frames other than
odom/base_link, or a stamp not after the last one is rejected and counted, never fused.
Parameters: the observer's (see params/observer.yaml), `vehicle` (name or path), `lockstep`
(default true), `odometry_qos` (lockstep | sensor_data) and the graph parameters of `GraphNode`.
"""

from __future__ import annotations

import math
import sys
from collections import deque

import numpy as np
from nav_msgs.msg import Odometry

from airship_estimator.ukf import LumpedUncertaintyObserver, load_observer_config
from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand, LumpedUncertainty
from airship_sim.ros_node import Diagnostics, GraphNode, StartBarrier, node_qos, run, warm_up
from airship_sim.vehicle import load_vehicle


#: Why odometry is rejected (the diagnostics count each).
REJECTIONS = ('non_finite', 'non_unit_quaternion', 'wrong_frame', 'stamp_not_increasing')


def odometry_problem(message: Odometry, last_stamp_ns: int | None) -> str | None:
    """Why `message` must not reach the filter (one of REJECTIONS), or None if it may."""
    pose, twist = message.pose.pose, message.twist.twist
    values = (pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
              pose.orientation.y, pose.orientation.z, pose.orientation.w, twist.linear.x,
              twist.linear.y, twist.linear.z, twist.angular.x, twist.angular.y, twist.angular.z)
    if not all(math.isfinite(value) for value in values) or not np.all(
            np.isfinite(message.pose.covariance)) or not np.all(np.isfinite(message.twist.covariance)):
        return 'non_finite'
    if convert.quaternion_norm_error(message) > 1e-3:
        return 'non_unit_quaternion'
    if (message.header.frame_id, message.child_frame_id) != (contract.ODOM_FRAME, contract.BASE_LINK_FRAME):
        return 'wrong_frame'
    if last_stamp_ns is not None and convert.stamp_ns(message.header.stamp) <= last_stamp_ns:
        return 'stamp_not_increasing'
    return None


def _exercise(observer: LumpedUncertaintyObserver) -> None:
    """Two fusions: the first initialises, the second predicts and updates."""
    for t in (0.0, observer.config.nominal_step_s):
        observer.observe(t, np.zeros(6), np.zeros(6))


class ObserverNode(GraphNode):
    """Owns the observer core; subscribes odometry only once its outputs reach the controller."""

    def __init__(self) -> None:
        super().__init__('observer')
        vehicle = load_vehicle(self.settings.pop('vehicle', 'default'))
        self.lockstep = bool(self.settings.pop('lockstep', True))
        odometry_qos = node_qos(self.settings.pop('odometry_qos', 'lockstep'), 'odometry_qos')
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
        self._last_received_ns: int | None = None
        extra = self.extra_subscribers
        self.rejected = dict.fromkeys(REJECTIONS, 0)
        StartBarrier(self, [(self._estimate, 1 + extra), (self._lumped, 1 + extra)], [commands],
                     lambda: self.create_subscription(Odometry, contract.ODOM.name,
                                                      self._on_odometry, odometry_qos))

    def _on_command(self, message: ActuatorCommand) -> None:
        _, command = convert.actuator_array(message)
        self.observer.command(command)
        self._last_command_ns = convert.stamp_ns(message.header.stamp)
        self._drain()

    def _on_odometry(self, message: Odometry) -> None:
        problem = odometry_problem(message, self._last_received_ns)
        if problem is not None:
            self.rejected[problem] += 1
            self.get_logger().warning(f'odometry rejected ({problem}), '
                                      f'{sum(self.rejected.values())} so far', throttle_duration_sec=1.0)
            return
        self._last_received_ns = convert.stamp_ns(message.header.stamp)
        self._pending.append(message)
        self._drain()

    def _drain(self) -> None:
        """Fuse pending odometry whose previous step's command has arrived (lockstep), or all."""
        while self._pending and (not self.lockstep or self._last_odometry_ns is None
                                 or self._last_command_ns == self._last_odometry_ns):
            message = self._pending.popleft()
            t, eta, nu, std = convert.odometry_arrays(message)
            estimate = self.observer.observe(t, eta, nu, std)
            self._last_odometry_ns = convert.stamp_ns(message.header.stamp)
            outputs = ((self._estimate, convert.odometry_message(
                            t, estimate.eta, estimate.nu, estimate.state_covariance)),
                       (self._lumped, convert.lumped_uncertainty_message(
                            t, estimate.lumped_uncertainty, estimate.lumped_uncertainty_covariance)))
            for publisher, output in outputs:
                output.header.stamp = message.header.stamp     # exactly the stamp answered
                publisher.publish(output)
            rejected = sum(self.rejected.values())
            self._diagnostics.maybe_publish(
                self._last_odometry_ns,
                {'innovation_nis': f'{estimate.innovation_nis:.2f}',
                 'covariance_resets': estimate.covariance_resets,
                 **{f'rejected_{name}': count for name, count in self.rejected.items()}},
                level=1 if rejected else 0,
                message=f'{rejected} odometry messages rejected' if rejected else 'ok')


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_estimator.node --ros-args --params-file FILE`."""
    return run(lambda: [ObserverNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
