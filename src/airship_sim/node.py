"""The plant simulator node: the graph's clock.

Lockstep: at step k it publishes /clock = t_k, the measured odometry, the truth and the applied
actuators of t_k, then integrates to t_k+1 only when the actuator command stamped t_k arrives.
Real time (`realtime: true`): steps on a wall-clock timer at the scenario's rate with the
newest command held; a step whose command has not arrived by the next tick is a missed
deadline; command latency is the wall time from publishing odometry k to command k arriving,
late or not.
It starts once every endpoint of the loop is matched and exits (code 0) after the scenario's
last step. Parameters: `scenario` (packaged name or path), optional `duration_s` and `seed`
overrides, `realtime` (default false), and the graph parameters of `GraphNode`.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand, LumpedUncertainty
from airship_sim.plant import Plant
from airship_sim.ros_node import Diagnostics, GraphNode, StartBarrier, run, warm_up
from airship_sim.scenario import load_scenario


class SimulatorNode(GraphNode):
    """Owns the plant core; converts its arrays to messages and back."""

    def __init__(self) -> None:
        super().__init__('simulator')
        overrides = {key: self.settings.pop(key) for key in ('duration_s', 'seed')
                     if key in self.settings}
        self.scenario = load_scenario(self.settings.pop('scenario', 'paper'), **overrides)
        self.realtime = bool(self.settings.pop('realtime', False))
        self.plant = Plant(self.scenario)
        warm_up(self.plant, lambda plant: plant.step(np.zeros(6)))
        qos = contract.LOCKSTEP_QOS
        self._clock_publisher = self.create_publisher(Clock, contract.CLOCK.name, qos)
        self._odom = self.create_publisher(Odometry, contract.ODOM.name, qos)
        self._truth_odom = self.create_publisher(Odometry, contract.TRUTH_ODOM.name, qos)
        self._truth_lumped = self.create_publisher(LumpedUncertainty,
                                                   contract.TRUTH_LUMPED_UNCERTAINTY.name, qos)
        self._applied = self.create_publisher(ActuatorCommand, contract.APPLIED.name, qos)
        commands = self.create_subscription(ActuatorCommand, contract.ACTUATORS.name,
                                            self._on_command, qos)
        self._diagnostics = Diagnostics(self)
        self._step_ns = round(self.scenario.step_s * 1e9)
        self._started = False
        self._ignored_commands = 0
        self._held = np.zeros(6)                         # real time: thrust off until commanded
        self._answered = False
        self._published_at: dict[int, float] = {}        # real time: step stamp (ns) -> wall time
        self._started_at = 0.0
        self._latencies_s: list[float] = []
        self._missed_deadlines = 0
        extra = self.extra_subscribers
        StartBarrier(self, [(self._odom, 1 + extra), (self._clock_publisher, 1 + extra),
                            (self._truth_odom, extra), (self._truth_lumped, extra),
                            (self._applied, extra)],
                     [commands], self._start)

    def _start(self) -> None:
        self._started = True
        self.get_logger().info(
            f'scenario {self.scenario.name}, seed {self.scenario.seed}: {self.scenario.steps} steps'
            f'{" in real time" if self.realtime else ""}')
        if self.realtime:
            self.create_timer(self.scenario.step_s, self._on_tick)
        self._started_at = time.monotonic()
        self._publish_step()

    def _publish_step(self) -> None:
        plant = self.plant
        t = plant.t
        self._clock_publisher.publish(convert.clock_message(t))
        measured = plant.measured_odometry()
        self._odom.publish(convert.odometry_message(t, measured.eta, measured.nu, measured.std))
        self._truth_odom.publish(convert.odometry_message(t, plant.x[:6], plant.x[6:12]))
        self._truth_lumped.publish(convert.lumped_uncertainty_message(t, plant.true_lumped_uncertainty()))
        self._applied.publish(convert.actuator_message(t, plant.applied_actuators()))
        if self.realtime:
            stamp_ns = plant.k * self._step_ns
            self._published_at[stamp_ns] = time.monotonic()
            self._published_at.pop(stamp_ns - 100 * self._step_ns, None)   # keep the last 100
        self._answered = False
        self._report()

    def _report(self, force: bool = False) -> None:
        stamp_ns = self.plant.k * self._step_ns
        if not (force or self._diagnostics.due(stamp_ns)):
            return
        values: dict[str, object] = {'step': self.plant.k, 'sim_time_s': f'{self.plant.t:.3f}',
                                     'wall_time_s': f'{time.monotonic() - self._started_at:.3f}',
                                     'ignored_commands': self._ignored_commands}
        if self.realtime:
            latencies = np.array(self._latencies_s or [np.nan]) * 1e3
            values.update(missed_deadlines=self._missed_deadlines,
                          latency_p50_ms=f'{np.percentile(latencies, 50):.3f}',
                          latency_p99_ms=f'{np.percentile(latencies, 99):.3f}',
                          latency_max_ms=f'{np.max(latencies):.3f}')
        self._diagnostics.maybe_publish(stamp_ns, values, force=True)

    def _on_command(self, message: ActuatorCommand) -> None:
        stamp_ns = convert.stamp_ns(message.header.stamp)
        on_time = self._started and stamp_ns == self.plant.k * self._step_ns
        _, command = convert.actuator_array(message)
        if self.realtime:
            self._held = np.asarray(command)
            self._answered = self._answered or on_time
            published_at = self._published_at.pop(stamp_ns, None)
            if published_at is not None:
                self._latencies_s.append(time.monotonic() - published_at)
            return
        if not on_time:
            self._ignored_commands += 1                   # stale or duplicate: not this step's
            return
        self._advance(np.asarray(command))

    def _on_tick(self) -> None:
        if not self._answered:
            self._missed_deadlines += 1
        self._advance(self._held)

    def _advance(self, command: np.ndarray) -> None:
        """Integrate to the next step with `command`; publish it, or finish after the last."""
        if self.finished.done():
            return
        self.plant.step(command)
        if self.plant.k >= self.scenario.steps:
            self._report(force=True)
            self.get_logger().info(
                f'done: {self.plant.k} steps in {time.monotonic() - self._started_at:.3f} s'
                + (f', {self._missed_deadlines} missed deadlines' if self.realtime else ''))
            self.finished.set_result(self.plant.k)
            return
        self._publish_step()


def main(args: list[str] | None = None) -> int:
    """Console entry: `python -m airship_sim.node --ros-args --params-file FILE`."""
    return run(lambda: [SimulatorNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
