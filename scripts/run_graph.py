#!/usr/bin/env python3
"""Start the airship SIL node graph: `python scripts/run_graph.py [options of airship-sil run]`.

A thin entry script around `airship-sil run` (see README.md), for users who start graphs from
a script of their own. Run it with the project's environment: `.venv/bin/python`.
"""

import sys

from airship_sil.command import console

if __name__ == '__main__':
    console(['run', *sys.argv[1:]])
