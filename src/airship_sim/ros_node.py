"""What every node of the graph shares: parameters from ROS parameter files, diagnostics, spin.

Only the nodes import this module (it imports rclpy); the cores never do.
"""

from __future__ import annotations

import copy
import signal
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.executors import Executor
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.task import Future

from airship_msgs import contract
from airship_sim.config import ConfigError


#: Parameters that rclpy declares on every node; they are not the core's.
ROS_PARAMETERS = ('use_sim_time', 'start_type_description_service')


class GraphNode(Node):
    """A node of the graph: under the vehicle namespace, with whatever parameters its parameter
    file sets (validated by the core's config dataclass, not by ROS declarations).

    Graph parameters, common to all nodes: `await_recorder` (bool, default false): every
    output must also reach the recorder before the clock starts.
    """

    #: Parameters about the node's place in the graph, not its core's.
    GRAPH_PARAMETERS: tuple[str, ...] = ('await_recorder',)

    def __init__(self, name: str) -> None:
        super().__init__(name, namespace=contract.NAMESPACE,
                         automatically_declare_parameters_from_overrides=True)
        own = {}
        for key, parameter in self.get_parameters_by_prefix('').items():
            if key in ROS_PARAMETERS or key.startswith('qos_overrides.'):
                continue
            value = parameter.value
            own[key] = tuple(value) if isinstance(value, (list, tuple)) or hasattr(value, 'tolist') else value
        self.graph = {key: own.pop(key) for key in self.GRAPH_PARAMETERS if key in own}
        #: The parameters for the core (validated there).
        self.settings = own
        #: Done when the node's work is complete (the simulator's last step); ends `run`.
        self.finished = Future()
        #: Subscribers beyond the control loop that each output must reach before the start.
        self.extra_subscribers = int(bool(self.graph.get('await_recorder', False)))

    def before_exit(self, executor: Executor) -> None:
        """Called once the executor has stopped, before the publishers are flushed."""


def node_qos(name: str, parameter: str) -> QoSProfile:
    """The contract's QoS profile `name`, or a ConfigError that names the parameter."""
    try:
        return contract.qos_profile(str(name))
    except ValueError as exc:
        raise ConfigError(f'{parameter}: {exc}') from None


def warm_up(core: Any, exercise: Callable[[Any], object]) -> None:
    """Run `exercise` on a copy of `core` so that its jitted functions are compiled or loaded
    from the cache before the clock starts (the first call costs seconds, not microseconds)."""
    exercise(copy.deepcopy(core))


class StartBarrier:
    """Calls `on_ready` once every publisher has matched its expected number of subscriptions
    and every subscription has matched a publisher (matched on this endpoint's side, which is
    what reliable delivery needs). Lockstep starts only through these barriers: a message
    published before its reader is matched is lost, and one lost message stops the loop."""

    def __init__(self, node: Node, publishers: Sequence[tuple[Publisher, int]],
                 subscriptions: Sequence[Subscription], on_ready: Callable[[], None],
                 poll_s: float = 0.01, report_s: float = 5.0) -> None:
        self._node = node
        self._publishers = list(publishers)
        self._subscriptions = list(subscriptions)
        self._on_ready = on_ready
        self._polls_per_report = round(report_s / poll_s)
        self._polls = 0
        self._timer = node.create_timer(poll_s, self._poll)

    def missing(self) -> list[str]:
        """What is not matched yet, for the log."""
        missing = [f'{p.topic_name}: {p.get_subscription_count()}/{n} subscriptions'
                   for p, n in self._publishers if p.get_subscription_count() < n]
        missing += [f'{s.topic_name}: no publisher' for s in self._subscriptions
                    if s.get_publisher_count() < 1]
        return missing

    def _poll(self) -> None:
        missing = self.missing()
        if not missing:
            self._node.destroy_timer(self._timer)
            self._on_ready()
            return
        self._polls += 1
        if self._polls % self._polls_per_report == 0:
            self._node.get_logger().info(f'waiting for: {"; ".join(missing)}')


class Diagnostics:
    """Publishes one DiagnosticStatus of this node on /diagnostics, at most once per period."""

    def __init__(self, node: Node, period_s: float = 1.0) -> None:
        self._node = node
        self._publisher = node.create_publisher(DiagnosticArray, contract.DIAGNOSTICS.name, 10)
        self._period_ns = int(period_s * 1e9)
        self._last_ns: int | None = None

    def due(self, stamp_ns: int) -> bool:
        """Whether a period has passed since the last report (by the stamp given, ns)."""
        return self._last_ns is None or stamp_ns - self._last_ns >= self._period_ns

    def maybe_publish(self, stamp_ns: int, values: dict[str, Any], level: int = 0,
                      message: str = 'ok', force: bool = False) -> None:
        """Publish if a period has passed since the last report (by the stamp given, ns), or
        if `force`."""
        if not force and not self.due(stamp_ns):
            return
        self._last_ns = stamp_ns
        array = DiagnosticArray()
        array.header.stamp.sec, array.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        status = DiagnosticStatus(level=bytes([level]), name=self._node.get_fully_qualified_name(),
                                  message=message, hardware_id='airship-sil')
        status.values = [KeyValue(key=key, value=str(value)) for key, value in values.items()]
        array.status = [status]
        self._publisher.publish(array)


def flush_publishers(nodes: Sequence[Node], timeout_s: float = 10.0) -> None:
    """Wait (at most `timeout_s` in all) until every reliable message these nodes published has
    been acknowledged, by the recorder above all, so that leaving loses nothing."""
    deadline = time.monotonic() + timeout_s
    for node in nodes:
        for publisher in node.publishers:
            remaining = max(0.0, deadline - time.monotonic())
            publisher.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))


def run(build: Callable[[], Sequence[GraphNode]], args: Sequence[str] | None = None) -> int:
    """Initialise rclpy, build the nodes and spin them on one rclpy EventsExecutor (the fastest
    here) until SIGINT, SIGTERM or a node's `finished` future (exit code 0).
    Configuration errors are one line on stderr and exit code 2."""
    rclpy.init(args=list(args) if args is not None else None,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = Future()

    def request_stop(reason: str) -> None:
        if not stop.done():
            stop.set_result(reason)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda number, _frame: request_stop(signal.Signals(number).name))
    nodes: list[GraphNode] = []
    try:
        nodes = list(build())
        executor = EventsExecutor()
        for node in nodes:
            node.finished.add_done_callback(lambda _: request_stop('finished'))
            executor.add_node(node)
            node.create_timer(0.1, lambda: None)        # lets Python run the signal handler
        while not stop.done():        # with a timeout: the EventsExecutor of the wheels stalls
            executor.spin_until_future_complete(stop, timeout_sec=1.0)   # timers without one
        for node in nodes:
            node.before_exit(executor)
    except ConfigError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    finally:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)
        flush_publishers(nodes)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
