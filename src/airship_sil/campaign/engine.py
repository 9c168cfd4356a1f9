"""Flying a campaign's runs on Dask distributed.

Each run is one in-process closed loop (`airship_sil.loop.run_closed_loop`: the graph's step
functions and join rules) in a Dask worker, one worker process per core of a local cluster by
default, or the workers of an existing scheduler. Runs stream back as they finish and each
row is stored at once; a run that raises or diverges is a row with its status, never the end
of the campaign, and a run whose worker died is a row with status `lost`.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import socket
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pyarrow as pa

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import ObserverDivergedError, load_observer_config
from airship_model.config import ConfigError
from airship_sil.campaign.spec import Case, Rule, case_scenario
from airship_sil.campaign.store import AXIS_PREFIX, METRIC_PREFIX, ResultStore, flatten
from airship_sil.loop import run_closed_loop
from airship_sil.metrics import run_metrics
from airship_sim.plant import PlantDivergedError

#: How long `--scheduler` may take to answer, s.
CONNECT_TIMEOUT_S = 10


def _one_line(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ''
    return f'{type(exc).__name__}: {text}' if text else type(exc).__name__


def case_row(case: Case) -> dict[str, Any]:
    """The columns of a run's row that say what it is (before it is flown)."""
    return {'key': case.key, 'case': case.index, 'controller': case.controller,
            'scenario': json.dumps(case.scenario), 'observer_parameters': json.dumps(case.observer),
            'controller_parameters': json.dumps(case.controller_parameters),
            **{f'{AXIS_PREFIX}{path}': value for path, value in case.values.items()}}


def fly_case(case: Case) -> dict[str, Any]:
    """Fly one run in this process: its row, with every metric of metrics.json. Never raises:
    a run that fails is a row with status `diverged` or `error` and the error in one line."""
    started = time.perf_counter()
    row = case_row(case) | {'worker': f'{socket.gethostname()}:{os.getpid()}', 'error': ''}
    try:
        scenario = case_scenario(case)
        observer = load_observer_config(None, **case.observer)
        controller = load_controller_config(None, **case.controller_parameters)
        log = run_closed_loop(scenario, controller, observer)
        metrics = run_metrics(log, scenario, scenario.load_vehicle())
        row |= {f'{METRIC_PREFIX}{name}': value for name, value in flatten(metrics).items()}
        row['status'] = 'ok'
    except (PlantDivergedError, ObserverDivergedError) as exc:
        row |= {'status': 'diverged', 'error': _one_line(exc)}
    except Exception as exc:  # noqa: BLE001 (any error of one run is that run's row)
        row |= {'status': 'error', 'error': _one_line(exc)}
    row['wall_time_s'] = time.perf_counter() - started
    return row


def succeeded(row: dict[str, Any], rules: tuple[Rule, ...]) -> bool:
    """A run holds when it was flown to the end and meets every rule."""
    return row.get('status') == 'ok' and all(
        rule.holds(row.get(f'{METRIC_PREFIX}{rule.metric}')) for rule in rules)


def check_rules(rules: tuple[Rule, ...], columns: pa.Schema, source: Path) -> None:
    """ConfigError if a rule names a metric the runs (of `columns`) do not have."""
    names = [name.removeprefix(METRIC_PREFIX) for name in columns.names
             if name.startswith(METRIC_PREFIX)]
    for rule in rules:
        if rule.metric not in names:
            close = [name for name in names if name.split('.')[-1] == rule.metric.split('.')[-1]]
            raise ConfigError(f'{source}: success: {rule.metric!r} is not a metric of these runs '
                              f'(such as: {", ".join((close or names)[:4])})')


@contextmanager
def dask_client(workers: int, scheduler: str | None) -> Iterator[Any]:
    """A Dask client: of the scheduler at `scheduler`, or of a local cluster of `workers`
    single-threaded worker processes on loopback (torn down on exit, with its scratch space
    in the temporary directory)."""
    import distributed

    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout=f'{CONNECT_TIMEOUT_S}s')
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f'--scheduler {scheduler}: no Dask scheduler answers there '
                              f'({_one_line(exc)})') from None
        try:
            yield client
        finally:
            client.close()
        return
    with tempfile.TemporaryDirectory(prefix='airship-sil-dask-') as scratch:
        # The workers start with SIGINT ignored (inherited), so that Ctrl-C, which the terminal
        # sends to every process of the group, reaches only this one, which closes them.
        handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, host='127.0.0.1',
                # The scheduler's HTTP server (health, metrics) on a free loopback port: a second
            # campaign on the machine would warn that 8787 is taken.
            dashboard_address='127.0.0.1:0', silence_logs=logging.ERROR, local_directory=scratch)
        finally:
            signal.signal(signal.SIGINT, handler)
        client = distributed.Client(cluster)
        try:
            yield client
        finally:
            client.close()
            cluster.close()


def fly_campaign(cases: list[Case], rules: tuple[Rule, ...], store: ResultStore, client: Any,
                 on_row: Callable[[dict[str, Any]], None]) -> None:
    """Fly `cases` on `client`'s workers, storing each row (with its success by `rules`) as it
    comes back and handing it to `on_row`."""
    from distributed import as_completed

    futures = {client.submit(fly_case, case, key=f'airship-run-{case.key}', pure=False): case
               for case in cases}
    try:
        for future in as_completed(futures):
            case = futures.pop(future)
            try:
                row = future.result()
            except Exception as exc:  # noqa: BLE001 (the worker died, or the task was lost)
                row = case_row(case) | {'status': 'lost', 'error': _one_line(exc)}
            row['success'] = succeeded(row, rules)
            store.write(row)
            on_row(row)
    finally:
        client.cancel(list(futures))


__all__ = ['check_rules', 'dask_client', 'fly_campaign', 'fly_case', 'succeeded']
