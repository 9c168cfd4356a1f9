"""`airship-sil analyse BAG...`: metrics, figures and the HTML report of recorded runs.

Each bag carries its scenario (source, duration, seed) and controller kind in its metadata
(written by the runner through the recorder), so a bag alone is enough to analyse it.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from airship_controller.trajectory import make_trajectory
from airship_model.config import ConfigError
from airship_model.scenario import Scenario, load_scenario
from airship_sil.bag import BagError, bag_mcap_files, bag_metadata, read_run
from airship_sil.chunks import MCAP_MAGIC
from airship_sil.metrics import metrics_document
from airship_sil.recover import recover
from airship_sil.report import write_figures, write_report
from airship_sil.rundir import write_metrics
from airship_sil.runlog import RunLog


@dataclass
class Analysis:
    """What `analyse` wrote, and what it had to say about the bags."""

    document: dict
    metrics: Path
    report: Path
    figures: dict[str, Path]
    notes: list[str]


def bag_scenario(bag: Path, directory: Path) -> tuple[Scenario, Path]:
    """The scenario a bag was flown with, and the file it is now in: the resolved scenario and
    vehicle (and waypoints) the bag carries, written into `directory` (`scenario.yaml`,
    `vehicle.yaml`), so that neither a moved nor an edited scenario file matters. Bags
    recorded before they carried it are loaded from the path they name."""
    run = bag_metadata(bag)
    if 'resolved_scenario' in run:
        try:
            data = dict(run['resolved_scenario'])
            directory.mkdir(parents=True, exist_ok=True)
            (directory / 'vehicle.yaml').write_text(run['vehicle_yaml'])
            data['vehicle'] = 'vehicle.yaml'
            if 'waypoints_csv' in run:
                (directory / 'waypoints.csv').write_text(run['waypoints_csv'])
                data['trajectory'] = {**data['trajectory'], 'file': 'waypoints.csv'}
            # As a file it must hold its events; the time flown is the bag's duration_s.
            events_end = max((event['end_s'] for event in data.get('disturbances', [])),
                             default=0.0)
            data['duration_s'] = max(float(data['duration_s']), float(events_end))
            path = directory / 'scenario.yaml'
            path.write_text(f'# The scenario the bag {bag} carries; the run flew '
                            f'{run["duration_s"]} s of it.\n'
                            + yaml.safe_dump(data, sort_keys=False))
            return load_scenario(path, duration_s=run['duration_s'], seed=run['seed']), path
        except (ConfigError, KeyError, TypeError, AttributeError) as exc:
            raise BagError(f'{bag}: the scenario it carries cannot be loaded: {exc}') from None
    if 'scenario_source' not in run:
        raise BagError(f'{bag}: its metadata does not say which scenario was flown '
                       '(not recorded by airship-sil run?)')
    try:
        scenario = load_scenario(run['scenario_source'], duration_s=run['duration_s'],
                                 seed=run['seed'])
    except (ConfigError, KeyError, TypeError) as exc:
        raise BagError(f'{bag}: the scenario it was recorded with cannot be loaded: '
                       f'{exc}') from None
    return scenario, Path(run['scenario_source'])


def write_analysis(scenario: Scenario, runs: dict[str, RunLog], out: Path,
                   notes: list[str] | None = None) -> Analysis:
    """metrics.json, the figures and report.html of `runs` (controller kind -> log) in `out`."""
    notes = list(notes or [])
    for kind, log in runs.items():
        lost = {topic: count for topic, count in log.extra.get('missing_steps', {}).items()
                if count}
        if lost:
            notes.append(f'{kind}: steps missing per topic (their signals are NaN): '
                         f'{json.dumps(lost)}')
    vehicle = scenario.load_vehicle()
    metrics = metrics_document(scenario, runs, vehicle)
    out.mkdir(parents=True, exist_ok=True)
    metrics_path = write_metrics(out, metrics)
    figures = write_figures(runs, scenario, vehicle, out / 'figures')
    report = write_report(metrics, figures, out, notes)
    return Analysis(metrics, metrics_path, report, figures, notes)


def readable(bag: Path, out: Path, notes: list[str]) -> Path:
    """`bag` itself, or, if it was never closed or is corrupt, the bag recovered from what its
    MCAP file still holds (noted, with how much was found)."""
    bag = Path(bag)
    files = bag_mcap_files(bag)
    closed = (bag / 'metadata.yaml').is_file()
    if closed and _ends_with_magic(files[0]):
        return bag
    target = out / 'recovered' / bag.parent.name / bag.name
    if target.exists():
        shutil.rmtree(target)
    recovery = recover(bag, target)
    why = 'its MCAP file is cut short' if closed else 'no metadata.yaml (recorder killed?)'
    notes.append(f'{bag}: {why}; recovered {recovery.total} messages, the stream ended with '
                 f'{recovery.ended_by}; steps after it are lost')
    return target


def _ends_with_magic(path: Path) -> bool:
    """Whether an MCAP file ends with its closing magic (it was written to the end)."""
    with path.open('rb') as stream:
        size = stream.seek(0, 2)
        if size < 16:
            return False
        stream.seek(size - 8)
        return stream.read(8) == MCAP_MAGIC


def _shortfall(t: np.ndarray, scenario: Scenario) -> str | None:
    """What a simulated run's steps (sim times t, s) lack of the scenario: where the recording
    ends early (a run stopped, or its end lost) and how many steps are missing before that
    end; None when every step is there."""
    expected = round(scenario.duration_s / scenario.step_s)
    if len(t) >= expected:
        return None
    parts = [f'{len(t)} of {expected} steps']
    recorded_steps = round(t[-1] / scenario.step_s) + 1
    if recorded_steps < expected:
        parts.append(f'the recording ends at {recorded_steps * scenario.step_s:.3f} s of the '
                     f"scenario's {scenario.duration_s:g} s")
    if len(t) < recorded_steps:
        parts.append(f'{recorded_steps - len(t)} steps missing before that')
    return '; '.join(parts)


def analyse(bags: list[Path], out: Path) -> Analysis:
    """Read `bags` (one run per controller, same scenario) and write their analysis to `out`."""
    if not bags:
        raise BagError('no bag given')
    notes: list[str] = []
    bags = [readable(bag, out, notes) for bag in bags]
    scenario, _ = bag_scenario(bags[0], out / 'flown')
    observation_points = make_trajectory(scenario.trajectory).observation_points
    runs: dict[str, RunLog] = {}
    for bag in bags:
        log = read_run(bag, observation_points)
        if log.controller in runs:
            raise BagError(f'{bag}: a second run of controller {log.controller}')
        notes.extend(f'{bag}: {damage}' for damage in log.extra.get('damaged_chunks', []))
        notes.extend(f'{bag}: {topic}: {count} messages of another layout skipped (another frame '
                     'id, say; the nodes reject them too)'
                     for topic, count in log.extra.get('other_layout', {}).items())
        if log.tracked_from == 'estimate':            # a real flight: its own time, no events
            flown_s = float(log['t'][-1, 0]) + scenario.step_s if len(log['t']) else scenario.step_s
            scenario = dataclasses.replace(scenario, duration_s=flown_s, disturbances=())
            notes.append(f'{bag}: a real flight (no truth): tracking errors are the '
                         "observer's estimate against the reference; no lumped-uncertainty error")
        if log.tracked_from == 'truth':
            shortfall = _shortfall(log['t'][:, 0], scenario)
            if shortfall:
                notes.append(f'{bag}: {shortfall}')
        runs[log.controller] = log
    return write_analysis(scenario, runs, out, notes)
