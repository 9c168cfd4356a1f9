"""The `airship-sil` command's process (and `scripts/run_graph.py`'s): the command line is
imported in here, so that a Ctrl-C while it loads (about a second) is one line and exit code
130 like a Ctrl-C at any later moment, not a traceback; output to a reader that has left
(`| head`) ends it quietly, exit code 141, as it ends a Unix tool."""

from __future__ import annotations

import _thread
import sys
import threading
from collections.abc import Sequence
from typing import Any, NoReturn

from airship_runtime.step import BROKEN_PIPE_EXIT, exit_process

INTERRUPTED_EXIT = 130


#: After a Ctrl-C lost in a callback, when it is raised again (s): the main thread has left the
#: callback by then (raised at once, it would fall in this hook and be lost again).
REINTERRUPT_AFTER_S = 0.01


def reraise_interrupts(unraisable: Any) -> None:
    """`sys.unraisablehook`: a Ctrl-C that fell in a callback that cannot raise (numba's cache
    notifications as the cores load, the logging module's at-fork hook) is raised again in the
    main thread's Python code, instead of printing a traceback and being lost."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt):
        threading.Timer(REINTERRUPT_AFTER_S, _thread.interrupt_main).start()
        return
    sys.__unraisablehook__(unraisable)


def console(argv: Sequence[str] | None = None) -> NoReturn:
    """Run the command line on `argv` (default: the process's arguments); then the process
    ends at once."""
    sys.unraisablehook = reraise_interrupts
    try:
        from airship_sil.cli import main

        code = main(argv)
    except KeyboardInterrupt:
        print('airship-sil: interrupted', file=sys.stderr)
        code = INTERRUPTED_EXIT
    except BrokenPipeError:             # the help or a bad flag's line, to a reader that left
        code = BROKEN_PIPE_EXIT
    exit_process(code)
