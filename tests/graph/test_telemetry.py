"""Telemetry mode: observer, controller and trajectory generator on odometry from outside.

A test vehicle (the plant core flown open loop on its trim command) publishes odometry with the
sensor-data QoS at about 50 Hz with jitter, stamped by the wall clock; then falls silent, then
comes back, then sends bad messages.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable

import numpy as np
import pytest
import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_msgs import contract, convert
from airship_msgs.msg import ActuatorCommand
from airship_runtime.ros import ros_qos
from airship_runtime.topology import topology
from airship_sil.cli import main
from airship_sil.graph import Graph, graph_parameters, parameter_file
from airship_sim.plant import Plant

WATCHDOG_S = 0.3


def stamp_ns(time_message: Time) -> int:
    return time_message.sec * 1_000_000_000 + time_message.nanosec


def wall_stamp(t_s: float) -> Time:
    sec, nanosec = divmod(round(t_s * 1e9), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)
PERIOD_S = 0.02


class Vehicle:
    """The test's airship: publishes odometry, listens to commands and diagnostics."""

    def __init__(self, domain_id: int) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node('vehicle', namespace=contract.NAMESPACE, context=self.context)
        self.odometry = self.node.create_publisher(Odometry, contract.ODOM.name,
                                                   ros_qos(contract.SENSOR_QOS))
        self.commands: list[tuple[float, ActuatorCommand]] = []
        self.diagnostics: list[tuple[float, object]] = []
        self.command_subscription = self.node.create_subscription(
            ActuatorCommand, contract.ACTUATORS.name,
            lambda m: self.commands.append((time.monotonic(), m)), ros_qos(contract.LOCKSTEP_QOS))
        self.node.create_subscription(DiagnosticArray, contract.DIAGNOSTICS.name,
                                      self._on_diagnostics, 50)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.plant = Plant(load_scenario('paper', duration_s=60.0))
        self.plant.step(self.plant.trim.actuators)     # compiles the model before the clock runs
        self.stamps: list[int] = []
        self.rng = np.random.default_rng(7)

    def _on_diagnostics(self, array: DiagnosticArray) -> None:
        for status in array.status:
            self.diagnostics.append((time.monotonic(), status))

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def wait(self, condition: Callable[[], bool], graph: Graph, timeout_s: float = 120) -> None:
        deadline = time.monotonic() + timeout_s
        while not condition():
            assert time.monotonic() < deadline, 'timed out'
            assert graph.failed() is None, graph.failed().last_lines()
            self.spin_for(0.05)

    def message(self) -> Odometry:
        """The plant's measured odometry now, stamped by the wall clock."""
        odometry = self.plant.measured_odometry()
        data = convert.topic_codec(contract.ODOM).encode(
            time.time_ns(), {'eta': odometry.eta, 'nu': odometry.nu, 'std': odometry.std})
        return deserialize_message(data, Odometry)

    def publish(self, message: Odometry) -> None:
        self.odometry.publish(message)
        self.stamps.append(stamp_ns(message.header.stamp))

    def feed(self, seconds: float, bad: dict[float, Callable[[Odometry], None]] | None = None
             ) -> float:
        """Publish odometry at about 50 Hz (+-5 ms jitter) for `seconds`; `bad`: at these times
        (s into the feed) send a spoiled copy first. The wall time of the last message."""
        start = last = time.monotonic()
        pending = dict(bad or {})
        while time.monotonic() - start < seconds:
            period = PERIOD_S + self.rng.uniform(-0.005, 0.005)
            self.spin_for(max(0.0, last + period - time.monotonic()))
            for _ in range(round(period / 0.002)):
                self.plant.step(self.plant.trim.actuators)
            message = self.message()
            for at in [at for at in pending if time.monotonic() - start >= at]:
                spoiled = self.message()
                pending.pop(at)(spoiled)
                self.odometry.publish(spoiled)
            self.publish(message)
            last = time.monotonic()
        return last

    def status(self, node: str, since: float) -> list[object]:
        name = f'{contract.NAMESPACE}/{node}'
        return [status for t, status in self.diagnostics if t >= since and status.name == name]

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.mark.parametrize('compose', [False, True], ids=['multi_process', 'composed'])
def test_watchdog_rejections_and_stamp_driven_steps(compose: bool, tmp_path, domain_ids) -> None:
    """One process per node, or the three composed in one (the default of `airship-sil run
    --source telemetry`) with the recorder apart."""
    domain_id = domain_ids()
    scenario = load_scenario('paper', duration_s=60.0)
    parameters = graph_parameters('paper', scenario, load_observer_config(),
                                  load_controller_config(kind='usmc'), tmp_path / 'bag',
                                  telemetry=True, watchdog_timeout_s=WATCHDOG_S)
    graph = Graph(tmp_path, parameter_file(tmp_path / 'ros_parameters.yaml', parameters), domain_id,
                  compose=compose, telemetry=True)
    graph.start()
    vehicle = Vehicle(domain_id)
    try:
        # the observer subscribes odometry once its outputs are matched (the trajectory
        # generator answers the estimate of each accepted odometry, not the odometry)
        readers = topology('telemetry', recorded=True).readers(contract.ODOM)
        assert readers == 2                                         # and the recorder
        vehicle.wait(lambda: vehicle.odometry.get_subscription_count() >= readers
                     and vehicle.command_subscription.get_publisher_count() >= 1, graph)
        # The first steps of each node (caches, buffers): on a slow day they take more than the
        # first second (this test failed so on 2026-12-17 on the commit that had passed the day
        # before), so feed until an odometry is answered, for 6 s at most.
        for _ in range(12):
            vehicle.feed(0.5)
            first = set(vehicle.stamps)
            if any(stamp_ns(m.header.stamp) in first for _, m in vehicle.commands):
                break
        assert any(stamp_ns(m.header.stamp) in first for _, m in vehicle.commands), \
            'no odometry of the first 6 s answered'
        counted_from = len(vehicle.stamps)
        vehicle.feed(2.0)
        fed = set(vehicle.stamps[counted_from:])
        answered = [m for _, m in vehicle.commands if stamp_ns(m.header.stamp) in fed]
        assert len(answered) >= 0.8 * len(fed)          # best effort, newest wins: most of them
        assert np.median([m.thrust for m in answered]) > 1.0        # flying, not the safe command

        silent_from = vehicle.feed(0.5)
        vehicle.spin_for(1.0)
        safe = [(t, m) for t, m in vehicle.commands if t > silent_from and m.thrust == 0.0
                and m.rudder == 0.0 and m.elevator_left == 0.0 and m.tail_thrust == 0.0]
        assert safe, 'no safe command'
        # within the timeout plus one odometry period (plus the watchdog's 50 ms tick and
        # 100 ms for this machine's scheduling stalls)
        assert safe[0][0] - silent_from <= WATCHDOG_S + PERIOD_S + 0.05 + 0.1
        errors = [s for s in vehicle.status('controller', silent_from) if s.level == b'\x02']
        assert errors and 'safe command' in errors[0].message

        back = time.monotonic()
        vehicle.feed(1.5)
        resumed = [m for t, m in vehicle.commands if t > back + 0.2]
        assert resumed and all(m.thrust > 0.0 for m in resumed[-10:])
        assert [s for s in vehicle.status('controller', back) if s.level == b'\x00']

        def nan(m: Odometry) -> None:
            m.pose.pose.position.x = math.nan

        def quaternion(m: Odometry) -> None:
            m.pose.pose.orientation.w *= 1.5

        def frame(m: Odometry) -> None:
            m.header.frame_id = 'map'

        def backwards(m: Odometry) -> None:
            m.header.stamp = wall_stamp(time.time() - 10.0)

        spoilt = time.monotonic()
        vehicle.feed(2.5, {0.2: nan, 0.4: quaternion, 0.6: frame, 0.8: backwards})
        assert graph.failed() is None                               # nobody crashed
        observer = vehicle.status('observer', spoilt)[-1]
        counts = {item.key: item.value for item in observer.values}
        assert {key: counts[key] for key in counts if key.startswith('rejected_')} == {
            'rejected_non_finite': '1', 'rejected_non_unit_quaternion': '1',
            'rejected_wrong_frame': '1', 'rejected_stamp_not_increasing': '1'}
        assert observer.level == b'\x01'
        assert [m for t, m in vehicle.commands if t > spoilt + 2.0 and m.thrust > 0.0]

        clean = time.monotonic()              # no rejection for a whole diagnostics period:
        while time.monotonic() - clean < 6.0:     # the level is OK again
            vehicle.feed(0.5)
            later = vehicle.status('observer', clean)
            if later and later[-1].level == b'\x00':
                break
        assert later and later[-1].level == b'\x00', [(s.level, s.message) for s in later]
    finally:
        vehicle.close()
        graph.stop()
    # The bag of the flight is analysed without truth: errors of the estimate, its own time.
    code = main(['analyse', str(tmp_path / 'bag'), '--out', str(tmp_path / 'analysis')])
    assert code == 0
    run = json.loads((tmp_path / 'analysis' / 'metrics.json').read_text())['controllers']['usmc']
    assert run['tracked_from'] == 'estimate' and run['steps'] > 200        # 50 Hz for > 8 s
    assert 5.0 < run['whole_run']['end_s'] < 60.0                         # the flight, not 200 s
    assert run['whole_run']['horizontal_error_m']['max'] is not None
    assert run['whole_run']['lumped_uncertainty_rmse'] == [None] * 6      # needs truth
    assert 'no truth' in (tmp_path / 'analysis' / 'report.html').read_text()
