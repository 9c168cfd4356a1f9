"""The rclpy runtime: one class wires a node's spec and step function to ROS.

Raw CDR in and out (`Publisher.publish(bytes)`, raw subscriptions), the contract's codecs in
between, the join rule of `airship_runtime.join`, the start barrier from the topology's counts,
diagnostics, and the clock of a source (lockstep, or a wall-clock timer in real time). Every
mode runs through it: one node per process, the loop composed on one executor, replay and
telemetry; the in-process scheduler runs the same steps without it.
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, NoReturn, cast

import rclpy
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, QoSPublisherMatchedInfo
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from airship_msgs import contract, convert
from airship_msgs.codec import CodecError, message_class, stamp_ns
from airship_msgs.contract import Qos
from airship_runtime.bus import LocalBus, on_bus
from airship_runtime.deadlines import Deadlines
from airship_runtime.join import STALL_REPORT_S, Joiner
from airship_runtime.latency import ComputeTime, LatencyHistogram
from airship_runtime.scheduling import request_rt_priority, scheduling
from airship_runtime.step import (
    FAILURE_EXIT_CODE,
    ConfigError,
    SourceStep,
    Step,
    WatchedStep,
    exit_process,
    message_kind,
)
from airship_runtime.topology import RECORDER, SOURCES, Topology, topology

#: Parameters that rclpy declares on every node; they are not the step's.
ROS_PARAMETERS = ('use_sim_time', 'start_type_description_service')
#: How often a node reports on /diagnostics, in stamp time (ns).
DIAGNOSTICS_PERIOD_NS = 1_000_000_000
#: The watchdog's safe output is sent this often (s).
SAFE_PERIOD_S = 0.05
#: How often a node announces contract.READY_STATUS until its first input (s).
READY_PERIOD_S = 0.1


def ros_qos(qos: Qos) -> QoSProfile:
    """The rclpy profile of a contract QoS."""
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE if qos.reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
                      durability=DurabilityPolicy.VOLATILE)


def node_parameters(node: Node) -> dict[str, Any]:
    """The parameters a parameter file set on `node` (lists as tuples)."""
    values = {}
    for key, parameter in node.get_parameters_by_prefix('').items():
        if key in ROS_PARAMETERS or key.startswith('qos_overrides.'):
            continue
        value = parameter.value
        listed = isinstance(value, (list, tuple)) or hasattr(value, 'tolist')
        values[key] = tuple(value) if listed else value
    return values


#: The graph parameters that every node gets (`graph_topology` reads them and odometry_qos).
GRAPH_PARAMETERS = ('source', 'record', 'realtime', 'retimed')


def graph_topology(settings: dict[str, Any]) -> Topology:
    """The topology named by a node's graph parameters (popped from `settings`)."""
    source = str(settings.pop('source', 'simulator'))
    if source not in SOURCES:
        raise ConfigError(f'source: {source!r} is not one of {", ".join(SOURCES)}')
    record = settings.pop('record', False)
    realtime = settings.pop('realtime', False)
    retimed = settings.pop('retimed', False)
    for name, value in (('record', record), ('realtime', realtime), ('retimed', retimed)):
        if not isinstance(value, bool):
            raise ConfigError(f'{name}: {value!r} is not a boolean')
    try:
        odometry_qos = contract.qos_profile(str(settings.pop('odometry_qos', 'sensor_data')))
    except ValueError as exc:
        raise ConfigError(f'odometry_qos: {exc}') from None
    return topology(source, recorded=record, odometry_qos=odometry_qos, realtime=realtime,
                    retimed=retimed)


class Diagnostics:
    """One node's /diagnostics: a DiagnosticArray with its status, at most once a period, on
    the middleware and to the readers in its process (`bus`)."""

    def __init__(self, node: Node, bus: LocalBus | None = None) -> None:
        self._name = node.get_fully_qualified_name()
        self._publisher = node.create_publisher(message_class(convert.DIAGNOSTICS_TYPE),
                                                contract.DIAGNOSTICS.name, 10)
        self._bus = bus
        self._last: int | None = None

    def due(self, stamp: int) -> bool:
        return self._last is None or stamp - self._last >= DIAGNOSTICS_PERIOD_NS

    def publish(self, stamp: int, values: dict[str, object], level: int = 0,
                message: str = 'ok') -> None:
        self._last = stamp
        self._send(convert.encode_diagnostics(stamp, self._name, values, level, message))

    def announce_ready(self) -> None:
        """The contract.READY_STATUS, stamped 0 (before the clock); the period is not touched."""
        self._send(convert.encode_diagnostics(0, self._name, {}, 0, contract.READY_STATUS))

    def _send(self, data: bytes) -> None:
        self._publisher.publish(data)
        if self._bus is not None:
            self._bus.publish(contract.DIAGNOSTICS.name, data)
            self._bus.drain()


