"""Lockstep steps per second of the node graph, against the null ring (the same runtime and
topology with identity steps), all measured in one run; then the real-time mode over 60 s, four
processes and the recorder. Everything twice: at the runner's real-time priority (SCHED_FIFO)
and with the default scheduler. At the runner's priority also the composed graph (its recorder
composed in) in real time, as `airship-sil run --realtime` flies it.

The lockstep setups are measured in rounds, each round every setup once in turn, so that a
stall of this noisy machine falls on one measurement of one round: the figures are the medians
over the rounds (each round's values kept beside them), the ratio to the null ring the median
of the rounds' ratios. The recorded 4-process runs also give each node's own step time, from
its last /diagnostics period (medians over the rounds).

Figures go to benchmarks/results/graph.json.
`python benchmarks/bench_graph.py [--steps N] [--rounds N] [--realtime-s S]`.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from results_file import write_results

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_msgs import contract
from airship_sil.bag import read_run
from airship_sil.graph import (
    RT_PRIORITY,
    Graph,
    GraphError,
    graph_environment,
    graph_parameters,
    parameter_file,
)

RING = Path(__file__).with_name('null_ring.py')
#: The nodes whose step times the recorded 4-process runs report.
NODES = ('simulator', 'observer', 'controller', 'trajectory_generator')
DOMAIN_BASE = 180 + os.getpid() % 10 * 4


def ring_steps_per_s(steps: int, composed: bool, domain_id: int, rt_priority: int) -> float:
    """Steps per second of the null ring (four processes, or one)."""
    environment = graph_environment(domain_id, rt_priority)
    roles = (['composed'] if composed
             else ['observer', 'controller', 'trajectory_generator', 'simulator'])
    processes = {role: subprocess.Popen([sys.executable, str(RING), role, str(steps)],
                                        env=environment, stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, text=True)
                 for role in roles}
    try:
        output, _ = processes[roles[-1]].communicate(timeout=600)
    finally:
        for process in processes.values():
            process.terminate()
            process.wait(timeout=10)
    return float(re.search(r'steps_per_s=([\d.]+)', output).group(1))


def graph_run(directory: Path, steps: int, *, compose: bool, record: bool, realtime: bool,
              domain_id: int, rt_priority: int) -> tuple[float, Path]:
    """Steps per second of the paper scenario's first `steps` steps through the real graph."""
    scenario = load_scenario('paper', duration_s=steps * 0.002)
    parameters = graph_parameters('paper', scenario, load_observer_config(),
                                  load_controller_config(kind='usmc'), directory / 'bag',
                                  realtime=realtime, record=record)
    directory.mkdir(parents=True)
    graph = Graph(directory, parameter_file(directory / 'ros_parameters.yaml', parameters),
                  domain_id, compose=compose, record=record, rt_priority=rt_priority)
    graph.run(timeout_s=900)
    log = (directory / 'logs' / ('loop.log' if compose else 'simulator.log')).read_text()
    seconds = float(re.search(r'done: \d+ steps in ([\d.]+) s', log).group(1))
    return steps / seconds, directory / 'bag'


def step_times_us(bag: Path) -> dict[str, float | None]:
    """Each node's mean step time (us) over its last /diagnostics period in a recorded run, and
    the observer's prediction ahead (`observer_prepare`); None where a run too short to have
    reported after its first step has none."""
    diagnostics = read_run(bag, {}).extra['diagnostics']
    statuses = {name: diagnostics[f'{contract.NAMESPACE}/{name}'] for name in NODES}
    figures = {name: status.get('step_time_mean_us') for name, status in statuses.items()}
    figures['observer_prepare'] = statuses['observer'].get('prepare_time_mean_us')
    return {name: None if value is None else float(value) for name, value in figures.items()}


def measure(root: Path, steps: int, domain: int, rt_priority: int, round_index: int
            ) -> tuple[dict[str, float], dict[str, float | None]]:
    """Steps per second of each lockstep setup at `rt_priority`, one measurement each, and the
    nodes' step times (us) in the recorded 4-process graph."""
    rates: dict[str, float] = {}
    rates['null_ring_multi_process'] = ring_steps_per_s(steps, False, domain, rt_priority)
    rates['null_ring_composed'] = ring_steps_per_s(steps, True, domain, rt_priority)
    step_times: dict[str, float | None] = {}
    for name, compose, record in (('graph_multi_process', False, False),
                                  ('graph_composed', True, False),
                                  ('graph_multi_process_recorded', False, True),
                                  ('graph_composed_recorded', True, True)):
        rates[name], bag = graph_run(root / f'{name}-{rt_priority}-{round_index}', steps,
                                     compose=compose, record=record, realtime=False,
                                     domain_id=domain, rt_priority=rt_priority)
        if record and not compose:
            step_times = step_times_us(bag)
    return rates, step_times


