"""`airship-sil`: the command line of the toolkit."""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import math
import os
import shutil
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from airship_model.config import ConfigError
from airship_model.scenario import SEED_LIMIT, Scenario, load_scenario
from airship_msgs import contract
from airship_runtime.step import BROKEN_PIPE_EXIT, exit_process
from airship_sil.graph import (
    DOMAIN_ID_RANGE,
    RT_PRIORITY,
    STALL_TIMEOUT_S,
    START_TIMEOUT_S,
    Graph,
    GraphError,
    on_stop_signal,
)
from airship_sil.rundir import (
    default_run_directory,
    mark_run,
    write_metrics,
    write_run_json,
    write_run_record,
)
from airship_sil.runlog import RunLog

# The cores, the bag reader and the analysis (4 s of imports) load in the commands that use
# them: `--help`, a bad flag or a bad file answer in about a second.
if TYPE_CHECKING:                     # the campaign's modules load Dask: only when it runs
    from airship_sil.campaign.spec import Campaign, Case
    from airship_sil.campaign.store import ResultStore


class Interrupted(Exception):
    """Ctrl-C or SIGTERM during the graph runs of some controllers: the log of the part each
    flew (None if nothing was recorded), and the nodes that had to be killed."""

    def __init__(self, logs: dict[str, RunLog | None], killed: list[str]) -> None:
        super().__init__(', '.join(logs))
        self.logs, self.killed = logs, killed


#: Memory a run needs per step (bytes): one RunLog (109 float64 signals) per controller, and
#: for a graph run the bag's messages while they are read (11 topics of CDR, measured ~3.2 kB).
LOG_BYTES_PER_STEP = 109 * 8
BAG_BYTES_PER_STEP = 4096
#: Memory of a campaign's worker process before its run's log (measured: about 350 MB resident).
WORKER_BYTES = 400 * 2**20
#: `analyse` wrote everything, but chunks of a bag failed their CRC (their messages are lost).
DAMAGED_BAG_EXIT = 3
REALTIME_KEYS = ('deadlines', 'missed_deadlines', 'latency_p50_ms', 'latency_p99_ms',
                 'latency_max_ms')
CONTROLLERS = {'smc': ('smc',), 'usmc': ('usmc',), 'both': ('smc', 'usmc')}


def _scenario_from(args: argparse.Namespace) -> Scenario:
    overrides = {key: value for key, value in (('duration_s', args.duration), ('seed', args.seed))
                 if value is not None}
    return load_scenario(args.scenario, **overrides)


@contextmanager
def domain(args: argparse.Namespace) -> Iterator[int]:
    """The run's ROS domain id, held for it on this machine: `--domain-id` or a free one. The
    in-process loop needs none."""
    if getattr(args, 'in_process', False):
        yield -1
        return
    from airship_sil.graph import claim_domain

    lock = claim_domain(args.domain_id)
    try:
        yield lock.domain_id
    finally:
        lock.release()


def demo(args: argparse.Namespace) -> int:
    """Fly the scenario open loop on the level-flight trim command and print a summary."""
    from airship_sim.plant import Plant

    scenario = _scenario_from(args)
    plant = Plant(scenario)
    command = plant.trim.actuators
    peaks = {event.name: np.zeros(6) for event in scenario.disturbances}
    start = time.perf_counter()
    for _ in range(scenario.steps):
        plant.step(command)
        for event in scenario.disturbances:
            if event.start_s < plant.t < event.end_s:
                peaks[event.name] = np.maximum(peaks[event.name],
                                               np.abs(plant.true_lumped_uncertainty()))
    wall = time.perf_counter() - start
    eta = plant.x[:6]
    print(f'scenario {scenario.name}, seed {scenario.seed}: {scenario.steps} steps of '
          f'{scenario.step_s} s open loop on the trim command '
          f'(T {plant.trim.thrust_N:.2f} N, elevator {np.degrees(plant.trim.elevator):.1f} deg)')
    print(f'  wall time {wall:.2f} s, {scenario.duration_s / wall:.0f}x real time')
    print(f'  final position NED [{eta[0]:.1f}, {eta[1]:.1f}, {eta[2]:.1f}] m, '
          f'heading {np.degrees(eta[5]):.1f} deg, speed {np.linalg.norm(plant.x[6:9]):.2f} m/s')
    for name, peak in peaks.items():
        print(f'  peak true lumped uncertainty in {name}: '
              f'[{", ".join(f"{value:.2f}" for value in peak)}] (N, N m, body FRD)')
    return 0


def summary_table(metrics: dict) -> Table:
    """Per controller and window: horizontal error RMS / max (m); chattering and saturation."""
    table = Table(title=f'{metrics["scenario"]}, seed {metrics["seed"]}: '
                        'horizontal error RMS / max, m')
    runs = metrics['controllers']
    table.add_column('window')
    for kind in runs:
        table.add_column(kind.upper(), justify='right')
    names = ['whole_run'] + [w['name'] for w in next(iter(runs.values()))['windows']]
    for index, name in enumerate(names):
        cells = []
        for run in runs.values():
            window = run['whole_run'] if index == 0 else run['windows'][index - 1]
            error = window['horizontal_error_m']
            cells.append(f'{error["rms"]:.2f} / {error["max"]:.2f}')
        table.add_row(name, *cells)
    for label, key, form in (('chattering, 1/s', 'chattering', '{:.3f}'),
                             ('saturated fraction', 'saturated_fraction', '{:.3f}'),
                             ('real-time factor', 'real_time_factor', '{:.1f}x')):
        table.add_row(label, *(form.format(run[key]) for run in runs.values()))
    realtime = [run.get('realtime') for run in runs.values()]
    if all(realtime):                                   # paced by the wall clock
        table.add_row('missed deadlines', *(_missed_deadlines(figures) for figures in realtime))
        table.add_row('latency p50 / p99, ms', *(
            f'{figures["latency_p50_ms"]:.2f} / {figures["latency_p99_ms"]:.2f}'
            for figures in realtime))
    return table


