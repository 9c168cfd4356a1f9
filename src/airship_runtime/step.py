"""What a node is to the runtime: a step function around a pure core.

`step(stamp, inputs) -> outputs`: stamp in integer ns, inputs and outputs keyed by contract
topic name, each a dict of arrays in the cores' frames (an output may also be CDR bytes, passed
through as recorded). A source returns None when its run is over. No ROS, no executors, no bytes
to build.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Mapping
from typing import Any, NoReturn, Protocol

Arrays = dict[str, Any]


class ConfigError(ValueError):
    """A node's parameters or files are not valid; the message names the field and the value."""


class Step(Protocol):
    """A node's step function and what it reports."""

    def step(self, stamp: int, inputs: dict[str, Arrays]) -> Mapping[str, Arrays | bytes] | None:
        """The outputs of the step at `stamp` (ns), or None when a source has finished."""

    def status(self) -> Mapping[str, object]:
        """Values for /diagnostics (strings or numbers)."""


class PreparingStep(Step, Protocol):
    """A step with work for the next step that needs none of its inputs (the observer's
    prediction). The runtime calls `prepare` once a step is published, while the next inputs are
    on their way; the in-process loop does not. Outputs must not depend on whether it is called."""

    def prepare(self) -> None:
        """Begin the next step's work that needs no input."""


class SourceStep(Step, Protocol):
    """A step that owns the clock: its nominal period (ns, the real-time timer's) and the stamp
    of each step."""

    period_ns: int

    def next_stamp(self, last: int | None) -> int:
        """The stamp of the step after `last` (None: the first), ns."""


class WatchedStep(Step, Protocol):
    """A step with a safe output for when its inputs stop (the controller of a real vehicle)."""

    def safe_outputs(self) -> dict[str, Arrays]:
        """What to publish when no input has come for the watchdog's time."""


def message_kind(step: Step) -> str:
    """The controller kind that a node's messages name (the controller's `kind`: its state
    message carries it); 'usmc' for the other nodes, whose messages name none."""
    return getattr(step, 'kind', 'usmc')


#: The exit code of a node process that stopped itself on a failure, which its last `error: `
#: line names (2 is a configuration it refused).
FAILURE_EXIT_CODE = 3


#: The exit code of a process whose output's reader left (`| head`): a shell's for SIGPIPE.
BROKEN_PIPE_EXIT = 128 + signal.SIGPIPE


def exit_process(code: int) -> NoReturn:
    """End a node's or the command line's process once everything is written, flushed and shut
    down: the interpreter's own teardown of the DDS and numba libraries takes one or two
    seconds and has nothing left to save. Output whose reader has left is dropped, quietly:
    exit BROKEN_PIPE_EXIT unless `code` says a failure already."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BrokenPipeError:
            code = code or BROKEN_PIPE_EXIT
    os._exit(code)
