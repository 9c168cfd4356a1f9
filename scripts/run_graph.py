#!/usr/bin/env python3
"""Start the airship SIL node graph: `python scripts/run_graph.py [options of airship-sil run]`.

A thin entry script around `airship-sil run` (see README.md), for users who start graphs from
a script of their own. Run it with the project's environment: `.venv/bin/python`.
"""

import sys

from airship_sil.cli import main

if __name__ == '__main__':
    sys.exit(main(['run', *sys.argv[1:]]))