def _missed_deadlines(figures: dict[str, float]) -> str:
    """'M of D (P %)': the missed deadlines of a real-time run just flown."""
    missed, deadlines = figures['missed_deadlines'], figures['deadlines']
    return f'{missed:.0f} of {deadlines:.0f} ({100 * missed / deadlines:.1f} %)'


class GraphFlight:
    """One controller's run through the graph: its processes (`graph`), its progress line and
    its bag, read into the run's log."""

    def __init__(self, args: argparse.Namespace, scenario: Scenario, out: Path, kind: str,
                 observer_config: object, controller_config: object, progress: Progress,
                 domain_id: int) -> None:
        from airship_controller.trajectory import make_trajectory
        from airship_sil.graph import graph_parameters, parameter_file

        self.kind, self.realtime = kind, args.realtime
        directory = out / kind
        directory.mkdir(parents=True, exist_ok=True)
        self.bag = directory / 'bag'
        parameters = parameter_file(directory / 'ros_parameters.yaml', graph_parameters(
            args.scenario, scenario, observer_config, controller_config, self.bag,
            realtime=args.realtime))
        self.graph = Graph(directory, parameters, domain_id, compose=not args.multi_process,
                           stall_timeout_s=args.stall_timeout,
                           start_timeout_s=args.start_timeout, rt_priority=args.rt_priority)
        self._progress = progress
        self._task = progress.add_task(kind.upper(), total=scenario.duration_s, status='starting')
        self._observation_points = make_trajectory(scenario.trajectory).observation_points

    def report(self) -> None:
        """Show the simulator's sim time and real-time factor."""
        listener = self.graph.listener
        status = listener.status('simulator') if listener else {}      # sim and wall s
        if 'sim_time_s' in status:
            t = float(status['sim_time_s'])
            factor = t / max(float(status['wall_time_s']), 1e-9)
            self._progress.update(self._task, completed=t,
                                  status=f'{t:6.1f} s sim, {factor:4.1f}x real time')

    def partial_log(self) -> RunLog | None:
        """The log of the part flown (after an interruption), None if no step was recorded: no
        bag begun, its file still empty (the writer's first bytes come with its first chunk),
        or no step in it."""
        from airship_sil.bag import read_run

        if not any(path.stat().st_size for path in self.bag.glob('*.mcap')):
            return None
        log = read_run(self.bag, self._observation_points)
        return log if len(log['t']) else None

    def closed_log(self) -> RunLog | None:
        """The log of the part flown if its bag was closed (after a graph failed), else None."""
        return self.partial_log() if self.graph.bag_closed else None

    def log(self) -> RunLog:
        """The run's signals, read from its bag (with the real-time figures if real time)."""
        from airship_sil.bag import read_run
        from airship_sil.metrics import node_scheduling

        log = read_run(self.bag, self._observation_points)
        simulator = log.extra['diagnostics'].get(f'{contract.NAMESPACE}/simulator', {})
        if self.realtime:                                                  # its last status
            log.extra['realtime'] = {key: float(simulator[key]) for key in REALTIME_KEYS
                                     if key in simulator}
        refused = [node for node, scheduler in node_scheduling(log).get('scheduling', {}).items()
                   if scheduler == 'SCHED_OTHER']
        if self.graph.asks_rt_priority and refused:
            print(f'note: {", ".join(refused)} ran without real-time priority, refused (the '
                  f'reason is in {self.graph.directory / "logs"})', file=sys.stderr)
        return log


def fly_graphs(args: argparse.Namespace, scenario: Scenario, out: Path, observer_config: object,
               controller_configs: dict[str, object], progress: Progress, domain_id: int,
               logs: dict[str, RunLog]) -> None:
    """Fly each controller through the graph into `logs`. Both at once, each graph on a domain
    of its own (a lockstep graph keeps about one core busy: its hops are serial), unless in
    real time (they would take each other's deadlines) or on the one `--domain-id` given.
    Interrupted (Ctrl-C, SIGTERM), the nodes are stopped cleanly and `Interrupted` carries the
    logs of the parts flown."""
    from airship_sil.graph import claim_domain, run_graphs

    kinds = list(controller_configs)
    together = len(kinds) > 1 and not args.realtime and args.domain_id is None
    with contextlib.ExitStack() as held:
        domain_ids = [domain_id]
        for _ in kinds[1:] if together else ():
            lock = claim_domain(None)
            held.callback(lock.release)
            domain_ids.append(lock.domain_id)
        batches = [kinds] if together else [[kind] for kind in kinds]
        for batch in batches:
            if not args.quiet:                         # where to watch it (ROS tools, Foxglove)
                progress.console.print(', '.join(f'{kind.upper()} on ROS domain {domain_ids[index]}'
                                                 for index, kind in enumerate(batch)))
            flights = [GraphFlight(args, scenario, out, kind, observer_config,
                                   controller_configs[kind], progress, domain_ids[index])
                       for index, kind in enumerate(batch)]
            try:
                run_graphs([flight.graph for flight in flights],
                           [flight.report for flight in flights], args.timeout)
            except KeyboardInterrupt:
                raise Interrupted({flight.kind: flight.partial_log() for flight in flights},
                                  [name for flight in flights for name in flight.graph.killed]
                                  ) from None
            except GraphError as error:
                raise flights_failed(error, flights, logs) from None
            for flight in flights:
                logs[flight.kind] = flight.log()
                logs[flight.kind].save(out / f'{flight.kind}.npz')


