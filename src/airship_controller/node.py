"""The controller node (SMC or USMC, the `kind` parameter).

Subscribes the state estimate, the lumped uncertainty estimate and the reference; when all three
of one stamp are in, answers with the actuator command, the commanded wrench and the controller
state, stamped alike. Parameters: the controller's (see params/controller.yaml) plus `vehicle`.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from trajectory_msgs.msg import MultiDOFJointTrajectory

from airship_controller.smc import SlidingModeController, load_controller_config
from airship_controller.trajectory import Reference
from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand, ControllerState, LumpedUncertainty
from airship_sim.ros_node import Diagnostics, GraphNode, StartBarrier, run, warm_up
from airship_sim.vehicle import load_vehicle

INPUTS = ('estimate', 'lumped_uncertainty', 'reference')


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
        self._actuators.publish(convert.actuator_message(t, output.command))
        self._wrench.publish(convert.wrench_message(t, output.wrench))
        self._state.publish(convert.controller_state_message(
            t, self.config.kind, output.sliding_surface, output.tracking_error, output.eta_d,
            output.saturated))
        self._steps += 1
        self._saturated_steps += int(np.any(output.saturated))
        self._diagnostics.maybe_publish(stamp_ns, {
            'controller': self.config.kind,
            'saturated_fraction': f'{self._saturated_steps / self._steps:.3f}'})


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_controller.node --ros-args --params-file FILE`."""
    return run(lambda: [ControllerNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
