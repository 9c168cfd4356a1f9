"""The controller node (SMC or USMC, the `kind` parameter).

Subscribes the state estimate, the lumped uncertainty estimate and the reference; when all three
of one stamp are in, answers with the actuator command, the commanded wrench and the controller
state, stamped alike. Watchdog (`watchdog_timeout_s` > 0, wall clock, for telemetry): when no
input has been answered for that long, it commands the safe state (thrust off, surfaces
neutral) at 20 Hz and reports ERROR on /diagnostics, until inputs return.
Parameters: the controller's (see params/controller.yaml), `vehicle`, `watchdog_timeout_s`
(default 0: off) and the graph parameters of `GraphNode`.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from trajectory_msgs.msg import MultiDOFJointTrajectory

from airship_controller.smc import SlidingModeController, load_controller_config
from airship_controller.trajectory import Reference
from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand, ControllerState, LumpedUncertainty
from airship_sim.config import ConfigError
from airship_sim.ros_node import Diagnostics, GraphNode, StartBarrier, run, warm_up
from airship_sim.vehicle import load_vehicle

INPUTS = ('estimate', 'lumped_uncertainty', 'reference')
#: The watchdog's command: thrust off, surfaces neutral; and how often it is sent (s).
SAFE_COMMAND = np.zeros(6)
SAFE_PERIOD_S = 0.05


def _exercise(controller: SlidingModeController) -> None:
    zeros = np.zeros(6)
    controller.command(0.0, zeros, zeros, Reference(0.0, zeros, zeros, zeros), zeros)


class ControllerNode(GraphNode):
    """Owns the controller core; subscribes its inputs only once its command reaches the plant
    and the observer. Graph parameter `await_plant` (default true): false when the command goes
    to a vehicle outside the graph (telemetry)."""

    GRAPH_PARAMETERS = GraphNode.GRAPH_PARAMETERS + ('await_plant',)

    def __init__(self) -> None:
        super().__init__('controller')
        vehicle = load_vehicle(self.settings.pop('vehicle', 'default'))
        self.watchdog_timeout_s = float(self.settings.pop('watchdog_timeout_s', 0.0))
        if self.watchdog_timeout_s < 0.0:
            raise ConfigError(f'watchdog_timeout_s: {self.watchdog_timeout_s} is negative; '
                              'allowed: 0 (off) or a timeout in s')
        self.config = load_controller_config(**self.settings)
        self.controller = SlidingModeController(vehicle, self.config)
        warm_up(self.controller, _exercise)
        qos = contract.LOCKSTEP_QOS
        self._actuators = self.create_publisher(ActuatorCommand, contract.ACTUATORS.name, qos)
        self._wrench = self.create_publisher(WrenchStamped, contract.WRENCH.name, qos)
        self._state = self.create_publisher(ControllerState, contract.CONTROLLER_STATE.name, qos)
        self._diagnostics = Diagnostics(self)
        self._inputs: dict[int, dict[str, Any]] = {}
        self._saturated_steps = 0
        self._steps = 0
        extra = self.extra_subscribers
        command_readers = 1 + int(bool(self.graph.get('await_plant', True))) + extra
        StartBarrier(self, [(self._actuators, command_readers), (self._wrench, extra),
                            (self._state, extra)], [], self._subscribe)
        self.safe = False
        self._last_answer = time.monotonic()
        if self.watchdog_timeout_s > 0.0:
            self.create_timer(SAFE_PERIOD_S, self._watchdog)

    def _watchdog(self) -> None:
        silent_s = time.monotonic() - self._last_answer
        if silent_s < self.watchdog_timeout_s:
            return
        now = self.get_clock().now().to_msg()
        message = convert.actuator_message(0.0, SAFE_COMMAND)
        message.header.stamp = now
        self._actuators.publish(message)
        entering = not self.safe
        if entering:
            self.safe = True
            self.get_logger().error(f'no input for {silent_s:.2f} s: safe command (thrust off, '
                                    'surfaces neutral)')
        self._diagnostics.maybe_publish(convert.stamp_ns(now), self._status(), level=2,
                                        message=f'no input for {silent_s:.2f} s: safe command',
                                        force=entering)

    def _status(self) -> dict[str, object]:
        return {'controller': self.config.kind, 'safe_command': self.safe,
                'saturated_fraction': f'{self._saturated_steps / max(self._steps, 1):.3f}'}

    def _subscribe(self) -> None:
        qos = contract.LOCKSTEP_QOS
        self.create_subscription(Odometry, contract.ESTIMATE_ODOM.name,
                                 lambda m: self._store('estimate', m), qos)
        self.create_subscription(LumpedUncertainty, contract.ESTIMATE_LUMPED_UNCERTAINTY.name,
                                 lambda m: self._store('lumped_uncertainty', m), qos)
        self.create_subscription(MultiDOFJointTrajectory, contract.REFERENCE.name,
                                 lambda m: self._store('reference', m), qos)

    def _store(self, kind: str, message: Any) -> None:
        stamp_ns = convert.stamp_ns(message.header.stamp)
        self._inputs.setdefault(stamp_ns, {})[kind] = message
        ready = sorted(ns for ns, inputs in self._inputs.items() if len(inputs) == len(INPUTS))
        for ns in ready:
            self._answer(ns, self._inputs.pop(ns))
        for ns in [ns for ns in self._inputs if ready and ns < ready[-1]]:
            del self._inputs[ns]                                    # incomplete and overtaken

    def _answer(self, stamp_ns: int, inputs: dict[str, Any]) -> None:
        t, eta, nu, _ = convert.odometry_arrays(inputs['estimate'])
        _, lumped, _ = convert.lumped_uncertainty_arrays(inputs['lumped_uncertainty'])
        _, eta_d, eta_dot_d, eta_ddot_d = convert.reference_arrays(inputs['reference'])
        output = self.controller.command(t, eta, nu, Reference(t, eta_d, eta_dot_d, eta_ddot_d),
                                         lumped)
        stamp = inputs['estimate'].header.stamp
        outputs = ((self._actuators, convert.actuator_message(t, output.command)),
                   (self._wrench, convert.wrench_message(t, output.wrench)),
                   (self._state, convert.controller_state_message(
                       t, self.config.kind, output.sliding_surface, output.tracking_error,
                       output.eta_d, output.saturated)))
        for publisher, message in outputs:
            message.header.stamp = stamp           # exactly the stamp answered
            publisher.publish(message)
        self._steps += 1
        self._saturated_steps += int(np.any(output.saturated))
        self._last_answer = time.monotonic()
        resumed = self.safe
        if resumed:
            self.safe = False
            self.get_logger().info('inputs are back: control resumed')
        self._diagnostics.maybe_publish(stamp_ns, self._status(), force=resumed)


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_controller.node --ros-args --params-file FILE`."""
    return run(lambda: [ControllerNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