def flights_failed(error: GraphError, flights: list[GraphFlight],
                   logs: dict[str, RunLog]) -> GraphError:
    """`error` of the graph of one of `flights` (flown at once), named by its controller, with
    what became of the others (stopped with it, their bags closed or not); the logs of the
    parts flown whose bags were closed go into `logs`."""
    notes = [str(error)]
    for flight in flights:
        log = flight.closed_log()
        if log is not None:
            logs[flight.kind] = log
        if flight.graph is error.graph:
            notes[0] = f'{flight.kind.upper()}: {error}'
        elif error.graph is not None and not flight.graph.finished:
            notes.append(f'{flight.kind.upper()} was stopped with it; '
                         f'{flight.graph.unclosed_bag_note()}'.removesuffix('; '))
    return GraphError('; '.join(notes), exit_code=error.exit_code)


def run_telemetry(args: argparse.Namespace, scenario: Scenario, out: Path) -> int:
    """Observer, controller and trajectory generator on odometry from outside, until Ctrl-C
    (or `--duration` s of wall time); the bag records what came in and what was commanded."""
    from airship_controller.smc import load_controller_config
    from airship_estimator.ukf import load_observer_config
    from airship_sil.graph import graph_parameters, parameter_file

    kind = args.controller
    directory = out / kind
    observer_config = load_observer_config(args.observer_params)
    controller_config = load_controller_config(args.controller_params, kind=kind)
    parameters = graph_parameters(args.scenario, scenario, observer_config, controller_config,
                                  directory / 'bag', telemetry=True,
                                  watchdog_timeout_s=args.watchdog_timeout)
    for node in ('observer', 'trajectory_generator', 'recorder'):
        parameters[node]['odometry_qos'] = args.odometry_qos
    with domain(args) as domain_id:
        write_run_record(out, scenario, {'observer': observer_config,
                                         f'controller_{kind}': controller_config}, sys.argv)
        directory.mkdir(parents=True)
        graph = Graph(directory, parameter_file(directory / 'ros_parameters.yaml', parameters),
                      domain_id, compose=not args.multi_process, telemetry=True,
                      rt_priority=args.rt_priority)
        print(f'telemetry: listening on {contract.ODOM.resolved()} (ROS domain {domain_id}, QoS '
              f'{args.odometry_qos}), commanding on {contract.ACTUATORS.resolved()}; Ctrl-C stops',
              file=sys.stderr)
        try:
            graph.run(timeout_s=args.duration)        # in telemetry, the duration ends it
        except KeyboardInterrupt:
            pass
        except Exception as exc:
            mark_failed(out, exc)
            raise
    mark_run(out, 'complete')
    print(f'run directory: {out} (bag: {directory / "bag"})')
    return 0


def run_directory(args: argparse.Namespace, scenario: Scenario) -> Path:
    """`--out`, or runs/<scenario>-<UTC time>; ConfigError if it exists and is not empty (a
    run never writes over another)."""
    return new_directory(Path(args.out) if args.out else default_run_directory(scenario.name))


