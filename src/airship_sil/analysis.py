"""`airship-sil analyse BAG...`: metrics, figures and the HTML report of recorded runs.

Each bag carries its scenario (source, duration, seed) and controller kind in its metadata
(written by the runner through the recorder), so a bag alone is enough to analyse it.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

from airship_controller.trajectory import make_trajectory
from airship_model.config import ConfigError
from airship_model.scenario import Scenario, load_scenario
from airship_sil.bag import BagError, bag_metadata, read_run
from airship_sil.loop import RunLog
from airship_sil.metrics import metrics_document
from airship_sil.recover import recover
from airship_sil.report import write_figures, write_report
from airship_sil.rundir import write_metrics


@dataclass
class Analysis:
    """What `analyse` wrote, and what it had to say about the bags."""

    document: dict
    metrics: Path
    report: Path
    figures: dict[str, Path]
    notes: list[str]


def bag_scenario(bag: Path) -> Scenario:
    """The scenario a bag was recorded with, from its metadata."""
    run = bag_metadata(bag)
    if 'scenario_source' not in run:
        raise BagError(f'{bag}: its metadata does not say which scenario was flown '
                       '(not recorded by airship-sil run?)')
    try:
        return load_scenario(run['scenario_source'], duration_s=run['duration_s'], seed=run['seed'])
    except ConfigError as exc:
        raise BagError(f'{bag}: the scenario it was recorded with cannot be loaded: {exc}') from None


def write_analysis(scenario: Scenario, runs: dict[str, RunLog], out: Path,
                   notes: list[str] | None = None) -> Analysis:
    """metrics.json, the figures and report.html of `runs` (controller kind -> log) in `out`."""
    notes = list(notes or [])
    for kind, log in runs.items():
        lost = {topic: count for topic, count in log.extra.get('missing_steps', {}).items() if count}
        if lost:
            notes.append(f'{kind}: steps missing per topic (their signals are NaN): {json.dumps(lost)}')
    vehicle = scenario.load_vehicle()
    metrics = metrics_document(scenario, runs, vehicle)
    out.mkdir(parents=True, exist_ok=True)
    metrics_path = write_metrics(out, metrics)
    figures = write_figures(runs, scenario, vehicle, out / 'figures')
    return Analysis(metrics, metrics_path, write_report(metrics, figures, out, notes), figures, notes)


def readable(bag: Path, out: Path, notes: list[str]) -> Path:
    """`bag` itself, or, if it was never closed or is corrupt, the bag recovered from what its
    MCAP file still holds (noted, with how much was found)."""
    bag = Path(bag)
    if not bag.is_dir():
        raise BagError(f'{bag}: no such bag directory')
    if (bag / 'metadata.yaml').is_file():
        return bag
    if not any(bag.glob('*.mcap')):
        raise BagError(f'{bag}: not a bag (no metadata.yaml and no .mcap file)')
    target = out / 'recovered' / bag.parent.name / bag.name
    if target.exists():
        shutil.rmtree(target)
    recovery = recover(bag, target)
    notes.append(f'{bag}: no metadata.yaml (recorder killed?); recovered {recovery.total} '
                 f'messages, the stream ended with {recovery.ended_by}; steps after it are lost')
    return target


def analyse(bags: list[Path], out: Path) -> Analysis:
    """Read `bags` (one run per controller, same scenario) and write their analysis to `out`."""
    if not bags:
        raise BagError('no bag given')
    notes: list[str] = []
    bags = [readable(bag, out, notes) for bag in bags]
    scenario = bag_scenario(bags[0])
    observation_points = make_trajectory(scenario.trajectory).observation_points
    runs: dict[str, RunLog] = {}
    for bag in bags:
        log = read_run(bag, observation_points)
        if log.controller in runs:
            raise BagError(f'{bag}: a second run of controller {log.controller}')
        steps = len(log['t'])
        expected = round(scenario.duration_s / scenario.step_s)
        if steps < expected:
            notes.append(f'{bag}: {steps} of {expected} steps ({100 * (1 - steps / expected):.1f} % lost)')
        runs[log.controller] = log
    return write_analysis(scenario, runs, out, notes)