def lockstep_figures(root: Path, steps: int, rounds: int, domain: int, rt_priority: int
                     ) -> dict[str, object]:
    """The medians over `rounds` rounds of `measure`, each round's rates, the ratio of the
    4-process graph to the null ring (median of the rounds'), the real-time factors and the
    nodes' step times in the recorded 4-process graph (medians)."""
    measured, step_times = zip(*(measure(root, steps, domain, rt_priority, k)
                                 for k in range(rounds)))
    names = list(measured[0])
    medians = {name: statistics.median(rates[name] for rates in measured) for name in names}
    ratios = [rates['graph_multi_process'] / rates['null_ring_multi_process'] for rates in measured]
    return {'lockstep_steps_per_s': medians,
            'lockstep_steps_per_s_rounds': {name: [rates[name] for rates in measured]
                                            for name in names},
            'multi_process_over_null_ring': statistics.median(ratios),
            'multi_process_over_null_ring_rounds': ratios,
            'real_time_factor': {name: rate * 0.002 for name, rate in medians.items()},
            'multi_process_recorded_step_time_us': {
                name: median_or_none([times[name] for times in step_times])
                for name in step_times[0]}}


def median_or_none(values: list[float | None]) -> float | None:
    """The median of the values that are not None (None if none is)."""
    known = [value for value in values if value is not None]
    return statistics.median(known) if known else None


def realtime_figures(root: Path, realtime_s: float, domain: int, rt_priority: int,
                     compose: bool = False) -> dict[str, object]:
    """Missed deadlines and command latency of `realtime_s` in real time, recorded, 4 processes
    (or composed), from the source's last log line; whether the bag was closed."""
    directory = root / f'realtime-{rt_priority}{"-composed" * compose}'
    _, bag = graph_run(directory, round(realtime_s / 0.002), compose=compose, record=True,
                       realtime=True, domain_id=domain, rt_priority=rt_priority)
    log = (directory / 'logs' / ('loop.log' if compose else 'simulator.log')).read_text()
    done = re.search(r'done: (\d+) steps in ([\d.]+) s; missed deadlines (\d+) of (\d+), command '
                     r'latency p50 / p99 / max ([\d.]+) / ([\d.]+) / ([\d.]+) ms', log)
    missed, deadlines = int(done.group(3)), int(done.group(4))
    return {'duration_s': realtime_s, 'steps': int(done.group(1)), 'deadlines': deadlines,
            'missed_deadline_fraction': missed / deadlines,
            'command_latency_ms': dict(zip(('p50', 'p99', 'max'), map(float, done.groups()[4:]))),
            'wall_time_s': float(done.group(2)),
            'bag_closed': (bag / 'metadata.yaml').exists()}


def realtime_or_failure(root: Path, realtime_s: float, domain: int, rt_priority: int,
                        compose: bool = False) -> dict[str, object]:
    """`realtime_figures`, or why the run failed: on a machine too slow for the loop at 500 Hz
    a source at SCHED_FIFO stops itself as overloaded (`airship_runtime.deadlines`)."""
    try:
        return realtime_figures(root, realtime_s, domain, rt_priority, compose)
    except GraphError as exc:
        return {'duration_s': realtime_s, 'failed': str(exc)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--steps', type=int, default=5000, help='lockstep steps per measurement')
    parser.add_argument('--rounds', type=int, default=3, help='lockstep rounds (medians reported)')
    parser.add_argument('--realtime-s', type=float, default=60.0,
                        help='length of the real-time run')
    args = parser.parse_args()
    if args.steps < 1 or args.rounds < 1 or not 0.0 < args.realtime_s <= 3600.0:
        parser.error('--steps and --rounds must be at least 1, --realtime-s in (0, 3600]')
    root = Path(tempfile.mkdtemp(prefix='bench-graph-'))
    domain = DOMAIN_BASE
    schedulers = {f'SCHED_FIFO {RT_PRIORITY}': RT_PRIORITY, 'SCHED_OTHER': 0}
    figures: dict[str, object] = {'steps': args.steps, 'rounds': args.rounds, 'schedulers': {}}
    for label, rt_priority in schedulers.items():          # the runner's default first
        figures['schedulers'][label] = {
            **lockstep_figures(root, args.steps, args.rounds, domain, rt_priority),
            'realtime': realtime_or_failure(root, args.realtime_s, domain, rt_priority)}
        if rt_priority:
            figures['schedulers'][label]['realtime_composed'] = realtime_or_failure(
                root, args.realtime_s, domain, rt_priority, compose=True)
    fifo, other = (figures['schedulers'][label]['lockstep_steps_per_s'] for label in schedulers)
    figures['fifo_over_other'] = {name: fifo[name] / other[name] for name in fifo}
    figures['targets'] = {  # issue 8, at the runner's default
        'multi_process_over_null_ring': '>= 0.70',
        'real_time_factor': {'graph_multi_process': '>= 2.0',
                             'graph_multi_process_recorded': '>= 1.5',
                             'graph_composed_recorded': '>= 5.0'},
        'realtime': {'missed_deadline_fraction': '<= 0.01',
                     'command_latency_ms': {'p50': '<= 1', 'p99': '<= 5'}}}
    write_results('graph', figures)


if __name__ == '__main__':
    main()