def unmatched(expected: Sequence[tuple[Any, str, int | None]], domain_id: int) -> list[str]:
    """Of (publisher or subscription, 'subscriptions' | 'publishers', how many or None for
    any), those that have
    matched fewer, as `topic: matched/expected kind` for the log. ConfigError when an input has
    more publishers than the topology declares: another graph (or a tool) publishes on this ROS
    domain, and its messages would mix with ours. Extra subscriptions (someone watching) are
    harmless."""
    missing = []
    for endpoint, kind, count in expected:
        if count is None:                        # written from outside (a vehicle): any number
            continue
        matched = (endpoint.get_subscription_count() if kind == 'subscriptions'
                   else endpoint.get_publisher_count())
        if matched < count:
            missing.append(f'{endpoint.topic_name}: {matched}/{count} {kind}')
        elif kind == 'publishers' and matched > count:
            raise ConfigError(f'ROS domain {domain_id}: {endpoint.topic_name} has {matched} '
                              f'publishers where the graph has {count}; another graph runs on '
                              'this domain (give another --domain-id)')
    return missing


class ReadyAnnouncer:
    """Announces contract.READY_STATUS on a node's diagnostics every READY_PERIOD_S until
    `stop()`.

    A writer that has matched a reader does not mean that the reader has matched the writer,
    and a volatile reader drops what a writer it does not know yet sends (Fast DDS). So the
    source starts the clock only once every node has announced that its own endpoints, readers
    included, have matched."""

    def __init__(self, node: Node, diagnostics: Diagnostics) -> None:
        self._node = node
        self._diagnostics = diagnostics
        diagnostics.announce_ready()
        self._timer = node.create_timer(READY_PERIOD_S, diagnostics.announce_ready)

    def stop(self) -> None:
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None


