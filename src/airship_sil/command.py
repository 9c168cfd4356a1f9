"""The `airship-sil` command's process (and `scripts/run_graph.py`'s): the command line is
imported in here, so that a Ctrl-C while it loads (about a second) is one line and exit code
130 like a Ctrl-C at any later moment, not a traceback; output to a reader that has left
(`| head`) ends it quietly, exit code 141, as it ends a Unix tool."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import NoReturn

from airship_runtime.step import BROKEN_PIPE_EXIT, exit_process

INTERRUPTED_EXIT = 130


def console(argv: Sequence[str] | None = None) -> NoReturn:
    """Run the command line on `argv` (default: the process's arguments); then the process
    ends at once."""
    try:
        from airship_sil.cli import main

        code = main(argv)
    except KeyboardInterrupt:
        print('airship-sil: interrupted', file=sys.stderr)
        code = INTERRUPTED_EXIT
    except BrokenPipeError:             # the help or a bad flag's line, to a reader that left
        code = BROKEN_PIPE_EXIT
    exit_process(code)
