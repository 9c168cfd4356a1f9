"""`airship-sil campaign`: runs on a local Dask cluster into Parquet rows and a report; a killed
campaign resumed; a run that raises kept as a row; a row equal to `run --in-process`."""

from __future__ import annotations

import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from airship_sil.campaign.spec import load_campaign
from airship_sil.campaign.store import METRIC_PREFIX, ResultStore, flatten, schema
from airship_sil.cli import main

#: 4 cases of 4 s each, flown by both controllers; the two at 15 m/s cannot be trimmed, so
#: their runs raise in the worker.
CAMPAIGN = '''\
name: small
description: four short cases
scenario: sustained-wind
set:
  duration_s: 4.0
  disturbances.wind.start_s: 0.0
  disturbances.wind.end_s: 4.0
  disturbances.wind.ramp_s: 2.0
grid:
  initial_state.speed_m_s: [5.0, 15.0]
  disturbances.wind.speed_m_s: [1.0, 3.0]
success:
  - {metric: whole_run.horizontal_error_m.max, at_most: 3.0}
envelope: {along: disturbances.wind.speed_m_s, per: initial_state.speed_m_s}
'''
#: Columns that differ from one flight of a run to the next: how long it took, and where.
TIMING = {'wall_time_s', 'worker', f'{METRIC_PREFIX}wall_time_s',
          f'{METRIC_PREFIX}real_time_factor'}


def campaign_cli(*args: str, timeout_s: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, '-m', 'airship_sil.cli', 'campaign', *args],
                          capture_output=True, text=True, timeout=timeout_s, check=False)


@pytest.fixture(scope='module')
def campaign_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('campaign') / 'small.yaml'
    path.write_text(CAMPAIGN)
    return path


@pytest.fixture(scope='module')
def flown(campaign_file: Path) -> Path:
    """The campaign flown without a break on a local cluster of 2 workers."""
    out = campaign_file.parent / 'flown'
    result = campaign_cli(str(campaign_file), '--out', str(out), '--workers', '2')
    assert result.returncode == 0, result.stderr
    return out


def rows(out: Path) -> list[dict]:
    return pq.read_table(out / 'rows').sort_by([('case', 'ascending'),
                                                 ('controller', 'ascending')]).to_pylist()


def test_a_campaign_writes_a_row_per_run_and_the_report(flown: Path) -> None:
    table = rows(flown)
    assert [(row['case'], row['controller']) for row in table] == [
        (case, kind) for case in range(4) for kind in ('smc', 'usmc')]
    assert len({row['key'] for row in table}) == 8
    for row in table:
        assert row['scenario.disturbances.wind.speed_m_s'] in (1.0, 3.0)
        scenario = json.loads(row['scenario'])
        assert scenario['initial_state']['speed_m_s'] == row['scenario.initial_state.speed_m_s']
        wind = row['scenario.disturbances.wind.speed_m_s']
        assert scenario['disturbances'][0]['speed_m_s'] == wind
        assert json.loads(row['controller_parameters'])['kind'] == row['controller']
        assert row['wall_time_s'] > 0
        error = row[f'{METRIC_PREFIX}whole_run.horizontal_error_m.max']
        if row['scenario.initial_state.speed_m_s'] == 15.0:       # a run that raised: a row
            assert row['status'] == 'error' and 'no level-flight trim' in row['error']
            assert error is None and row['success'] is False
        else:
            assert row['status'] == 'ok' and row['error'] == ''
            assert row[f'{METRIC_PREFIX}steps'] == 2000
            assert row['success'] == (error <= 3.0)
    summary = json.loads((flown / 'campaign.json').read_text())
    for kind in ('smc', 'usmc'):
        counts = summary['controllers'][kind]
        assert (counts['runs'], counts['ok'], counts['error']) == (4, 2, 2)
        assert counts['held'] == sum(row['success'] for row in table if row['controller'] == kind)
        edges = summary['envelope']['edges'][kind]
        assert edges['15'] is None                         # nothing holds at 15 m/s
    report = (flown / 'report.html').read_text()
    images = [part.split('"')[0] for part in report.split('<img src="')[1:]]
    assert 'success-initial_state_speed_m_s-disturbances_wind_speed_m_s.png' in images
    assert all((flown / image).stat().st_size > 1000 for image in images)
    assert 'airship-sil run --scenario' in report
    assert json.loads((flown / 'run.json').read_text())['status'] == 'complete'


def test_a_row_equals_run_in_process_of_its_case(flown: Path, tmp_path: Path) -> None:
    """The command the report gives for a worst run, with --in-process, writes the row's metrics."""
    summary = json.loads((flown / 'campaign.json').read_text())
    worst = next(run for run in summary['worst']['usmc'] if run['status'] == 'ok')
    command = shlex.split(worst['command'])
    assert command[:2] == ['airship-sil', 'run']
    out = tmp_path / 'run'
    assert main([*command[1:], '--in-process', '--quiet', '--out', str(out)]) == 0
    metrics = flatten(json.loads((out / 'metrics.json').read_text())['controllers']['usmc'])
    row = next(row for row in rows(flown) if row['key'] == worst['key'])
    compared = 0
    for name, value in metrics.items():
        column = f'{METRIC_PREFIX}{name}'
        if column in TIMING or column not in row:
            continue
        stored = row[column]
        if isinstance(value, float) and stored is not None:
            assert math.isclose(stored, value, rel_tol=1e-9, abs_tol=1e-12), name
        else:
            assert stored == value, name
        compared += 1
    assert compared > 80


