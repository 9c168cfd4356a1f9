"""Intra-process delivery between the nodes of one process (the composed graph, its recorder
included), as rclcpp's intra-process communication does it: a topic whose every writer is in the
process goes from publisher to subscribers as the same CDR bytes, without the middleware; the
middleware carries it only to readers outside the process (a tool, the runner's listener).

Deliveries are queued and drained first in, first out: a step's outputs are all queued before
the next node's step runs (no recursion, one deterministic order). A reader off the loop's path
(the recorder) is `deferred`: its deliveries, in the same order, wait while the loop's own are
queued, at most DEFERRED_MAX of them, so that in real time the command reaches the simulator
before the recorder writes the step (as the multi-process graph runs its recorder one priority
below the loop). A drain gives the executor back its thread every DRAIN_BUDGET_S of wall time
(timers, signals, Ctrl-C) and asks it, through `wake`, to call `drain` again. No rclpy here: the
runtime supplies `wake`.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Iterable

from airship_runtime.topology import Topology

Reader = Callable[[bytes], None]
#: The longest a drain keeps the executor's thread (s of wall time).
DRAIN_BUDGET_S = 0.005
#: Deliveries between two looks at the wall clock.
DRAIN_CHECK_EVERY = 32
#: Deferred deliveries that may wait (in lockstep the loop's queue is never empty: the
#: recorder then stays this many messages behind, about six steps).
DEFERRED_MAX = 64


class LocalBus:
    """The topics among the nodes named `nodes`, keyed by contract topic name."""

    def __init__(self, nodes: Iterable[str]) -> None:
        self.nodes = frozenset(nodes)
        self._readers: dict[str, tuple[Reader, ...]] = {}
        self._deferred_readers: dict[str, tuple[Reader, ...]] = {}
        self._queue: deque[tuple[tuple[Reader, ...], bytes]] = deque()
        self._deferred: deque[tuple[tuple[Reader, ...], bytes]] = deque()
        self._draining = False
        #: Asks the executor to call `drain` soon (set by the runtime once it has one).
        self.wake: Callable[[], None] | None = None

    def carries(self, writers: Iterable[str]) -> bool:
        """Whether a topic written by the nodes `writers` is all inside this process."""
        writers = tuple(writers)
        return bool(writers) and all(writer in self.nodes for writer in writers)

    def subscribe(self, topic: str, reader: Reader, deferred: bool = False) -> None:
        """Deliver `topic` to `reader`; `deferred`: off the loop's path (see the module)."""
        readers = self._deferred_readers if deferred else self._readers
        readers[topic] = (*readers.get(topic, ()), reader)

    def unsubscribe(self, topic: str, reader: Reader) -> None:
        for readers in (self._readers, self._deferred_readers):
            if topic in readers:
                readers[topic] = tuple(r for r in readers[topic] if r != reader)

    def has_readers(self, topic: str) -> bool:
        return bool(self._readers.get(topic) or self._deferred_readers.get(topic))

    def publish(self, topic: str, data: bytes) -> None:
        """Queue `data` for every reader of `topic` in the process (the caller drains), as the
        middleware delivers it: padded with zeros to a multiple of 4 bytes (Fast DDS's
        serialized payload), so that both ways give a reader the same bytes."""
        readers, deferred = self._readers.get(topic), self._deferred_readers.get(topic)
        if not (readers or deferred):
            return
        padding = -len(data) % 4
        if padding:
            data += bytes(padding)
        if readers:
            self._queue.append((readers, data))
        if deferred:
            self._deferred.append((deferred, data))

    def drain(self) -> None:
        """Deliver what is queued, in order (the deferred once nothing else is, or too many
        wait), for at most DRAIN_BUDGET_S; `wake` for the rest."""
        if self._draining:
            return
        self._draining = True
        deadline = time.monotonic() + DRAIN_BUDGET_S
        delivered = 0
        queue, deferred = self._queue, self._deferred
        try:
            while queue or deferred:
                if queue and len(deferred) < DEFERRED_MAX:
                    readers, data = queue.popleft()
                else:
                    readers, data = deferred.popleft()
                for reader in readers:
                    reader(data)
                delivered += 1
                if delivered % DRAIN_CHECK_EVERY == 0 and time.monotonic() > deadline:
                    break
        finally:
            self._draining = False
        if (queue or deferred) and self.wake is not None:
            self.wake()


def on_bus(bus: LocalBus | None, topology: Topology, topic_name: str) -> bool:
    """Whether a reader in this process gets the topic named `topic_name` from `bus` (every
    writer of it in `topology` is in the process) rather than through the middleware."""
    return bus is not None and bus.carries(topology.writer_names(topic_name))
