"""Analysis of a 200 s run at 500 Hz (100k steps, 11 topics) from its bag: the wall time of
reading the bag and computing the metrics (target <= 3 s), and, apart, of rendering the figures.

The bag is written from an in-process run of the paper scenario through the same conversions as
the nodes (`airship_sil.bag.write_run_bag`). Figures go to benchmarks/results/analysis.json.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from results_file import write_results

from airship_controller.trajectory import make_trajectory
from airship_model.scenario import load_scenario
from airship_sil.bag import read_run, write_run_bag
from airship_sil.loop import run_scenario
from airship_sil.metrics import metrics_document
from airship_sil.report import write_figures


def main() -> None:
    scenario = load_scenario('paper')
    log = run_scenario(scenario, 'usmc')
    bag = Path(tempfile.mkdtemp(prefix='bench-analysis-')) / 'bag'
    start = time.perf_counter()
    write_run_bag(log, bag, {'scenario_source': 'paper', 'duration_s': scenario.duration_s,
                             'seed': scenario.seed, 'controller': 'usmc'})
    write_s = time.perf_counter() - start
    start = time.perf_counter()
    recorded = read_run(bag, make_trajectory(scenario.trajectory).observation_points)
    read_s = time.perf_counter() - start
    start = time.perf_counter()
    metrics_document(scenario, {'usmc': recorded}, scenario.load_vehicle())
    metrics_s = time.perf_counter() - start
    start = time.perf_counter()
    write_figures({'usmc': recorded}, scenario, scenario.load_vehicle(), bag.parent / 'figures')
    figures_s = time.perf_counter() - start
    write_results('analysis', {
        'steps': len(recorded['t']), 'messages': len(recorded['t']) * 11,
        'bag_size_MB': round(sum(p.stat().st_size for p in bag.iterdir()) / 1e6, 1),
        'write_bag_s': round(write_s, 2), 'read_bag_s': round(read_s, 2),
        'metrics_s': round(metrics_s, 3), 'analysis_without_figures_s': round(read_s + metrics_s, 2),
        'figures_s': round(figures_s, 2), 'target_analysis_s': 3.0})


if __name__ == '__main__':
    main()