def test_a_killed_campaign_resumed_flies_only_the_missing_runs(
        campaign_file: Path, flown: Path) -> None:
    from distributed import LocalCluster

    out = campaign_file.parent / 'killed'
    # A SIGKILL leaves the local cluster's scratch space behind: it goes to this test's directory.
    scratch = campaign_file.parent / 'killed-tmp'
    scratch.mkdir()
    process = subprocess.Popen(
        [sys.executable, '-m', 'airship_sil.cli', 'campaign', str(campaign_file), '--out',
         str(out), '--workers', '1', '--quiet'],
        start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        env=os.environ | {'TMPDIR': str(scratch)})
    try:
        deadline = time.monotonic() + 120
        while len(list((out / 'rows').glob('*.parquet'))) < 3 and process.poll() is None:
            assert time.monotonic() < deadline, 'no run was stored'
            time.sleep(0.02)
    finally:
        os.killpg(process.pid, signal.SIGKILL)              # the runner and its Dask workers
        process.wait(timeout=30)
    before = {path.name: path.stat().st_mtime_ns for path in (out / 'rows').glob('*.parquet')}
    assert 3 <= len(before) < 8, 'the campaign was not killed mid-way'
    # Resumed on an existing Dask scheduler (a cluster of this test's own).
    with LocalCluster(n_workers=1, threads_per_worker=1, host='127.0.0.1',
                      dashboard_address=None) as cluster:
        result = campaign_cli(str(campaign_file), '--out', str(out), '--resume',
                              '--scheduler', cluster.scheduler_address)
    assert result.returncode == 0, result.stderr
    assert f'8 runs ({len(before)} stored)' in result.stderr
    engine = json.loads((out / 'campaign.json').read_text())['engine']
    assert engine['runs_flown'] == 8 - len(before)
    record = json.loads((out / 'run.json').read_text())
    assert record['status'] == 'complete' and record['earlier'][0]['status'] == 'running'
    for name, mtime in before.items():                      # what was stored stays as it was
        assert (out / 'rows' / name).stat().st_mtime_ns == mtime
    resumed, uninterrupted = rows(out), rows(flown)
    assert len(resumed) == 8
    for mine, theirs in zip(resumed, uninterrupted):
        assert {k: v for k, v in mine.items() if k not in TIMING} == \
            {k: v for k, v in theirs.items() if k not in TIMING}


def test_a_directory_another_campaign_writes_into_is_refused(
        campaign_file: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / 'busy'
    plan = load_campaign(campaign_file)
    store = ResultStore(out / 'rows', schema(plan))            # as a running campaign holds it
    try:
        code = main(['campaign', str(campaign_file), '--out', str(out), '--resume', '--quiet'])
    finally:
        store.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and 'another campaign is writing into it' in err[0]


def test_an_unreachable_scheduler_is_one_line(campaign_file: Path, tmp_path: Path) -> None:
    result = campaign_cli(str(campaign_file), '--out', str(tmp_path / 'c'), '--scheduler',
                          'tcp://127.0.0.1:9', timeout_s=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert 'no Dask scheduler answers there' in lines[-1] and 'Traceback' not in result.stderr
    assert not (tmp_path / 'c').exists()


def test_more_local_workers_than_memory_holds_are_refused(campaign_file: Path, tmp_path: Path,
                                                          capsys) -> None:
    out = tmp_path / 'c'
    code = main(['campaign', str(campaign_file), '--out', str(out), '--workers', '1000'])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and 'give fewer workers' in err[0]
    assert not out.exists()


def test_a_run_whose_worker_dies_is_lost_and_flown_again_on_resume(tmp_path: Path) -> None:
    """The worker flying one run exits: that run is stored as `lost` (and any other on that
    worker then), the campaign goes on, and --resume flies what was lost."""
    import dask
    from distributed import Client, LocalCluster, WorkerPlugin

    path = tmp_path / 'three.yaml'
    path.write_text(CAMPAIGN.replace('[5.0, 15.0]', '[5.0]')
                    .replace('[1.0, 3.0]', '[1.0, 2.0, 3.0]')
                    .replace('name: small', 'name: three') + 'controllers: [usmc]\n')
    doomed = f'airship-run-{load_campaign(path).cases[0].key}'

    class DieOnRun(WorkerPlugin):                  # local: pickled by value to the workers
        def transition(self, key: str, start: str, finish: str, **kwargs: object) -> None:
            if key == doomed and finish == 'executing':
                os._exit(3)

    out = tmp_path / 'out'
    with dask.config.set({'distributed.scheduler.allowed-failures': 0}), \
            LocalCluster(n_workers=1, threads_per_worker=1, host='127.0.0.1',
                         dashboard_address=None) as cluster, Client(cluster) as client:
        client.register_plugin(DieOnRun())
        result = campaign_cli(str(path), '--out', str(out), '--scheduler',
                              cluster.scheduler_address)
    assert result.returncode == 0, result.stderr
    first = {row['key']: row for row in rows(out)}
    assert len(first) == 3
    lost = first[doomed.removeprefix('airship-run-')]
    assert lost['status'] == 'lost' and 'KilledWorker' in lost['error']
    assert lost['success'] is False
    result = campaign_cli(str(path), '--out', str(out), '--resume', '--workers', '1')
    assert result.returncode == 0, result.stderr
    lost_before = sum(row['status'] == 'lost' for row in first.values())
    assert f'3 runs ({3 - lost_before} stored)' in result.stderr
    assert [row['status'] for row in rows(out)] == ['ok', 'ok', 'ok']
