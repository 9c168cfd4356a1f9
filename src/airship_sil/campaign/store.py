"""The campaign's results: a Parquet dataset of one file per finished run, keyed by the run's hash.

A row holds the case (index, controller, key, axis values), the resolved scenario and
parameters (JSON), how it went (status, error, wall time, worker) and every metric of
metrics.json, flattened to dotted names (`whole_run.horizontal_error_m.max`, windows by name).
Each row is written to a file of its own and renamed into place, so a killed campaign loses
only the runs in flight, never a finished one, and never leaves half a file in the dataset. A
resumed campaign flies again only what is missing and what was lost with its worker.
"""

from __future__ import annotations

import fcntl
import math
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from airship_controller.trajectory import make_trajectory
from airship_model.config import ConfigError
from airship_sil.campaign.spec import Campaign, case_scenario
from airship_sil.metrics import run_metrics
from airship_sil.runlog import RunLog

#: Prefixes of the columns of axis values and of metrics.
AXIS_PREFIX, METRIC_PREFIX = 'scenario.', 'metrics.'
#: The columns every row has, before the axes and the metrics.
CASE_FIELDS = [
    ('key', pa.string()), ('case', pa.int64()), ('controller', pa.string()),
    ('status', pa.string()), ('error', pa.string()), ('success', pa.bool_()),
    ('wall_time_s', pa.float64()), ('worker', pa.string()),
    ('scenario', pa.string()), ('observer_parameters', pa.string()),
    ('controller_parameters', pa.string()),
]
#: What a run's status can be: flown to the end; the plant or the observer diverged; raised
#: an error; its worker died.
STATUSES = ('ok', 'diverged', 'error', 'lost')


def flatten(document: Any, prefix: str = '') -> dict[str, Any]:
    """A metrics document as {dotted name: scalar}; a list of windows by their names, other
    lists by index."""
    if isinstance(document, dict):
        items = document.items()
    elif isinstance(document, list) and all(isinstance(v, dict) and 'name' in v for v in document):
        items = ((item['name'], {k: v for k, v in item.items() if k != 'name'})
                 for item in document)
    elif isinstance(document, list):
        items = enumerate(document)
    else:
        return {prefix: document}
    flat: dict[str, Any] = {}
    for key, value in items:
        flat.update(flatten(value, f'{prefix}.{key}' if prefix else str(key)))
    return flat


def _arrow_type(value: Any) -> pa.DataType:
    if isinstance(value, bool):
        return pa.bool_()
    if isinstance(value, (int, np.integer)):
        return pa.int64()
    if isinstance(value, (float, np.floating)):
        return pa.float64()
    return pa.string()


def metric_types(campaign: Campaign) -> dict[str, pa.DataType]:
    """The metric columns of the campaign's runs and their types, from the metrics of a run of
    the base case's length flown by nobody (zeros): the same names and windows any case gets."""
    case = campaign.cases[0]
    scenario = case_scenario(case)
    trajectory = make_trajectory(scenario.trajectory)
    log = RunLog.allocate(case.controller, scenario.steps, trajectory.observation_points)
    log.signals['t'][:, 0] = np.arange(scenario.steps) * scenario.step_s
    flat = flatten(run_metrics(log, scenario, scenario.load_vehicle()))
    return {name: _arrow_type(value) for name, value in flat.items()
            if not isinstance(value, str) or name == 'tracked_from'}


def schema(campaign: Campaign) -> pa.Schema:
    """The one schema of every row of `campaign`."""
    first = campaign.cases[0].values
    axes = [(f'{AXIS_PREFIX}{path}', _arrow_type(first[path])) for path in campaign.axes]
    metrics = [(f'{METRIC_PREFIX}{name}', kind) for name, kind in metric_types(campaign).items()]
    return pa.schema(CASE_FIELDS + axes + metrics)


def _cell(value: Any) -> Any:
    """NaN and infinities as nulls (not computed, as in metrics.json)."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


class ResultStore:
    """The rows of one campaign in `directory` (a Parquet dataset), written by one campaign at
    a time (an exclusive `flock` on `directory`/.lock, held until `close` or the process ends;
    ConfigError if another campaign holds it)."""

    def __init__(self, directory: Path, schema: pa.Schema) -> None:
        self.directory, self.schema = directory, schema
        directory.mkdir(parents=True, exist_ok=True)
        self._lock = (directory / '.lock').open('a')
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise ConfigError(f'{directory}: another campaign is writing into it') from None
        for leftover in directory.glob('.*.parquet.tmp'):      # a write a kill cut short
            leftover.unlink()

    def close(self) -> None:
        """Let another campaign write here."""
        self._lock.close()

    def keys(self) -> set[str]:
        """Keys of the runs stored."""
        return {path.stem for path in self.directory.glob('*.parquet')}

    def finished(self) -> set[str]:
        """Keys of the runs stored that need not be flown again: all but those whose worker
        died (`lost`: a machine's failure, not the run's)."""
        table = self.table(columns=['key', 'status'])
        keys, statuses = table.column('key').to_pylist(), table.column('status').to_pylist()
        return {key for key, status in zip(keys, statuses) if status != 'lost'}

    def write(self, row: dict[str, Any]) -> Path:
        """Store one run's row (its columns outside the schema are dropped), atomically."""
        table = pa.Table.from_pylist([{name: _cell(row.get(name)) for name in self.schema.names}],
                                     schema=self.schema)
        path = self.directory / f'{row["key"]}.parquet'
        partial = self.directory / f'.{path.name}.tmp'
        pq.write_table(table, partial)
        partial.replace(path)
        return path

    def table(self, keys: set[str] | None = None, columns: list[str] | None = None) -> pa.Table:
        """The stored rows (of `keys` only, if given; all columns, or `columns`), ordered by
        case and controller."""
        paths = sorted(self.directory.glob('*.parquet'))
        if keys is not None:
            paths = [path for path in paths if path.stem in keys]
        if not paths:
            return self.schema.empty_table().select(columns or self.schema.names)
        table = ds.dataset([str(path) for path in paths], schema=self.schema,
                           format='parquet').to_table(columns=columns)
        if 'case' not in table.column_names:
            return table
        return table.sort_by([('case', 'ascending'), ('controller', 'ascending')])


__all__ = ['AXIS_PREFIX', 'METRIC_PREFIX', 'STATUSES', 'ResultStore', 'flatten', 'schema']
