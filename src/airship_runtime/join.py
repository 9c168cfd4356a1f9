"""The join rule of a node: which inputs of which stamps make a step. The lockstep protocol
lives here and nowhere else; the rclpy runtime and the in-process scheduler both feed it.

Lockstep: a step at stamp s needs every `same` input stamped s and every `previous` input
stamped like the previous step; nothing is dropped, and the order of delivery across topics
does not matter. Newest wins (real time, telemetry): a complete stamp overtakes older incomplete
ones (dropped, counted as stale), inputs stamped at or before the last step are dropped, and
`previous` inputs are the newest held, never waited for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from airship_runtime.topology import NodeSpec

Arrays = dict[str, Any]
#: A lockstep node that has waited this long (s of wall time) for the rest of a step reports
#: what it waits for and from whom (`waiting_for`, `waiting_s`) on /diagnostics, every
#: STALL_REPORT_S / 2, so that the runner can name the node that stalls the graph.
STALL_REPORT_S = 1.0


@dataclass
class Joiner:
    """Joins the inputs of one node into steps (stamps in integer ns)."""

    spec: NodeSpec
    newest_wins: bool = False
    #: Source nodes: the stamp of the step after the one given (None: the first), ns.
    next_stamp: Callable[[int | None], int] = lambda last: 0
    last_stamp: int | None = None
    #: Inputs dropped: stamped at or before the last step (`late`), or an incomplete stamp
    #: that a newer complete one overtook (`overtaken`, newest wins only).
    late: int = 0
    overtaken: int = 0
    _same: tuple[str, ...] = field(init=False)
    _previous: tuple[str, ...] = field(init=False)
    _pending: dict[int, dict[str, Arrays]] = field(init=False, default_factory=dict)
    _held: dict[str, dict[int, Arrays]] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        self._same = tuple(i.topic.name for i in self.spec.inputs if i.join == 'same')
        self._previous = tuple(i.topic.name for i in self.spec.inputs if i.join == 'previous')
        self._held = {name: {} for name in self._previous}

    def offer(self, topic: str, stamp: int, arrays: Arrays) -> list[tuple[int, dict[str, Arrays]]]:
        """Take one decoded input; the steps (stamp, inputs by topic) it completes, in order."""
        if topic in self._held:
            held = self._held[topic]
            if self.newest_wins:
                held.clear()
            held[stamp] = arrays
        else:
            if self.last_stamp is not None and stamp <= self.last_stamp:
                self.late += 1                           # a step at or after it was made
                return []
            self._pending.setdefault(stamp, {})[topic] = arrays
        return self._ready() if not (self.newest_wins and self.spec.is_source) else []

    def answered(self) -> bool:
        """Whether every `previous` input of the last step is in (real time: a met deadline)."""
        return all(self.last_stamp in self._held[name] for name in self._previous)

    def waiting_for(self) -> tuple[str, ...]:
        """Lockstep: the inputs (topics) that the next step lacks once part of it is in (a source:
        its `previous` inputs); () when nothing of a next step has arrived, or newest wins."""
        if self.newest_wins or (self.last_stamp is None and self.spec.is_source):
            return ()
        missing_previous = tuple(name for name in self._previous if self.last_stamp is not None
                                 and self.last_stamp not in self._held[name])
        if self.spec.is_source:
            return missing_previous
        if not self._pending:
            return ()
        got = self._pending[min(self._pending)]
        return tuple(name for name in self._same if name not in got) + missing_previous

    def source_step(self) -> tuple[int, dict[str, Arrays]]:
        """A source's next step now, on the newest `previous` inputs (real time)."""
        stamp = self.next_stamp(self.last_stamp)
        inputs = {name: held[max(held)] for name, held in self._held.items() if held}
        self.last_stamp = stamp
        return stamp, inputs

    def _previous_inputs(self) -> dict[str, Arrays] | None:
        """The `previous` inputs of the next step, or None while one is missing."""
        if self.last_stamp is None:
            return {}
        if self.newest_wins:
            return {name: held[max(held)] for name, held in self._held.items() if held}
        inputs = {}
        for name in self._previous:
            held = self._held[name]
            if self.last_stamp not in held:
                return None
            inputs[name] = held[self.last_stamp]
        return inputs

    def _ready(self) -> list[tuple[int, dict[str, Arrays]]]:
        steps: list[tuple[int, dict[str, Arrays]]] = []
        while True:
            if self.spec.is_source:
                stamp, inputs = self.next_stamp(self.last_stamp), {}
                if self.last_stamp is None:
                    return steps                         # the first step is the runtime's call
            else:
                complete = [s for s, got in self._pending.items() if len(got) == len(self._same)]
                if not complete:
                    return steps
                stamp = min(complete) if not self.newest_wins else max(complete)
                inputs = {}
            previous = self._previous_inputs()
            if previous is None:
                return steps
            if not self.spec.is_source:
                inputs = self._pending.pop(stamp)
                for older in [s for s in self._pending if s < stamp]:
                    del self._pending[older]
                    self.overtaken += 1
            last = self.last_stamp
            if not self.newest_wins and last is not None:
                for held in self._held.values():
                    for old in [s for s in held if s <= last]:
                        del held[old]
            inputs.update(previous)
            self.last_stamp = stamp
            steps.append((stamp, inputs))

    def begin(self) -> tuple[int, dict[str, Arrays]]:
        """A source's first step (no inputs)."""
        stamp = self.next_stamp(None)
        self.last_stamp = stamp
        return stamp, {}
