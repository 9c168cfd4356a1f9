"""`airship-sil run` (graph) and `airship-sil run --in-process` write a complete run directory."""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml
from rich.progress import Progress
from rosbags.rosbag2 import Reader

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_sil.cli import GraphFlight, build_parser
from airship_sil.graph import RT_PRIORITY
from airship_sil.loop import run_scenario
from airship_sil.metrics import metrics_document
from airship_sil.rundir import strict_json
from airship_sil.runlog import SIGNALS


def airship_sil(*args: str, timeout_s: float) -> subprocess.CompletedProcess[str]:
    """The command line in a process of its own, as a user runs it."""
    return subprocess.run([sys.executable, '-m', 'airship_sil.cli', *args], capture_output=True,
                          text=True, timeout=timeout_s, check=False)


def test_run_in_process_writes_metrics_parameters_and_logs(tmp_path: Path) -> None:
    out = tmp_path / 'run'
    result = airship_sil('run', '--in-process', '--duration', '32', '--seed', '3',
                         '--out', str(out), '--quiet', timeout_s=600)
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['scenario'] == 'paper' and metrics['seed'] == 3
    assert set(metrics['controllers']) == {'smc', 'usmc'}
    for run in metrics['controllers'].values():
        assert run['steps'] == 16_000
        assert run['real_time_factor'] > 0 and run['wall_time_s'] > 0
        names = [w['name'] for w in run['windows']]
        assert names == ['initial', 'aerodynamic_change']          # the others start after 32 s
        assert run['windows'][1]['end_s'] == 32.0
        for window in [run['whole_run'], *run['windows']]:
            assert set(window['horizontal_error_m']) == {'rms', 'max'}
            assert len(window['lumped_uncertainty_rmse']) == 6
            assert len(window['lumped_uncertainty_peak']) == 6
    scenario = yaml.safe_load((out / 'scenario.yaml').read_text())
    assert scenario['seed'] == 3 and scenario['duration_s'] == 32.0
    parameters = yaml.safe_load((out / 'parameters.yaml').read_text())
    assert parameters['controller_usmc']['ros__parameters']['kind'] == 'usmc'
    assert parameters['observer']['ros__parameters']['alpha'] == 1.0
    record = json.loads((out / 'run.json').read_text())
    assert record['seed'] == 3 and record['revision'] != ''
    for kind in ('smc', 'usmc'):                  # every signal of every step, as flown
        with np.load(out / f'{kind}.npz') as signals:
            assert set(signals.files) == set(SIGNALS)
            assert all(len(signals[name]) == 16_000 for name in SIGNALS)
            assert np.isfinite(signals['true_eta']).all()
    assert 'cg_shift' not in result.stdout and 'aerodynamic_change' in result.stdout


def test_run_flies_the_node_graph_and_reads_metrics_from_its_bag(tmp_path: Path, domain_ids,
                                                                 expected_scheduling: str) -> None:
    out = tmp_path / 'graph'
    result = airship_sil('run', '--multi-process', '--controller', 'smc', '--duration', '1',
                         '--out', str(out), '--quiet', '--domain-id', str(domain_ids()),
                         '--timeout', '300', timeout_s=400)
    assert result.returncode == 0, result.stderr
    run = read_strict_json(out / 'metrics.json')['controllers']['smc']
    assert run['steps'] == 500
    assert run['missing_steps'] == dict.fromkeys(run['missing_steps'], 0) and run['missing_steps']
    with Reader(out / 'smc' / 'bag') as reader:
        assert reader.message_count >= 500 * 11
    nodes = yaml.safe_load((out / 'smc' / 'ros_parameters.yaml').read_text())
    assert nodes['/airship/controller']['ros__parameters']['kind'] == 'smc'
    assert {path.stem for path in (out / 'smc' / 'logs').glob('*.log')} == {
        'recorder', 'observer', 'controller', 'trajectory_generator', 'simulator'}
    assert run['scheduling'] == dict.fromkeys(
        ('controller', 'observer', 'recorder', 'simulator', 'trajectory_generator'),
        expected_scheduling)
    assert ('without real-time priority' in result.stderr) == (expected_scheduling == 'SCHED_OTHER')

    report = (out / 'report.html').read_text()
    for name in ('track', 'actuators', 'lumped_uncertainty', 'sliding_surfaces', 'errors'):
        png = (out / 'figures' / f'{name}.png').read_bytes()
        assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 10_000, name
        assert f'alt="{name}" src="data:image/png;base64,' in report

    scenario = load_scenario('paper', duration_s=1.0)
    in_process = strict_json(metrics_document(scenario, {'smc': run_scenario(scenario, 'smc')},
                                              scenario.load_vehicle()))['controllers']['smc']
    timing = {'wall_time_s', 'real_time_factor', 'missing_steps'}
    assert set(in_process) - timing <= set(run)
    for key in set(in_process) - timing:
        assert _close(run[key], in_process[key]), key