class NodeRuntime(Node):
    """A node of the graph: its spec from the topology, its step function, raw CDR on ROS.

    It subscribes to its inputs only once its outputs have matched their readers (so the first
    message is never lost), starts a source's clock once its inputs have matched their writers
    too, and counts inputs that do not decode or are rejected, per topic and reason. With a
    `bus` (nodes composed in one process), a topic written inside the process reaches the
    readers there through it, and the middleware only the readers outside.
    """

    def __init__(self, name: str, make_step: Callable[[dict[str, Any]], Step],
                 bus: LocalBus | None = None) -> None:
        super().__init__(name, namespace=contract.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True)
        settings = node_parameters(self)
        self.topology = graph_topology(settings)
        self.spec = self.topology.node(name)
        self.realtime = self.topology.realtime and self.spec.is_source
        watchdog_s = settings.pop('watchdog_timeout_s', 0.0)
        if not isinstance(watchdog_s, (int, float)) or isinstance(watchdog_s, bool) or not (
                0.0 <= watchdog_s <= 60.0):
            raise ConfigError(f'watchdog_timeout_s: {watchdog_s!r}; allowed: 0 (off) to 60 s')
        self.step_function = make_step(settings)
        self._prepare = getattr(self.step_function, 'prepare', None)
        self.joiner = Joiner(self.spec, newest_wins=self.topology.newest_wins,
                             next_stamp=getattr(self.step_function, 'next_stamp', lambda _: 0))
        kind = message_kind(self.step_function)
        self._codecs = {topic.name: convert.topic_codec(topic, kind)
                        for topic in (*self.spec.outputs, *(i.topic for i in self.spec.inputs))}
        self.bus = bus
        qos = ros_qos(contract.OUTPUT_QOS)
        #: Readers of each output through the middleware (outside the process, with a bus),
        #: kept by the publishers' matched events.
        self._outside_readers: dict[str, int] = {}
        self._outputs = [(topic.name, self.create_publisher(
            message_class(topic.type_name), topic.name, qos,
            event_callbacks=PublisherEventCallbacks(matched=lambda info, name=topic.name:
                                                    self._on_matched(name, info))))
            for topic in self.spec.outputs]
        self._count_outside_readers()
        inside = bus.nodes if bus is not None else frozenset()
        #: The start barrier: (endpoint, kind, how many it must match), from the topology.
        self._expected: list[tuple[Any, str, int | None]] = [
            (publisher, 'subscriptions', self.topology.readers(topic, besides=inside))
            for topic, (_, publisher) in zip(self.spec.outputs, self._outputs)]
        self.diagnostics = Diagnostics(self, bus)
        self.finished = Future()
        self.rejected: dict[str, int] = {}
        self._rejected_reported: dict[str, int] = {}
        self.steps = 0
        self._started_at = time.monotonic()
        self._last_step_wall = time.monotonic()
        self._subscriptions_made = False
        self.safe = False
        self._published_at: dict[int, float] = {}
        self.latencies = LatencyHistogram()
        #: The wall time of the steps, and of the preparations for the next, per report period.
        self.step_time, self.prepare_time = ComputeTime('step_time'), ComputeTime('prepare_time')
        #: A source's step period (ns; 0 for the others), and a real-time source's deadlines.
        self._period_ns = (cast(SourceStep, self.step_function).period_ns
                           if self.spec.is_source else 0)
        self.deadlines = Deadlines(self._period_ns / 1e9) if self.realtime else None
        self._guards_overload = False
        #: Why the node stopped before its end (one line; its process exits with an error).
        self.failure: str | None = None
        # Inputs of the previous step close the loop's cycle: they are subscribed at once, the
        # others only once every output reaches its readers.
        self._subscribe('previous')
        #: The source's second barrier: the nodes that have not announced they are ready.
        self._not_ready: set[str] = set()
        self._ready: ReadyAnnouncer | None = None
        if self.spec.is_source:
            self._not_ready = {f'{contract.NAMESPACE}/{spec.name}' for spec in self.topology.nodes
                               if spec is not self.spec}
            if self.topology.recorded:
                self._not_ready.add(f'{contract.NAMESPACE}/{RECORDER}')
            self._readiness = self._input(contract.DIAGNOSTICS, self._on_readiness, 50)
        self._barrier = self.create_timer(0.01, self._poll_barrier)
        self._barrier_polls = 0
        if watchdog_s > 0.0:
            self._watchdog_s = float(watchdog_s)
            self.create_timer(SAFE_PERIOD_S, self._watchdog)
        if not self.topology.newest_wins and not all(
                on_bus(bus, self.topology, item.topic.name)
                for item in self.spec.inputs):       # the bus never keeps a node waiting
            self.create_timer(STALL_REPORT_S / 2, self._report_stall)

    # --- start --------------------------------------------------------------------------------
    def _missing(self) -> list[str]:
        """What the start barrier still waits for, for the log."""
        missing = unmatched(self._expected, self.context.get_domain_id())
        if not missing and self._not_ready:
            missing.append(f'ready: {", ".join(sorted(self._not_ready))}')
        return missing

    def _on_readiness(self, data: bytes) -> None:
        for name, values in convert.decode_diagnostics(data).items():
            if values['message'] == contract.READY_STATUS:
                self._not_ready.discard(name)

    def _poll_barrier(self) -> None:
        if self._barrier is None:        # a call the executor had queued before the timer went
            return
        missing = self._missing()
        if missing:
            self._barrier_polls += 1
            if self._barrier_polls % 500 == 0:
                self.get_logger().info(f'waiting for: {"; ".join(missing)}')
            return
        if not self._subscriptions_made:
            self._subscriptions_made = True
            self._subscribe('same')
            return                                   # and those inputs find their writers
        self.destroy_timer(self._barrier)
        self._barrier = None
        self._count_outside_readers()       # the matched events may trail the barrier's count
        if self.spec.is_source:
            if self._readiness is None:
                self.bus.unsubscribe(contract.DIAGNOSTICS.name, self._on_readiness)
            else:
                self.destroy_subscription(self._readiness)
            self._start_clock()
        else:
            self._ready = ReadyAnnouncer(self, self.diagnostics)

    def _subscribe(self, join: str) -> None:
        for item in self.spec.inputs:
            if item.join != join:
                continue
            subscription = self._input(item.topic, lambda data, name=item.topic.name:
                                       self._on_input(name, data), ros_qos(item.qos))
            if subscription is not None:
                self._expected.append((subscription, 'publishers',
                                       self.topology.required_writers(item.topic)))

    def _input(self, topic: contract.Topic, reader: Callable[[bytes], None],
               qos: QoSProfile | int) -> Any:
        """Read `topic` (raw CDR): from the bus if every writer is in this process (None), else
        through a subscription (returned)."""
        if on_bus(self.bus, self.topology, topic.name):
            self.bus.subscribe(topic.name, reader)
            return None
        return self.create_subscription(message_class(topic.type_name), topic.name, reader,
                                        qos, raw=True)

    def _count_outside_readers(self) -> None:
        self._outside_readers = {topic: publisher.get_subscription_count()
                                 for topic, publisher in self._outputs}

    def _on_matched(self, topic: str, info: QoSPublisherMatchedInfo) -> None:
        self._outside_readers[topic] = info.current_count

    def _start_clock(self) -> None:
        self.get_logger().info(f'clock starts{" in real time" if self.realtime else ""}')
        self._started_at = time.monotonic()
        if self.realtime:
            self.deadlines.start(time.monotonic())
            self._guards_overload = scheduling().startswith('SCHED_FIFO')
            self.create_timer(self.deadlines.period_s, self._on_tick)
        self._run(*self.joiner.begin())

    # --- steps --------------------------------------------------------------------------------
    def _on_input(self, topic: str, data: bytes) -> None:
        try:
            arrays = self._codecs[topic].decode(data)
            stamp = stamp_ns(data)
        except convert.Rejected as exc:
            self._reject(topic, exc.reason)
            return
        except CodecError:
            self._reject(topic, 'undecodable')
            return
        if self.realtime:                               # a source's input answers its step
            published_at = self._published_at.pop(stamp, None)
            if published_at is not None:
                self.latencies.add(time.monotonic() - published_at)
        for step_stamp, inputs in self.joiner.offer(topic, stamp, arrays):
            self._run(step_stamp, inputs)

    def _reject(self, topic: str, reason: str) -> None:
        key = f'rejected_{reason}'
        self.rejected[key] = self.rejected.get(key, 0) + 1
        self.get_logger().warning(f'{topic}: input rejected ({reason})', throttle_duration_sec=1.0)

    def _on_tick(self) -> None:
        """A step of the source in real time; its deadlines counted (`Deadlines`). At real-time
        priority, a loop that misses most of a window's deadlines is stopped as overloaded."""
        if self.finished.done():
            return
        self.deadlines.tick(time.monotonic(), self.joiner.answered())
        overload = self.deadlines.overload() if self._guards_overload else None
        if overload is not None:
            instead = '' if self.bus is not None else 'composed (the default), '
            self.failure = (f'real time at {scheduling()}: {overload}: the machine cannot keep '
                            'this loop in real time, and a loop at real-time priority that cannot '
                            'keep up starves what runs below it (the recorder, the runner); '
                            f'stopped. Fly it {instead}with --rt-priority 0, or in lockstep')
            self.get_logger().error(self.failure)
            self._report(self.joiner.last_stamp or 0, force=True, level=2, message=self.failure)
            self.finished.set_result(self.steps)
            return
        self._run(*self.joiner.source_step())

    def halt(self) -> None:
        """Step no more (the process stops; composed, its recorder still writes what is
        queued)."""
        if not self.finished.done():
            self.finished.set_result(self.steps)

    def _run(self, stamp: int, inputs: dict[str, Any]) -> None:
        if self.finished.done():
            return
        if self._ready is not None:
            self._ready.stop()
            self._ready = None
        started = time.perf_counter()
        outputs = self.step_function.step(stamp, inputs)
        self.step_time.add(time.perf_counter() - started)
        if outputs is None:
            self._report(stamp, force=True)
            self.get_logger().info(f'done: {self.steps} steps in '
                                   f'{time.monotonic() - self._started_at:.3f} s'
                                   f'{self._realtime_summary()}')
            self.finished.set_result(self.steps)
            return
        self._publish(stamp, outputs)
        self.steps += 1
        self._last_step_wall = time.monotonic()
        if self.safe:
            self.safe = False
            self.get_logger().info('inputs are back: control resumed')
            self._report(stamp, force=True)
        elif self.diagnostics.due(stamp):
            self._report(stamp)
        if self._prepare is not None:           # while the next inputs are on their way
            started = time.perf_counter()
            self._prepare()
            self.prepare_time.add(time.perf_counter() - started)
        if self.bus is not None:
            self.bus.drain()

    def _publish(self, stamp: int, outputs: dict[str, Any]) -> None:
        """Encode each output that someone reads; to the middleware's readers, then queued for
        those in the process (the caller drains the bus)."""
        if self.realtime:
            self._published_at[stamp] = time.monotonic()
            self._published_at.pop(stamp - 100 * self._period_ns, None)
        bus = self.bus
        for topic, publisher in self._outputs:
            value = outputs.get(topic)
            outside = self._outside_readers[topic]
            inside = bus is not None and bus.has_readers(topic)
            if value is None or not (outside or inside):
                continue                      # nobody reads it now: not worth encoding
            data = value if isinstance(value, bytes) else self._codecs[topic].encode(stamp, value)
            if outside:
                publisher.publish(data)
            if inside:
                bus.publish(topic, data)

    def _watchdog(self) -> None:
        silent_s = time.monotonic() - self._last_step_wall
        if silent_s < self._watchdog_s:
            return
        now = time.time_ns()
        self._publish(now, cast(WatchedStep, self.step_function).safe_outputs())
        if self.bus is not None:
            self.bus.drain()
        entering = not self.safe
        self.safe = True
        if entering:
            self.get_logger().error(f'no input for {silent_s:.2f} s: safe command')
        self._report(now, force=entering, level=2,          # at once, then once a period
                     message=f'no input for {silent_s:.2f} s: safe command')

    def _report_stall(self) -> None:
        waited_s = time.monotonic() - self._last_step_wall
        waiting = self.joiner.waiting_for()
        if not waiting or waited_s < STALL_REPORT_S or self.finished.done():
            return
        writers = sorted({name for topic in waiting for name in self.topology.writer_names(topic)})
        self._report(self.joiner.last_stamp or 0, force=True, level=1,
                     message=f'waiting {waited_s:.1f} s for {", ".join(waiting)}',
                     extra={'waiting_for': ','.join(writers), 'waiting_s': f'{waited_s:.1f}'})

    # --- diagnostics --------------------------------------------------------------------------
    def status(self) -> dict[str, object]:
        """The runtime's own figures, then the step's."""
        values: dict[str, object] = {
            'step': self.steps, 'sim_time_s': f'{(self.joiner.last_stamp or 0) / 1e9:.3f}',
            'wall_time_s': f'{time.monotonic() - self._started_at:.3f}',
            'stale_inputs': self.joiner.overtaken, 'safe_command': self.safe,
            'scheduling': scheduling(), **self.step_time.figures(),
            **self.prepare_time.figures(), **self.step_function.status()}
        if self.realtime:
            values.update(self._realtime_figures())
        return values

    def _realtime_figures(self) -> dict[str, object]:
        """A real-time source's deadlines (more than its steps when the timer let ticks pass),
        how many of them it missed, and its command latency (ms, 3 decimals)."""
        p50_s, p99_s = self.latencies.percentiles(50, 99)
        return {'deadlines': self.deadlines.count, 'missed_deadlines': self.deadlines.missed,
                'latency_p50_ms': f'{p50_s * 1e3:.3f}', 'latency_p99_ms': f'{p99_s * 1e3:.3f}',
                'latency_max_ms': f'{self.latencies.max_s * 1e3:.3f}'}

    def _realtime_summary(self) -> str:
        """'; missed deadlines N of D, command latency p50 / p99 / max A / B / C ms' for a source in
        real time (its log keeps them when the bag cannot: a recorder starved by a loop that
        cannot keep up), else ''."""
        if not self.realtime:
            return ''
        figures = self._realtime_figures()
        return (f'; missed deadlines {figures["missed_deadlines"]} of {figures["deadlines"]}, '
                f'command latency p50 / p99 / '
                f'max {figures["latency_p50_ms"]} / {figures["latency_p99_ms"]} / '
                f'{figures["latency_max_ms"]} ms')

    def _report(self, stamp: int, force: bool = False, level: int = 0, message: str = 'ok',
                extra: dict[str, object] | None = None) -> None:
        if not force and not self.diagnostics.due(stamp):
            return
        values = {**self.status(), **(extra or {})}
        rejected = dict(self.rejected)
        if self.joiner.late:
            rejected['rejected_stamp_not_increasing'] = self.joiner.late
        new = {key: count - self._rejected_reported.get(key, 0) for key, count in rejected.items()}
        self._rejected_reported = rejected
        values.update(rejected)
        recent = sum(new.values())
        if recent and level == 0:
            level, message = 1, f'{recent} inputs rejected in the last period'
        self.diagnostics.publish(stamp, values, level, message)
        self.step_time.reset()
        self.prepare_time.reset()