def output_directory(out: Path) -> Path:
    """`out`, unless it is a file (ConfigError: output goes into a directory)."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f'--out {out}: is a file, not a directory; give a directory')
    return out


def new_directory(out: Path) -> Path:
    """`out`, unless it is a file or a directory that is not empty (ConfigError: a run never
    writes over another)."""
    if output_directory(out).exists() and any(out.iterdir()):
        raise ConfigError(f'--out {out}: exists and is not empty; give a new directory')
    return out


def preflight(scenario: Scenario, source: str, runs: int, graph: bool) -> None:
    """What can be known to fail before anything is written: the initial trim, and the memory
    `runs` logs of the scenario need (ConfigError; `source`: the scenario's name or path)."""
    from airship_model import model
    from airship_sim.trim import level_flight_trim

    try:
        level_flight_trim(model.plant_params(scenario.load_vehicle()),
                          scenario.initial_state.speed_m_s)
    except ConfigError as exc:
        raise ConfigError(f'{source}: {exc}') from None
    per_step = runs * LOG_BYTES_PER_STEP + (BAG_BYTES_PER_STEP if graph else 0)
    check_memory(scenario.steps * per_step, f'{source}: duration_s {scenario.duration_s:g}: '
                 f'{scenario.steps} steps', 'give a shorter --duration')


def check_memory(needed: float, what: str, remedy: str) -> None:
    """ConfigError ("`what` need about ... GiB, and ... are free; `remedy`") if `needed` bytes
    are more than 80 % of the free memory."""
    available = available_memory_bytes()
    if available is not None and needed > 0.8 * available:
        raise ConfigError(f'{what} need about {needed / 2**30:.1f} GiB, and '
                          f'{available / 2**30:.1f} GiB are free; {remedy}')


def available_memory_bytes() -> int | None:
    """MemAvailable of /proc/meminfo (None where there is none)."""
    try:
        for line in Path('/proc/meminfo').read_text().splitlines():
            if line.startswith('MemAvailable:'):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def refuse_contradictions(args: argparse.Namespace) -> None:
    """ConfigError (exit 2) for flags of `run` that cannot hold together: a vehicle's telemetry
    feeds one controller; the in-process loop has no node graph to spread, pace, put on a domain
    or feed from a vehicle."""
    if args.source == 'telemetry' and args.controller == 'both':
        raise ConfigError('--source telemetry flies one controller: give --controller smc or usmc')
    if not args.in_process:
        return
    graph_only = {'--multi-process': args.multi_process, '--realtime': args.realtime,
                  '--source telemetry': args.source == 'telemetry',
                  '--domain-id': args.domain_id is not None}
    given = [flag for flag, chosen in graph_only.items() if chosen]
    if given:
        raise ConfigError(f'--in-process flies the cores without ROS; {" and ".join(given)} '
                          f'{"is" if len(given) == 1 else "are"} for the node graph')


def run(args: argparse.Namespace) -> int:
    """Fly the scenario closed loop for the chosen controllers; write the run directory. Bad
    input is refused before anything is written; a run that fails or is interrupted leaves
    its directory with `status` in run.json saying so."""
    refuse_contradictions(args)
    if args.source == 'telemetry':
        scenario = load_scenario(args.scenario)
        out = run_directory(args, scenario)
        return run_telemetry(args, scenario, out)
    scenario = _scenario_from(args)
    out = run_directory(args, scenario)
    from airship_controller.smc import load_controller_config  # the cores, once the scenario
    from airship_estimator.ukf import load_observer_config  # and --out are good
    from airship_sil.analysis import write_analysis

    observer_config = load_observer_config(args.observer_params)
    controller_configs = {kind: load_controller_config(args.controller_params, kind=kind)
                          for kind in CONTROLLERS[args.controller]}
    preflight(scenario, args.scenario, len(controller_configs), graph=not args.in_process)
    parameters = {'observer': observer_config, **{f'controller_{kind}': config
                                                  for kind, config in controller_configs.items()}}
    console = Console(stderr=True)
    logs: dict[str, RunLog] = {}
    columns = (TextColumn('{task.description}'), BarColumn(), TextColumn('{task.fields[status]}'),
               TimeRemainingColumn())
    with domain(args) as domain_id:
        write_run_record(out, scenario, parameters, sys.argv)
        try:
            with Progress(*columns, console=console, disable=args.quiet) as progress:
                fly(args, scenario, out, observer_config, controller_configs, progress,
                    domain_id, logs)
        except Interrupted as interrupted:
            mark_run(out, 'interrupted')
            return report_interruption(interrupted, scenario, out, logs)
        except GraphError as exc:              # a graph failed: what was flown is kept
            error = GraphError(f'{exc}; {write_part_flown(out, scenario, logs)}'
                               if logs else str(exc), exit_code=exc.exit_code)
            mark_failed(out, error)
            raise error from None
        except Exception as exc:
            mark_failed(out, exc)
            raise
    analysis = write_analysis(scenario, logs, out)
    mark_run(out, 'complete')
    Console().print(summary_table(analysis.document))
    print(f'run directory: {out} (metrics: {analysis.metrics.name}, '
          f'report: {analysis.report.name})')
    return 0


def report_interruption(interrupted: Interrupted, scenario: Scenario, out: Path,
                        logs: dict[str, RunLog]) -> int:
    """Write the metrics of the part flown, say so in one line; exit code 130."""
    logs |= {kind: log for kind, log in interrupted.logs.items() if log is not None}
    killed = f'; killed: {", ".join(interrupted.killed)}' if interrupted.killed else ''
    if logs:
        during = ' and '.join(kind.upper() for kind in interrupted.logs)
        print(f'airship-sil: interrupted during {during}: bags closed, '
              f'{write_part_flown(out, scenario, logs)}{killed}', file=sys.stderr)
    else:
        print(f'airship-sil: interrupted before the first step{killed}', file=sys.stderr)
    return 130


def write_part_flown(out: Path, scenario: Scenario, logs: dict[str, RunLog]) -> str:
    """Write the metrics of the graph runs in `logs`, flown in part or whole: 'metrics of the
    part flown (smc 12.34 s, ...) in PATH; `airship-sil analyse OUT` makes the report', or
    why they could not be written."""
    from airship_sil.metrics import metrics_document

    flown = ', '.join(f'{kind} {float(log["t"][-1, 0]) + scenario.step_s:.2f} s'
                      for kind, log in logs.items())
    try:
        metrics = write_metrics(out, metrics_document(scenario, logs, scenario.load_vehicle()))
    except OSError as exc:
        return f'the metrics of the part flown ({flown}) could not be written: {exc.strerror}'
    return (f'metrics of the part flown ({flown}) in {metrics}; `airship-sil analyse {out}` '
            'makes the report (of every bag, an unclosed one recovered)')


def fly(args: argparse.Namespace, scenario: Scenario, out: Path, observer_config: object,
        controller_configs: dict[str, object], progress: Progress, domain_id: int,
        logs: dict[str, RunLog]) -> None:
    """Fly each controller (in process or through the graph) into `logs`, saving each log."""
    from airship_sil.loop import run_closed_loop

    if not args.in_process:
        fly_graphs(args, scenario, out, observer_config, controller_configs, progress,
                   domain_id, logs)
        return
    for kind, config in controller_configs.items():
        task = progress.add_task(kind.upper(), total=scenario.duration_s, status='')
        clock = time.perf_counter()

        def report(t: float, task: int = task, clock: float = clock) -> None:
            factor = t / max(time.perf_counter() - clock, 1e-9)
            progress.update(task, completed=t, status=f'{t:6.1f} s sim, {factor:4.1f}x real time')

        logs[kind] = run_closed_loop(scenario, config, observer_config, report)
        logs[kind].save(out / f'{kind}.npz')


def analyse_bags(args: argparse.Namespace) -> int:
    """Metrics, figures and report of recorded runs."""
    from airship_sil.analysis import analyse

    given = [Path(path) for path in args.bags]
    bags_of = [run_bags(path) for path in given]
    first = given[0].resolve()                        # a run directory, or beside its bag
    home = first if bags_of[0] != [given[0]] else first.parent
    out = output_directory(Path(args.out) if args.out else home / 'analysis')
    analysis = analyse([bag for bags in bags_of for bag in bags], out)
    Console().print(summary_table(analysis.document))
    for note in analysis.notes:
        print(f'note: {note}')
    print(f'{out}: {analysis.metrics.name}, {analysis.report.name}, '
          f'{len(analysis.figures)} figures')
    damaged = [note for note in analysis.notes if 'is damaged' in note]
    if damaged:
        print(f'airship-sil: {len(damaged)} damaged chunks: analysed without their messages',
              file=sys.stderr)
        return DAMAGED_BAG_EXIT
    return 0


def run_bags(path: Path) -> list[Path]:
    """The bags of `path`: the bag directory itself, or for a run directory (`airship-sil run`'s:
    no .mcap file of its own) the bag of each controller flown in it, `<kind>/bag`."""
    inside = [path / kind / 'bag' for kind in CONTROLLERS['both'] if (path / kind / 'bag').is_dir()]
    return inside if inside and not any(path.glob('*.mcap')) else [path]


def recover_bag(args: argparse.Namespace) -> int:
    """Copy what a killed recorder left into a new, readable bag."""
    from airship_sil.recover import recover

    out = Path(args.out) if args.out else Path(f'{Path(args.bag).resolve()}-recovered')
    recovery = recover(Path(args.bag), out)
    print(f'{out}: recovered {recovery.total} messages ({recovery.ended_by})')
    for topic, count in sorted(recovery.messages.items()):
        print(f'  {topic}: {count}')
    return 0


def replay_bag(args: argparse.Namespace) -> int:
    """Play a bag's /clock and odometry through observer and controller; record a new bag and
    compare its commands with the recorded ones."""
    from airship_controller.smc import load_controller_config
    from airship_estimator.ukf import load_observer_config
    from airship_sil.analysis import bag_scenario
    from airship_sil.bag import BagError, bag_mcap_files, bag_metadata
    from airship_sil.graph import graph_parameters, parameter_file
    from airship_sil.replay import compare_commands

    bag = Path(args.bag).resolve()
    bag_mcap_files(bag)
    if not (bag / 'metadata.yaml').is_file():
        raise BagError(f'{bag}: never closed (was its recorder killed?); `airship-sil recover` '
                       'it, then replay the recovered bag')
    recorded = bag_metadata(bag)
    recorded_kind = recorded.get('controller', 'unknown')
    kind = args.controller or recorded_kind
    if kind not in CONTROLLERS['both']:
        raise BagError(f'{bag}: the bag does not say which controller flew it; give --controller '
                       'smc or usmc')
    out = new_directory(Path(args.out) if args.out else bag.parent / f'replay-{kind}')
    # The parameters the bag was flown with, unless files are given (then: defaults + file).
    flown = recorded.get('parameters', {})
    observer = load_observer_config(args.observer_params, **(
        {} if args.observer_params else flown.get('observer', {})))
    controller = load_controller_config(args.controller_params, **(
        {} if args.controller_params else flown.get('controller', {})) | {'kind': kind})
    scenario, scenario_path = bag_scenario(bag, out / 'flown')
    parameters = graph_parameters(str(scenario_path), scenario, observer, controller,
                                  out / 'bag', replay=bag)
    with domain(args) as domain_id:
        graph = Graph(out, parameter_file(out / 'ros_parameters.yaml', parameters), domain_id,
                      compose=not args.multi_process, replay=True,
                      stall_timeout_s=args.stall_timeout,
                      start_timeout_s=args.start_timeout, rt_priority=args.rt_priority)
        try:
            graph.run(timeout_s=args.timeout)
        except KeyboardInterrupt:
            print(f'airship-sil: interrupted: {replay_kept(graph)}', file=sys.stderr)
            return 130
    comparison = compare_commands(bag, out / 'bag')
    (out / 'replay.json').write_text(json.dumps(
        {'bag': str(bag), 'recorded_controller': recorded_kind, 'controller': kind,
         **comparison}, indent=2) + '\n')
    print(f'{out / "bag"}: {comparison["steps"]} steps replayed through {kind.upper()} '
          f'(recorded with {recorded_kind.upper()}); commands identical: {comparison["identical"]}')
    for name, difference in comparison['max_abs_difference'].items():
        print(f'  {name}: max |replayed - recorded| = {difference:.6g}')
    return 0


def replay_kept(graph: Graph) -> str:
    """What an interrupted replay leaves: no bag, a closed one, or one to recover."""
    bag = graph.bag
    if bag is None or not (bag / 'bag.mcap').exists():
        return 'before the replay began; no bag was written'
    unclosed = graph.unclosed_bag_note().removesuffix('; ')
    return f'the part replayed, in {bag}: {unclosed or "its bag closed"}'


def campaign(args: argparse.Namespace) -> int:
    """Fly a campaign's runs on Dask into a Parquet dataset; write its report. Killed or
    interrupted, every finished run is kept and `--resume` flies only the others. Nothing is
    written before the campaign file and its cases are known to be good, and nothing is left
    if no Dask scheduler answers."""
    from airship_sil.campaign.engine import check_rules, dask_client
    from airship_sil.campaign.report import write_campaign_report
    from airship_sil.campaign.spec import load_campaign
    from airship_sil.campaign.store import ResultStore, schema

    plan = load_campaign(args.file)
    columns = schema(plan)
    check_rules(plan.spec.success, columns, plan.source)
    out = campaign_directory(args, plan.spec.name)
    workers = args.workers or os.cpu_count() or 1
    if args.scheduler is None:
        check_worker_memory(workers, max(case.scenario['duration_s'] / case.scenario['step_s']
                                         for case in plan.cases))
    created = not out.exists()
    store = ResultStore(out / 'rows', columns)   # refuses a directory another campaign writes into
    with contextlib.ExitStack() as stack:
        try:
            client = stack.enter_context(dask_client(workers, args.scheduler))
        except ConfigError:                      # no scheduler answers: leave nothing behind
            store.close()
            if created:
                shutil.rmtree(out)
            raise
        (out / 'campaign.yaml').write_text(plan.source.read_text())
        write_run_json(out, sys.argv, campaign=plan.spec.name, runs=len(plan.cases),
                       earlier=earlier_invocations(out))
        finished = store.finished()
        pending = [case for case in plan.cases if case.key not in finished]
        where = f'the Dask scheduler at {args.scheduler}' if args.scheduler else \
            f'{workers} local workers'
        print(f'campaign {plan.spec.name}: {len(plan.cases)} runs '
              f'({len(plan.cases) - len(pending)} stored), on {where}; '
              f'rows in {store.directory}', file=sys.stderr)
        start = time.perf_counter()
        flown_s: list[float] = []
        try:
            fly_with_progress(plan, pending, store, client, args.quiet, flown_s)
        except KeyboardInterrupt:
            mark_run(out, 'interrupted')
            stored = len(store.finished() & plan.keys)
            print(f'airship-sil: campaign interrupted: {stored} of {len(plan.cases)} runs stored '
                  f'in {store.directory}; `airship-sil campaign {args.file} --out {out} --resume` '
                  'flies the rest', file=sys.stderr)
            return 130
        except Exception as exc:
            mark_failed(out, exc)
            raise
    engine = {'workers': None if args.scheduler else workers, 'scheduler': args.scheduler,
              'runs_flown': len(flown_s), 'wall_time_s': time.perf_counter() - start,
              'mean_run_wall_time_s': sum(flown_s) / len(flown_s) if flown_s else None}
    flags = [flag for name, value in (('--controller-params', plan.spec.controller_params),
                                      ('--observer-params', plan.spec.observer_params)) if value
             for flag in (name, str((plan.source.parent / value).resolve()))]
    report, document = write_campaign_report(plan, store.table(plan.keys), out, flags, engine)
    store.close()
    mark_run(out, 'complete')
    for kind, counts in document['controllers'].items():
        print(f'{kind.upper()}: {counts["held"]} of {counts["runs"]} runs hold '
              f'({counts["ok"]} flown to the end, {counts["diverged"]} diverged, '
              f'{counts["error"] + counts["lost"]} failed)')
    print(f'campaign directory: {out} (rows: rows/, report: {report.name})')
    return 0


def check_worker_memory(workers: int, steps: float) -> None:
    """ConfigError if `workers` local workers, each holding the log of a run of `steps` steps,
    need more memory than is free."""
    check_memory(workers * (WORKER_BYTES + steps * LOG_BYTES_PER_STEP),
                 f'--workers {workers}: they', 'give fewer workers')


def earlier_invocations(out: Path) -> list[dict]:
    """What run.json said of the invocations before this one (a resumed campaign): revision,
    command, start, end and status of each."""
    try:
        record = json.loads((out / 'run.json').read_text())
    except (OSError, ValueError):
        return []
    keys = ('revision', 'command', 'started_utc', 'ended_utc', 'status')
    return [*record.get('earlier', []), {key: record.get(key) for key in keys}]


def campaign_directory(args: argparse.Namespace, name: str) -> Path:
    """The campaign's directory: the one to resume (it must hold rows/), or a new one
    (`--out`, default campaigns/<name>-<UTC time>)."""
    if args.resume:
        if not args.out or not (Path(args.out) / 'rows').is_dir():
            raise ConfigError('--resume: give the --out directory of the campaign to resume '
                              '(it holds rows/)')
        return Path(args.out)
    return new_directory(Path(args.out) if args.out else
                         default_run_directory(name, Path('campaigns')))


def fly_with_progress(plan: Campaign, pending: list[Case], store: ResultStore, client: Any,
                      quiet: bool, flown_s: list[float]) -> None:
    """Fly the campaign's `pending` runs with a progress bar and ETA (progress lines without a
    terminal), appending the wall time of each run flown (s) to `flown_s`."""
    from airship_sil.campaign.engine import fly_campaign

    console = Console(stderr=True)
    total, done = len(plan.cases), len(plan.cases) - len(pending)
    display = (TextColumn('{task.description}'), BarColumn(),
               TextColumn('{task.completed}/{task.total}'), TextColumn('{task.fields[status]}'),
               TimeRemainingColumn())
    lines = PlainProgress(total, done, enabled=not (quiet or console.is_terminal))
    with Progress(*display, console=console, disable=quiet or not console.is_terminal) as progress:
        task = progress.add_task('runs', total=total, completed=done, status='')

        def on_row(row: dict) -> None:
            flown_s.append(float(row.get('wall_time_s') or 0.0))
            progress.update(task, advance=1, status=f'last: case {row["case"]} '
                            f'{row["controller"].upper()} {row["status"]}')
            lines.advance()

        fly_campaign(pending, plan.spec.success, store, client, on_row)


class PlainProgress:
    """Progress lines for a log (no terminal): one per tenth of the runs, with the ETA."""

    def __init__(self, total: int, done: int, enabled: bool) -> None:
        self.total, self.done, self.enabled = total, done, enabled
        self.start, self.first = time.perf_counter(), done
        self.next = done + max(1, total // 10)

    def advance(self) -> None:
        self.done += 1
        if self.enabled and (self.done >= self.next or self.done == self.total):
            self.next = self.done + max(1, self.total // 10)
            rate = (self.done - self.first) / max(time.perf_counter() - self.start, 1e-9)
            eta = (self.total - self.done) / rate if rate > 0 else math.inf
            print(f'campaign: {self.done}/{self.total} runs, ETA {eta / 60:.1f} min',
                  file=sys.stderr)


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a bad flag is one line (`airship-sil: error: ...`) and exit code 2."""

    def error(self, message: str) -> NoReturn:
        print(f'airship-sil: error: {message} (see {self.prog} --help)', file=sys.stderr)
        raise SystemExit(2)


def seconds(most: float) -> Callable[[str], float]:
    """An argparse type: a finite number of seconds in (0, most]."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not a number of seconds') from None
        if not (math.isfinite(value) and 0.0 < value <= most):
            raise argparse.ArgumentTypeError(f'{text}: allowed: 0 < s <= {most:g}')
        return value
    return parse


def integer(what: str, low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer in [low, high] (`what` names it in the error)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f'{text}: allowed: {low} <= {what} <= {high}')
        return value
    return parse


seed = integer('seed', 0, SEED_LIMIT - 1)
domain_id = integer('domain id', *DOMAIN_ID_RANGE)
rt_priority = integer('priority', 0, 99)
RT_PRIORITY_HELP = (f"SCHED_FIFO priority of the graph's processes, 0: the default scheduler "
                    f'(default {RT_PRIORITY}; without the right to it, the default scheduler)')


def add_graph_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a command that starts a graph: its domain, priority and watches."""
    parser.add_argument('--domain-id', type=domain_id,
                        help='ROS domain id of the graph (default: from the process id)')
    parser.add_argument('--rt-priority', type=rt_priority, default=RT_PRIORITY,
                        help=RT_PRIORITY_HELP)
    parser.add_argument('--stall-timeout', type=seconds(3600), default=STALL_TIMEOUT_S,
                        help='stop the graph when sim time stands still this long, s '
                             f'(default {STALL_TIMEOUT_S:g})')
    parser.add_argument('--start-timeout', type=seconds(86_400), default=START_TIMEOUT_S,
                        help='stop the graph when sim time has not moved this long after its '
                             f'start, s (default {START_TIMEOUT_S:g}; a first start compiles '
                             "numba's kernels)")
    parser.add_argument('--timeout', type=seconds(7 * 86_400),
                        help='stop the graph if it has not finished after this many s')


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog='airship-sil', description=__doc__)
    parser.add_argument('--debug', action='store_true', help='show the traceback of an error')
    commands = parser.add_subparsers(dest='command', required=True, parser_class=OneLineParser)
    plant_demo = commands.add_parser('demo', help='fly a scenario open loop (plant only)')
    plant_demo.add_argument('--scenario', default='paper', help='packaged name or YAML path')
    plant_demo.add_argument('--duration', type=seconds(86_400), help='override duration_s, s')
    plant_demo.add_argument('--seed', type=seed, help='override the seed')
    plant_demo.set_defaults(handler=demo)
    closed_loop = commands.add_parser('run', help='fly a scenario closed loop with SMC and/or USMC')
    closed_loop.add_argument('--in-process', action='store_true',
                             help='run the cores in this process (no ROS), as the graph would')
    closed_loop.add_argument('--multi-process', action='store_true',
                             help='one process per node, the recorder too (default: the loop '
                                  'and its recorder composed in one process)')
    closed_loop.add_argument('--realtime', action='store_true',
                             help='pace the simulator by the wall clock (default: lockstep)')
    closed_loop.add_argument('--source', choices=('simulator', 'telemetry'), default='simulator',
                             help='telemetry: no simulator; odometry from a real vehicle')
    closed_loop.add_argument('--odometry-qos', choices=('sensor_data', 'lockstep'),
                             default='sensor_data', help='telemetry: QoS of the odometry input')
    closed_loop.add_argument('--watchdog-timeout', type=seconds(60), default=0.5,
                             help='telemetry: safe command after this long without odometry, s')
    add_graph_arguments(closed_loop)
    closed_loop.add_argument('--controller', choices=sorted(CONTROLLERS), default='both')
    closed_loop.add_argument('--scenario', default='paper', help='packaged name or YAML path')
    closed_loop.add_argument('--duration', type=seconds(86_400),
                             help='override duration_s, s (telemetry: wall time to run)')
    closed_loop.add_argument('--seed', type=seed, help='override the seed')
    closed_loop.add_argument('--out', help='run directory (default runs/<scenario>-<UTC time>)')
    closed_loop.add_argument('--controller-params', help='ROS parameter file of the controller')
    closed_loop.add_argument('--observer-params', help='ROS parameter file of the observer')
    closed_loop.add_argument('--quiet', action='store_true', help='no progress display')
    closed_loop.set_defaults(handler=run)
    analysis = commands.add_parser('analyse', help='metrics, figures and HTML report of bags')
    analysis.add_argument('bags', nargs='+', help='bag directories (one per controller), or a '
                          'run directory (its bags)')
    analysis.add_argument('--out', help='output directory (default: next to the first bag, or '
                          'in the run directory)')
    analysis.set_defaults(handler=analyse_bags)
    replay = commands.add_parser('replay', help='play a bag through observer and controller')
    replay.add_argument('bag', help='bag directory of a run')
    replay.add_argument('--controller', choices=('smc', 'usmc'),
                        help='controller to replay through (default: the recorded one)')
    replay.add_argument('--out', help='output directory (default: next to the bag)')
    replay.add_argument('--multi-process', action='store_true',
                        help='one process per node, the recorder too (default: the loop and '
                             'its recorder composed in one process)')
    add_graph_arguments(replay)
    replay.add_argument('--controller-params', help='ROS parameter file of the controller')
    replay.add_argument('--observer-params', help='ROS parameter file of the observer')
    replay.set_defaults(handler=replay_bag)
    salvage = commands.add_parser('recover', help='rescue the messages of a bag whose recorder '
                                  'was killed')
    salvage.add_argument('bag', help='bag directory (or its .mcap file)')
    salvage.add_argument('--out', help='new bag directory (default BAG-recovered)')
    salvage.set_defaults(handler=recover_bag)
    sweep = commands.add_parser('campaign', help='fly many in-process runs over axes of scenario '
                                'fields on Dask; a Parquet dataset and a report')
    sweep.add_argument('file', help='campaign file, or a packaged campaign (wind-envelope)')
    sweep.add_argument('--out', help='campaign directory (default campaigns/<name>-<UTC time>)')
    sweep.add_argument('--workers', type=integer('workers', 1, 1024),
                       help='worker processes of the local Dask cluster (default: one per core)')
    sweep.add_argument('--scheduler', help='address of a running Dask scheduler '
                       '(tcp://host:8786) to fly on instead of a local cluster')
    sweep.add_argument('--resume', action='store_true',
                       help='fly only the runs that --out does not hold yet')
    sweep.add_argument('--quiet', action='store_true', help='no progress display')
    sweep.set_defaults(handler=campaign)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; configuration and model errors are reported in one line, exit code 2."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit_:                 # --help (0) or a bad flag (2, said in one line)
        return int(exit_.code or 0)
    for signum in (signal.SIGINT, signal.SIGTERM):   # also when started with SIGINT ignored
        signal.signal(signum, on_stop_signal)                    # stop the graph as on Ctrl-C
    try:
        return int(args.handler(args))
    except KeyboardInterrupt:
        print('airship-sil: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:                 # the reader of our output left (`| head`): quietly,
        return BROKEN_PIPE_EXIT             # as a Unix tool ends
    except Exception as exc:  # noqa: BLE001 (every failure is one line and an exit code)
        if args.debug:
            traceback.print_exc()
        message, code = failure(exc)
        print(f'airship-sil: error: {message}', file=sys.stderr)
        return code


def mark_failed(out: Path, exc: BaseException) -> None:
    """run.json's status: failed, and why (`exc`). On a disk too full to take even that it
    stays `running`: the error line, not this, says why the run failed."""
    reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    with contextlib.suppress(OSError):
        mark_run(out, f'failed: {reason}')


def failure(exc: Exception) -> tuple[str, int]:
    """One line and an exit code for an error: 2 for bad input, 1 for a run that failed."""
    if isinstance(exc, ConfigError):
        return str(exc), 2
    if isinstance(exc, GraphError):
        return str(exc), exc.exit_code
    # The bag reader's and the cores' errors: a command that raised one has loaded its module.
    from airship_estimator.ukf import ObserverDivergedError
    from airship_sil.bag import BagError
    from airship_sim.plant import PlantDivergedError

    if isinstance(exc, BagError):
        return str(exc), 2
    if isinstance(exc, (PlantDivergedError, ObserverDivergedError)):
        return f'the run failed: {exc}', 1
    if isinstance(exc, OSError):                  # a full disk, a folder one may not write to
        where = f'{exc.filename}: ' if exc.filename else ''
        full = exc.errno == errno.ENOSPC
        remedy = '; free some space or give an --out on another disk' if full else ''
        return f'{where}{exc.strerror or exc}{remedy}', 1
    if isinstance(exc, MemoryError):
        return 'out of memory (give a shorter --duration)', 1
    first = str(exc).splitlines()[0] if str(exc) else ''
    return f'internal error: {type(exc).__name__}: {first} (run with --debug for the traceback)', 1


if __name__ == '__main__':
    exit_process(main())