def _flight_interval(log: Path) -> tuple[float, float]:
    """When the simulator's clock started and when it finished (s since the epoch), from the
    stamps of its log."""
    stamps = {}
    for line in log.read_text().splitlines():
        for event in ('clock starts', 'done:'):
            if event in line:
                stamps[event] = float(re.search(r'\[(\d+\.\d+)\]', line).group(1))
    return stamps['clock starts'], stamps['done:']


def test_both_controllers_fly_at_once_each_graph_on_a_domain_of_its_own(tmp_path: Path) -> None:
    out = tmp_path / 'both'
    # Long enough to outlast the 1-3 s by which one graph's start barrier may trail the other's.
    result = airship_sil('run', '--duration', '8', '--out', str(out), '--timeout', '300',
                         timeout_s=400)
    assert result.returncode == 0, result.stderr
    domains = re.findall(r'(SMC|USMC) on ROS domain (\d+)', result.stderr)
    assert {kind for kind, _ in domains} == {'SMC', 'USMC'}, result.stderr
    assert len({domain for _, domain in domains}) == 2
    # composed (the default): the loop and its recorder in one process, on the default scheduler
    assert {path.stem for path in (out / 'smc' / 'logs').glob('*.log')} == {'loop'}
    assert 'without real-time priority' not in result.stderr
    smc, usmc = (_flight_interval(out / kind / 'logs' / 'loop.log') for kind in ('smc', 'usmc'))
    assert smc[0] < usmc[1] and usmc[0] < smc[1]                 # the two flights overlap
    scenario = load_scenario('paper', duration_s=8.0)
    metrics = read_strict_json(out / 'metrics.json')['controllers']
    for kind in ('smc', 'usmc'):                   # as each flies alone: the in-process loop's
        in_process = strict_json(metrics_document(
            scenario, {kind: run_scenario(scenario, kind)}, scenario.load_vehicle())
        )['controllers'][kind]
        assert metrics[kind]['steps'] == 4000
        for key in ('whole_run', 'chattering', 'windows'):
            assert _close(metrics[kind][key], in_process[key]), (kind, key)