def flush_publishers(nodes: Sequence[Node], timeout_s: float = 10.0) -> None:
    """Wait (at most `timeout_s` in all) until every reliable message these nodes published has
    been acknowledged, by the recorder above all, so that leaving loses nothing."""
    deadline = time.monotonic() + timeout_s
    for node in nodes:
        for publisher in node.publishers:
            remaining = max(0.0, deadline - time.monotonic())
            publisher.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))


def run(build: Callable[[], Sequence[Node]], args: Sequence[str] | None = None,
        bus: LocalBus | None = None) -> NoReturn:
    """The life of a node process: the scheduler asked for (`request_rt_priority`), initialise
    rclpy, build the nodes and spin them on one EventsExecutor until SIGINT, SIGTERM or a node's
    `finished` future (exit code 0). Configuration errors are one line on stderr and exit code 2.
    `bus`: the nodes' intra-process delivery, whose drains the executor resumes."""
    exit_process(_run(build, args, bus))


def _run(build: Callable[[], Sequence[Node]], args: Sequence[str] | None,
         bus: LocalBus | None) -> int:
    try:
        refused = request_rt_priority()
    except ConfigError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    rclpy.init(args=list(args) if args is not None else None,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = Future()

    def request_stop(reason: str) -> None:
        if not stop.done():
            stop.set_result(reason)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda number, _frame: request_stop(signal.Signals(number).name))
    nodes: list[Node] = []
    try:
        nodes = list(build())
        if refused:
            nodes[0].get_logger().warning(refused)
        executor = EventsExecutor()
        failures: list[BaseException] = []
        if bus is not None:                  # a drain goes on after the events queued meanwhile
            def resume() -> None:
                try:
                    bus.drain()
                except BaseException as exc:  # noqa: BLE001 (a Task would keep it to itself)
                    failures.append(exc)
                    request_stop('error')
            bus.wake = lambda: executor.create_task(resume)
        nodes[0].create_timer(0.1, lambda: None)        # lets Python run the signal handler
        for node in nodes:
            finished = getattr(node, 'finished', None)
            if finished is not None:
                finished.add_done_callback(lambda _: request_stop('finished'))
            executor.add_node(node)
        while not stop.done():        # with a timeout: the EventsExecutor of the wheels stalls
            executor.spin_until_future_complete(stop, timeout_sec=1.0)   # timers without one
        if failures:
            raise failures[0]
        failure = next((node.failure for node in nodes if getattr(node, 'failure', None)), None)
        nodes[0].get_logger().info(f'stopping ({"failure" if failure else stop.result()})')
        for node in nodes:
            getattr(node, 'halt', lambda: None)()
        for node in nodes:
            before_exit = getattr(node, 'before_exit', None)
            if before_exit is not None:
                before_exit(executor)
    except ValueError as exc:                           # ConfigError, pydantic's errors
        print(f'error: {exc}', file=sys.stderr)
        return 2
    else:
        if failure is not None:
            print(f'error: {failure}', file=sys.stderr)
            return FAILURE_EXIT_CODE
    finally:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)
        flush_publishers(nodes)
        if nodes:
            nodes[0].get_logger().info('published messages acknowledged')
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(name: str, make_step: Callable[[dict[str, Any]], Step]) -> NoReturn:
    """Console entry of one node: `python -m MODULE --ros-args --params-file FILE`."""
    run(lambda: [NodeRuntime(name, make_step)], sys.argv)
