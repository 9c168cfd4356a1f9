"""Where the benchmarks write their figures: benchmarks/results/<name>.json."""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).parent / 'results'


def write_results(name: str, figures: dict[str, Any]) -> Path:
    """Write `figures` (with the machine they were measured on) and print them; the path."""
    document = {'machine': {'python': platform.python_version(), 'processor': platform.machine()},
                **figures}
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f'{name}.json'
    path.write_text(json.dumps(document, indent=2) + '\n')
    print(json.dumps(document, indent=2))
    return path
