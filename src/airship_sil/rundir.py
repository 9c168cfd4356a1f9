"""The run directory: everything needed to know what was run and to run it again."""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import subprocess
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import yaml

from airship_model.config import ConfigError
from airship_model.scenario import Scenario


def project_revision() -> str:
    """`git describe` of the checkout this code runs from, or 'unknown' outside one."""
    here = Path(__file__).resolve().parent
    try:
        describe = ['git', 'describe', '--always', '--dirty', '--abbrev=12']  # git from PATH
        result = subprocess.run(describe,
                                cwd=here, capture_output=True, text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    return result.stdout.strip() or 'unknown'


def default_run_directory(name: str, root: Path = Path('runs')) -> Path:
    """runs/<name>-<UTC time> (the wall clock only names the folder)."""
    stamp = datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    return root / f'{name}-{stamp}'


def plain(value: Any) -> Any:
    """Dataclasses, tuples and numpy scalars as plain YAML/JSON data."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple)):
        return [plain(item) for item in value]
    if isinstance(value, dict):
        return {key: plain(item) for key, item in value.items()}
    return value.item() if hasattr(value, 'item') else value


def claim_run_directory(directory: Path) -> None:
    """Make `directory` this run's by creating its run.json exclusively: ConfigError if another
    run has it, even one started at the same moment (a check for an empty directory is not
    enough then: both would pass it and write over each other)."""
    directory.mkdir(parents=True, exist_ok=True)
    try:
        (directory / 'run.json').open('x').close()
    except FileExistsError:
        raise ConfigError(f'{directory}: another run writes into it; '
                          'give a new directory') from None


def write_run_record(directory: Path, scenario: Scenario, parameters: dict[str, Any],
                     argv: list[str]) -> None:
    """Claim the run directory, then write the resolved scenario, the nodes' resolved ROS
    parameters and run.json."""
    claim_run_directory(directory)
    (directory / 'scenario.yaml').write_text(yaml.safe_dump(plain(scenario), sort_keys=False))
    nodes = {node: {'ros__parameters': plain(config)} for node, config in parameters.items()}
    (directory / 'parameters.yaml').write_text(yaml.safe_dump(nodes, sort_keys=False))
    write_run_json(directory, argv, scenario=scenario.name, seed=scenario.seed)


def write_run_json(directory: Path, argv: list[str], **fields: Any) -> None:
    """run.json: status `running`, `fields`, the revision, command and platform, start time."""
    record = {
        'status': 'running',
        **fields,
        'revision': project_revision(),
        'command': argv,
        'python': platform.python_version(),
        'platform': platform.platform(),
        'started_utc': datetime.now(timezone.utc).isoformat(timespec='seconds'),
    }
    (directory / 'run.json').write_text(json.dumps(record, indent=2) + '\n')


def strict_json(document: Any, path: str = '', not_computed: list[str] | None = None) -> Any:
    """`document` with every NaN or infinite float replaced by None, their paths (such as
    `controllers.smc.windows.0.lumped_uncertainty_rmse.3`) appended to `not_computed`."""
    if isinstance(document, dict):
        return {key: strict_json(value, f'{path}.{key}' if path else str(key), not_computed)
                for key, value in document.items()}
    if isinstance(document, (list, tuple)):
        return [strict_json(value, f'{path}.{index}', not_computed)
                for index, value in enumerate(document)]
    if isinstance(document, float) and not math.isfinite(document):
        if not_computed is not None:
            not_computed.append(path)
        return None
    return document


def mark_run(directory: Path, status: str) -> None:
    """Set `status` in run.json: running, complete, interrupted or `failed: <reason>`."""
    path = directory / 'run.json'
    record = json.loads(path.read_text())
    record.update(status=status, ended_utc=datetime.now(timezone.utc).isoformat(timespec='seconds'))
    path.write_text(json.dumps(record, indent=2) + '\n')


def write_metrics(directory: Path, metrics: dict[str, Any]) -> Path:
    """Write metrics.json, strict JSON: a figure that could not be computed is null and listed
    under `not_computed`; its path."""
    not_computed: list[str] = []
    document = strict_json(metrics, not_computed=not_computed)
    document['not_computed'] = not_computed
    path = directory / 'metrics.json'
    path.write_text(json.dumps(document, indent=2, allow_nan=False) + '\n')
    return path


__all__ = ['claim_run_directory', 'default_run_directory', 'mark_run', 'plain', 'project_revision',
           'strict_json', 'write_metrics', 'write_run_json', 'write_run_record']
