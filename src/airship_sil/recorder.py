"""The recorder node: raw CDR subscriptions to every topic of the contract into one bag.

Messages are stamped with their own sim time; the bag is flushed (a zstd chunk closed) every
`flush_period_s` of sim time (default 0.25 s: a crash of the recorder loses at most that;
shorter chunks compress worse) and whenever the stream has paused for `idle_flush_s` (default
0.25 s, 0: never; a crash of the graph loses nothing), and closed properly on SIGINT/SIGTERM
after the messages already delivered have been written. Lost messages (the middleware's
message-lost events) are counted per topic and written into the bag's metadata.

Parameters: `bag` (directory to create), `flush_period_s`, `idle_flush_s`, `odometry_qos`
(sensor_data for telemetry), `run_metadata` (a JSON string kept in the bag's metadata: the
scenario, seed and controller of the run) and the graph parameters of the runtime, from which
it knows how many writers each topic has. Once it has matched them all it announces that it is
ready (contract.READY_STATUS), and the source starts the clock only then: the bag misses
nothing of the first step. Composed with the loop (`airship_sil.compose`), it reads the topics
written in its process from their bus (`airship_runtime.bus`), the same bytes.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import NoReturn

from rclpy.event_handler import QoSMessageLostInfo, SubscriptionEventCallbacks
from rclpy.executors import Executor
from rclpy.node import Node

from airship_msgs import contract
from airship_msgs.codec import CodecError, message_class, stamp_ns
from airship_runtime.bus import LocalBus, on_bus
from airship_runtime.ros import (
    GRAPH_PARAMETERS,
    Diagnostics,
    ReadyAnnouncer,
    graph_topology,
    node_parameters,
    ros_qos,
    run,
    unmatched,
)
from airship_runtime.scheduling import scheduling
from airship_runtime.step import ConfigError
from airship_sil.bag import RUN_METADATA_FILE, RUN_METADATA_KEY, BagWriter


class RecorderNode(Node):
    """Subscribes every contract topic (raw; from `bus` those written in its process) and writes
    what arrives."""

    def __init__(self, bus: LocalBus | None = None) -> None:
        super().__init__('recorder', namespace=contract.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True)
        self.settings = node_parameters(self)
        if 'bag' not in self.settings:
            raise ConfigError('recorder: parameter bag (the bag directory to create) is required')
        bag = Path(self.settings['bag'])
        if bag.exists():
            raise ConfigError(f'recorder: bag {bag} exists already; give a new directory')
        flush_period_s = float(self.settings.get('flush_period_s', 0.25))  # s of sim time
        if not 0.0 < flush_period_s <= 1.0:
            raise ConfigError(f'recorder: flush_period_s is {flush_period_s}; allowed: 0 < s <= 1')
        self._flush_ns = round(flush_period_s * 1e9)
        topics = {topic.resolved(): topic for topic in contract.TOPICS}
        self.bag = BagWriter(bag, {name: topic.type_name for name, topic in topics.items()})
        self._run_metadata = str(self.settings.get('run_metadata', '{}'))
        (bag / RUN_METADATA_FILE).write_text(self._run_metadata + '\n')
        self.lost = dict.fromkeys(topics, 0)
        self.undecodable = 0
        self._closed = False
        self._next_flush_ns = self._flush_ns
        self._last_receive = time.monotonic()
        try:
            odometry_qos = contract.qos_profile(str(self.settings.get('odometry_qos', 'lockstep')))
        except ValueError as exc:
            raise ConfigError(f'odometry_qos: {exc}') from None
        graph = graph_topology({key: self.settings[key] for key in GRAPH_PARAMETERS
                                if key in self.settings})
        self._expected = []
        for name, topic in topics.items():
            if on_bus(bus, graph, topic.name):
                bus.subscribe(topic.name, lambda cdr, name=name: self._on_message(name, cdr),
                              deferred=True)           # off the command's path
                continue
            qos = odometry_qos if topic is contract.ODOM and not odometry_qos.reliable else (
                contract.RECORDER_QOS)
            subscription = self.create_subscription(
                message_class(topic.type_name), name,
                lambda cdr, name=name: self._on_message(name, cdr), ros_qos(qos), raw=True,
                event_callbacks=SubscriptionEventCallbacks(
                    message_lost=lambda info, name=name: self._on_lost(name, info)))
            if topic is not contract.DIAGNOSTICS:
                self._expected.append((subscription, 'publishers', graph.required_writers(topic)))
        self._diagnostics = Diagnostics(self, bus)
        self._ready: ReadyAnnouncer | None = None
        self._barrier = self.create_timer(0.01, self._poll_barrier)
        self._idle_flush_s = float(self.settings.get('idle_flush_s', 0.25))
        if self._idle_flush_s > 0.0 and self._expected:   # composed, it shares the loop's fate
            self.create_timer(self._idle_flush_s, self._flush_when_idle)

    def _poll_barrier(self) -> None:
        if self._barrier is None:        # a call the executor had queued before the timer went
            return
        if not unmatched(self._expected, self.context.get_domain_id()):
            self.destroy_timer(self._barrier)
            self._barrier = None
            self._ready = ReadyAnnouncer(self, self._diagnostics)

    def _flush_when_idle(self) -> None:
        if time.monotonic() - self._last_receive >= self._idle_flush_s:
            self.bag.flush()

    def _on_message(self, topic: str, cdr: bytes) -> None:
        try:
            stamp = stamp_ns(cdr)
        except CodecError:
            self.undecodable += 1
            return
        self.bag.write(topic, stamp, cdr)
        self._last_receive = time.monotonic()
        if self._ready is not None and topic != contract.DIAGNOSTICS.resolved():
            self._ready.stop()                   # the clock runs
            self._ready = None
        if stamp >= self._next_flush_ns:
            self.bag.flush()
            self._next_flush_ns = stamp + self._flush_ns
            if self._diagnostics.due(stamp):
                self._diagnostics.publish(stamp, {'messages': sum(self.bag.counts.values()),
                                                  'lost': sum(self.lost.values()),
                                                  'undecodable': self.undecodable,
                                                  'scheduling': scheduling()})

    def _on_lost(self, topic: str, info: QoSMessageLostInfo) -> None:
        self.lost[topic] += info.total_count_change

    def before_exit(self, executor: Executor) -> None:
        """Write what the middleware has already delivered (until 0.3 s without a message, at
        most 10 s)."""
        deadline = time.monotonic() + 10.0
        self._last_receive = time.monotonic()
        while time.monotonic() - self._last_receive < 0.3 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)

    def destroy_node(self) -> None:
        """Close the bag (also after an error) with the counts of lost messages in its metadata."""
        if not self._closed:
            self._closed = True
            self.bag.close({'airship_sil.lost_messages': json.dumps(self.lost),
                            RUN_METADATA_KEY: self._run_metadata})
            self.get_logger().info(f'{self.bag.path}: {sum(self.bag.counts.values())} messages, '
                                   f'{sum(self.lost.values())} lost')
        super().destroy_node()


def main(args: list[str] | None = None) -> NoReturn:
    """Console entry: `python -m airship_sil.recorder --ros-args -p bag:=DIR`."""
    run(lambda: [RecorderNode()], args if args is not None else sys.argv)


if __name__ == '__main__':
    main()
