"""Telemetry at 500 Hz: the round trip from a vehicle's odometry to the command that answers it.

A stand-in vehicle in this process (the plant flown open loop on its trim command) publishes
odometry at 500 Hz, stamped by the wall clock, to `airship-sil run --source telemetry`'s graph
(USMC, the recorder on), composed in one process (the default) and one process per node, at
the runner's real-time priority. For each odometry sent it waits for the command stamped like
it; the latency is from the publish to the command's arrival, both in this process. Reported:
the fraction of odometry answered (newest wins: a late one may be skipped) and the latency's
p50 / p99 / max.

Figures go to benchmarks/results/telemetry.json.
`python benchmarks/bench_telemetry.py [--seconds S]`.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from results_file import write_results

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_msgs import contract, convert
from airship_msgs.codec import stamp_ns
from airship_msgs.msg import ActuatorCommand
from airship_runtime.ros import ros_qos
from airship_sil.graph import RT_PRIORITY, Graph, graph_parameters, parameter_file
from airship_sim.plant import Plant

PERIOD_S = 0.002
DOMAIN_BASE = 200 + os.getpid() % 10 * 2
#: How long the graph may take to answer its first odometry (numba's caches load), s.
FIRST_ANSWER_S = 60.0


class Vehicle:
    """Publishes odometry as raw CDR and times the commands that answer it."""

    def __init__(self, domain_id: int) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('vehicle', namespace=contract.NAMESPACE,
                                      context=self.context)
        self.odometry = self.node.create_publisher(Odometry, contract.ODOM.name,
                                                   ros_qos(contract.SENSOR_QOS))
        self.node.create_subscription(ActuatorCommand, contract.ACTUATORS.name, self._on_command,
                                      ros_qos(contract.LOCKSTEP_QOS), raw=True)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.codec = convert.topic_codec(contract.ODOM)
        self.plant = Plant(load_scenario('paper', duration_s=600.0))
        self.plant.step(self.plant.trim.actuators)     # compiles the model before the clock runs
        self.sent: dict[int, float] = {}
        self.latencies_s: list[float] = []

    def _on_command(self, data: bytes) -> None:
        sent = self.sent.pop(stamp_ns(data), None)
        if sent is not None:
            self.latencies_s.append(time.perf_counter() - sent)

    def send(self) -> None:
        """One odometry of the plant now, stamped by the wall clock."""
        self.plant.step(self.plant.trim.actuators)
        odometry = self.plant.measured_odometry()
        stamp = time.time_ns()
        data = self.codec.encode(stamp, {'eta': odometry.eta, 'nu': odometry.nu,
                                         'std': odometry.std})
        self.sent[stamp] = time.perf_counter()
        self.odometry.publish(data)

    def fly(self, seconds: float) -> int:
        """Odometry every PERIOD_S for `seconds`, answering commands between; how many sent."""
        count, next_at = 0, time.perf_counter()
        end = next_at + seconds
        while next_at < end:
            self.executor.spin_once(timeout_sec=max(0.0, next_at - time.perf_counter()))
            if time.perf_counter() >= next_at:
                self.send()
                count += 1
                next_at += PERIOD_S
        deadline = time.perf_counter() + 0.5             # the last answers
        while time.perf_counter() < deadline:
            self.executor.spin_once(timeout_sec=0.01)
        return count

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def measure(root: Path, compose: bool, seconds: float, domain_id: int) -> dict[str, object]:
    """Answered fraction and latency (ms) over `seconds` of 500 Hz odometry."""
    scenario = load_scenario('paper', duration_s=600.0)
    directory = root / ('composed' if compose else 'multi_process')
    directory.mkdir(parents=True)
    parameters = graph_parameters('paper', scenario, load_observer_config(),
                                  load_controller_config(kind='usmc'), directory / 'bag',
                                  telemetry=True)
    graph = Graph(directory, parameter_file(directory / 'ros_parameters.yaml', parameters),
                  domain_id, compose=compose, telemetry=True, rt_priority=RT_PRIORITY)
    graph.start()
    vehicle = Vehicle(domain_id)
    try:
        deadline = time.monotonic() + FIRST_ANSWER_S
        while not vehicle.latencies_s:                  # the graph answers: it is warm
            if time.monotonic() > deadline or graph.failed() is not None:
                raise RuntimeError(f'telemetry graph did not answer ({directory / "logs"})')
            vehicle.fly(0.2)
        vehicle.latencies_s.clear()
        vehicle.sent.clear()
        sent = vehicle.fly(seconds)
        latencies_ms = np.array(vehicle.latencies_s) * 1e3
    finally:
        vehicle.close()
        graph.stop()
    return {'seconds': seconds, 'sent': sent, 'answered_fraction': len(latencies_ms) / sent,
            'latency_ms': {'p50': float(np.percentile(latencies_ms, 50)),
                           'p99': float(np.percentile(latencies_ms, 99)),
                           'max': float(latencies_ms.max())}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=30.0,
                        help='length of each 500 Hz flight')
    args = parser.parse_args()
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    with tempfile.TemporaryDirectory(prefix='bench-telemetry-') as root:
        figures = {name: measure(Path(root), compose, args.seconds, DOMAIN_BASE + index)
                   for index, (name, compose) in enumerate((('composed', True),
                                                            ('multi_process', False)))}
    write_results('telemetry', {'rt_priority': RT_PRIORITY, **figures})


if __name__ == '__main__':
    main()