def test_a_real_time_run_reports_its_deadlines_and_latency_with_the_clock_above_the_loop(
        tmp_path: Path, domain_ids, expected_scheduling: str) -> None:
    out = tmp_path / 'realtime'
    result = airship_sil('run', '--multi-process', '--realtime', '--controller', 'usmc',
                         '--duration', '2', '--out', str(out), '--quiet',
                         '--domain-id', str(domain_ids()), '--timeout', '300', timeout_s=400)
    assert result.returncode == 0, result.stderr
    run = read_strict_json(out / 'metrics.json')['controllers']['usmc']
    realtime, steps = run['realtime'], run['steps']
    # a period of the wall clock is a deadline: the ticks the timer let pass (a slow machine)
    # are deadlines without a step, each of them missed
    assert steps <= realtime['deadlines']
    assert realtime['deadlines'] - steps <= realtime['missed_deadlines'] <= realtime['deadlines']
    # the summary says them too
    assert f'{realtime["missed_deadlines"]:.0f} of {realtime["deadlines"]:.0f} (' in result.stdout
    assert (0.0 < realtime['latency_p50_ms'] <= realtime['latency_p99_ms']
            <= realtime['latency_max_ms'])
    with Reader(out / 'usmc' / 'bag') as reader:
        stamps = {topic: [] for topic in ('/clock', '/airship/odom', '/airship/control/actuators')}
        for connection, stamp, _ in reader.messages():
            if connection.topic in stamps:
                stamps[connection.topic].append(stamp)
    clock = stamps['/clock']
    assert len(clock) == steps and all(b - a == 2_000_000 for a, b in itertools.pairwise(clock))
    assert set(stamps['/airship/control/actuators']) <= set(stamps['/airship/odom'])  # answers
    def shifted(offset: int) -> str:        # the loop's priority plus offset, if it has one
        return expected_scheduling if expected_scheduling == 'SCHED_OTHER' else (
            f'SCHED_FIFO {RT_PRIORITY + offset}')
    # the simulator ticks and takes the command above the loop; the recorder runs below it
    assert run['scheduling'] == {'controller': shifted(0), 'observer': shifted(0),
                                 'recorder': shifted(-1), 'simulator': shifted(1),
                                 'trajectory_generator': shifted(0)}


def _close(a: object, b: object) -> bool:
    """Equal to rounding, recursively through dicts and lists."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-9 + 1e-9 * abs(b)
    return a == b


def test_bad_scenario_is_one_line_without_traceback(tmp_path: Path) -> None:
    result = airship_sil('run', '--scenario', 'nope', '--out', str(tmp_path), timeout_s=120)
    assert result.returncode == 2
    assert 'nope' in result.stderr and 'Traceback' not in result.stderr


def test_output_to_a_reader_that_left_ends_the_command_quietly_as_a_unix_tool() -> None:
    """`airship-sil demo | head` with the reader gone before the first line, output buffered or
    not, and a bad flag's line to a closed stderr: no traceback, exit code 141 (SIGPIPE's)."""
    command = [sys.executable, '-c', 'from airship_sil.command import console; console()']
    for args, stream, unbuffered in ((('demo', '--duration', '2'), 'stdout', ''),
                                     (('demo', '--duration', '2'), 'stdout', '1'),
                                     (('run', '--duration', 'abc'), 'stderr', '')):
        read_end, write_end = os.pipe()
        os.close(read_end)
        environment = {key: value for key, value in os.environ.items() if key != 'PYTHONUNBUFFERED'}
        if unbuffered:
            environment['PYTHONUNBUFFERED'] = unbuffered
        other = subprocess.PIPE
        result = subprocess.run([*command, *args],
                                stdout=write_end if stream == 'stdout' else other,
                                stderr=write_end if stream == 'stderr' else other, text=True,
                                env=environment, timeout=120, check=False)
        os.close(write_end)
        assert result.returncode == 141, (args, unbuffered, result.stdout, result.stderr)
        assert not (result.stdout or result.stderr), (args, unbuffered)


def read_strict_json(path: Path) -> dict:
    """The document, refusing NaN and Infinity as JSON.parse would."""
    def refuse(constant: str) -> None:
        raise AssertionError(f'{path}: {constant} is not JSON')
    return json.loads(path.read_text(), parse_constant=refuse)


def test_a_short_run_writes_strict_json_with_null_and_the_reason(tmp_path: Path) -> None:
    out = tmp_path / 'short'
    result = airship_sil('run', '--in-process', '--controller', 'usmc', '--duration', '1',
                         '--out', str(out), '--quiet', timeout_s=300)
    assert result.returncode == 0, result.stderr
    metrics = read_strict_json(out / 'metrics.json')
    run = metrics['controllers']['usmc']
    initial = run['windows'][0]
    assert initial['name'] == 'initial' and initial['end_s'] == 1.0        # clipped to the run
    assert initial['lumped_uncertainty_rmse'] == [None] * 6
    assert 'settle' in initial['note']
    assert 'controllers.usmc.windows.0.lumped_uncertainty_rmse.0' in metrics['not_computed']
    assert math.isfinite(run['chattering'])
    assert math.isfinite(run['whole_run']['horizontal_error_m']['max'])


def test_ctrl_c_mid_run_closes_the_bag_and_writes_the_metrics_of_the_part_flown(
        tmp_path: Path, domain_ids, stopped_command) -> None:
    from airship_sil.graph import GraphListener

    out, domain_id = tmp_path / 'interrupted', domain_ids()
    listener = GraphListener(domain_id)
    try:
        code, stderr, stopped_s = stopped_command(
            ['run', '--controller', 'usmc', '--duration', '600', '--out', str(out), '--quiet',
             '--domain-id', str(domain_id)],
            ready=lambda: float(listener.status('simulator').get('sim_time_s', -1)) >= 2.0,
            stop=lambda process: process.send_signal(signal.SIGINT),
            wait=lambda: listener.poll(timeout_s=0.05, callbacks=50))
    finally:
        listener.close()
    assert code == 130, stderr
    assert stopped_s <= 5.0                     # the nodes' grace; 2.9 s measured (README)
    assert 'Traceback' not in stderr and stderr.count('\n') == 1
    assert 'interrupted during USMC: bags closed' in stderr
    assert f'`airship-sil analyse {out}` makes the report' in stderr
    with Reader(out / 'usmc' / 'bag') as reader:                         # closed: it opens
        flown = reader.message_count
    run = read_strict_json(out / 'metrics.json')['controllers']['usmc']
    assert 1000 <= run['steps'] < 300_000 and flown >= run['steps'] * 11
    assert all(count <= 1 for count in run['missing_steps'].values())   # the step cut short
    analysed = airship_sil('analyse', str(out), timeout_s=300)         # the run directory's bags
    assert analysed.returncode == 0, analysed.stderr
    report = read_strict_json(out / 'analysis' / 'metrics.json')['controllers']
    assert set(report) == {'usmc'} and report['usmc']['steps'] == run['steps']
    assert (out / 'analysis' / 'report.html').exists()


#: A bound on a step's bytes in a bag: its 11 messages take about 3.2 kB of CDR and 0.3 kB of
#: record headers before compression.
MAX_BAG_BYTES_PER_STEP = 8192


def _process_with_argument(argument: str) -> int:
    """The pid of the one running process whose command line has `argument`."""
    pids = [int(entry.name) for entry in Path('/proc').iterdir() if entry.name.isdigit()
            and argument in _command_line(entry)]
    assert len(pids) == 1, pids
    return pids[0]


def _command_line(proc_entry: Path) -> list[str]:
    try:
        return (proc_entry / 'cmdline').read_bytes().decode(errors='replace').split('\0')
    except OSError:                                      # it ended while we looked
        return []


def test_a_graph_that_dies_mid_run_is_named_and_the_other_keeps_its_part_flown(
        tmp_path: Path, stopped_command) -> None:
    """Both controllers at once, the SMC's composed loop (with its recorder) killed mid-run:
    one line naming SMC and its bag to recover, the USMC stopped with it, its bag closed and
    the metrics of its part flown written."""
    out = tmp_path / 'one-dies'
    bags = {kind: out / kind / 'bag' / 'bag.mcap' for kind in ('smc', 'usmc')}
    written: dict[str, int] = {}

    def kill_the_smc_loop(_: object) -> None:
        written.update({kind: bag.stat().st_size for kind, bag in bags.items()})
        os.kill(_process_with_argument(str(out / 'smc' / 'ros_parameters.yaml')), signal.SIGKILL)

    code, stderr, _ = stopped_command(
        ['run', '--duration', '600', '--out', str(out), '--quiet'],
        ready=lambda: all(bag.exists() and bag.stat().st_size > 300_000 for bag in bags.values()),
        stop=kill_the_smc_loop, wait=lambda: time.sleep(0.1))
    assert code == 1, stderr
    assert 'Traceback' not in stderr and stderr.count('\n') == 1
    assert stderr.startswith('airship-sil: error: SMC: node loop exited with code -9; '), stderr
    assert f'`airship-sil recover {out / "smc" / "bag"}` rescues its messages' in stderr
    assert 'USMC was stopped with it; metrics of the part flown (usmc ' in stderr
    assert f'`airship-sil analyse {out}` makes the report' in stderr
    usmc = read_strict_json(out / 'metrics.json')['controllers']
    # What the bags had written when the SMC's loop was killed holds at least this many steps.
    flushed = {kind: size // MAX_BAG_BYTES_PER_STEP for kind, size in written.items()}
    assert set(usmc) == {'usmc'} and flushed['usmc'] <= usmc['usmc']['steps'] < 300_000
    with Reader(out / 'usmc' / 'bag') as reader:                        # closed: it opens
        assert reader.message_count >= usmc['usmc']['steps'] * 11
    status = json.loads((out / 'run.json').read_text())['status']
    assert status.startswith('failed: SMC: node loop exited with code -9')
    analysed = airship_sil('analyse', str(out), timeout_s=300)   # the SMC's bag recovered
    assert analysed.returncode == 0, analysed.stderr
    report = read_strict_json(out / 'analysis' / 'metrics.json')['controllers']
    assert report['usmc']['steps'] == usmc['usmc']['steps']
    assert report['smc']['steps'] >= flushed['smc']


def test_a_run_interrupted_before_its_recorder_wrote_a_byte_has_flown_nothing(
        tmp_path: Path) -> None:
    """Ctrl-C while the graph starts: the recorder has opened its MCAP file but written nothing
    yet. That is no step flown (the command then says 'interrupted before the first step', exit
    130), not a bag cut short (it said 'no MCAP footer', exit 2)."""
    out = tmp_path / 'run'
    args = build_parser().parse_args(['run', '--out', str(out)])
    with Progress(disable=True) as progress:
        flight = GraphFlight(args, load_scenario('paper'), out, 'usmc', load_observer_config(),
                             load_controller_config(kind='usmc'), progress, 0)
    assert flight.partial_log() is None                       # no bag begun
    flight.bag.mkdir()
    (flight.bag / 'bag.mcap').touch()
    assert flight.partial_log() is None                       # begun, nothing written


def test_start_timeout_stops_a_graph_whose_sim_time_has_not_moved_in_one_line(
        tmp_path: Path, domain_ids) -> None:
    """`--start-timeout` reaches the runner's start watch: 0.5 s is less than a node process
    takes to import, so the graph is stopped before its first step, exit 1, and says so."""
    out = tmp_path / 'slow-start'
    result = airship_sil('run', '--controller', 'smc', '--start-timeout', '0.5', '--out', str(out),
                         '--quiet', '--domain-id', str(domain_ids()), timeout_s=120)
    assert result.returncode == 1, result.stderr
    assert 'Traceback' not in result.stderr and result.stderr.count('\n') == 1
    said = result.stderr
    assert said.startswith('airship-sil: error: SMC: the graph did not get going: sim time stood '
                           'still for 0.5 s before its first steps; '), said
    assert json.loads((out / 'run.json').read_text())['status'].startswith('failed: SMC: the graph')
    running = [entry for entry in Path('/proc').iterdir() if entry.name.isdigit()
               and str(out / 'smc' / 'ros_parameters.yaml') in _command_line(entry)]
    assert running == []
