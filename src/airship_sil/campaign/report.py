"""The campaign report: success maps, the envelope edge, the worst runs (report.html, PNGs,
campaign.json).

For each pair of axes, a map per controller of the share of runs that hold in each cell (over
the other axes) and one of the worst value of the first success rule's metric there, each with
the difference of the last controller against the first; for a single axis, those along it.
Sampled axes are cut into `SAMPLE_BINS` equal bins of their range. The envelope edge: per
value of `envelope.per`, the largest value of `envelope.along` up to which every run holds.
The worst runs by the first success rule, each with its scenario file and the
`airship-sil run` command that flies it again through the graph (its report shades the spans
whose reference is infeasible).

Feasibility: a run's reference is *feasible with margin* when its worst margin over the whole
run is at least SPARE_MARGIN (no instant needs more than 80 % of an actuator's limit). The
report counts, per controller, the runs that hold among those and among the others, and maps
the share of time the reference is infeasible.
"""

from __future__ import annotations

import html
import itertools
import json
import math
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import yaml
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from airship_sil.campaign.engine import succeeded
from airship_sil.campaign.spec import Campaign
from airship_sil.campaign.store import AXIS_PREFIX, METRIC_PREFIX, STATUSES
from airship_sil.report import subplots
from airship_sil.rundir import strict_json

SAMPLE_BINS = 6
WORST_RUNS = 5
SPARE_MARGIN = 0.2
WORST_MARGIN = f'{METRIC_PREFIX}whole_run.feasibility.worst_margin'
INFEASIBLE_FRACTION = f'{METRIC_PREFIX}whole_run.feasibility.infeasible_fraction'


def _column(table: pa.Table, name: str) -> np.ndarray:
    return table.column(name).to_numpy(zero_copy_only=False)


@dataclass(frozen=True)
class Levels:
    """Each row's level (index) on an axis, and per level its label and its value (a grid
    axis's value; the upper edge of a sampled axis's bin)."""

    index: np.ndarray
    labels: list[str]
    values: list[Any]


def axis_levels(campaign: Campaign, table: pa.Table, path: str) -> Levels:
    """The levels of the axis `path`: a grid axis's values, or equal bins of a sampled axis's
    range."""
    values = _column(table, f'{AXIS_PREFIX}{path}')
    grid = campaign.spec.grid_values
    if path in grid:
        levels = list(grid[path])
        if all(isinstance(value, (int, float)) for value in levels):
            levels.sort()
        index = {value: i for i, value in enumerate(levels)}
        return Levels(np.array([index[value] for value in values], dtype=int),
                      [f'{v:g}' if isinstance(v, float) else str(v) for v in levels], levels)
    low, high = campaign.spec.samples.ranges[path]
    edges = np.linspace(low, high, SAMPLE_BINS + 1)
    return Levels(np.clip(np.digitize(values, edges) - 1, 0, SAMPLE_BINS - 1),
                  [f'{a:.3g} to {b:.3g}' for a, b in itertools.pairwise(edges)],
                  [float(b) for b in edges[1:]])


def _cells(values: np.ndarray, rows: np.ndarray, levels: tuple[np.ndarray, ...],
           shape: tuple[int, ...], reduce: str) -> np.ndarray:
    """Per cell of `levels`, the mean ('mean') or the largest ('max') of the finite `values` of
    `rows` (NaN where there is none)."""
    count, total = np.zeros(shape), np.zeros(shape) if reduce == 'mean' else np.full(shape, -np.inf)
    finite = rows & np.isfinite(values)
    cells = tuple(level[finite] for level in levels)
    np.add.at(count, cells, 1.0)
    (np.add if reduce == 'mean' else np.maximum).at(total, cells, values[finite])
    with np.errstate(invalid='ignore'):
        return np.where(count > 0, total / (np.maximum(count, 1.0) if reduce == 'mean' else 1.0),
                        np.nan)


def _share(held: np.ndarray, rows: np.ndarray, levels: tuple[np.ndarray, ...],
           shape: tuple[int, ...]) -> np.ndarray:
    """The share of runs that hold per cell of `levels` (NaN where there is none)."""
    return _cells(held.astype(float), rows, levels, shape, 'mean')


@dataclass(frozen=True)
class Quantity:
    """What a map shows per cell: the share of runs that hold, or the worst value of a metric."""

    name: str
    label: str
    values: np.ndarray
    reduce: str
    limits: tuple[float, float] | None
    colours: str
    higher_is_better: bool
    #: A logarithmic colour scale (errors span decades between holding and losing the track).
    log: bool = False


def maps(campaign: Campaign, table: pa.Table, quantity: Quantity, out: Path) -> list[Path]:
    """For every pair of axes a map of `quantity` per controller and the difference of the last
    controller against the first (PNG); for a single axis, `quantity` along it."""
    controllers = list(campaign.spec.controllers)
    kinds = _column(table, 'controller')
    levels = {path: axis_levels(campaign, table, path) for path in campaign.axes}
    axes = [path for path in campaign.axes if len(levels[path].labels) > 1]
    figures = []
    if len(axes) == 1:
        (path,) = axes
        level, labels = levels[path].index, levels[path].labels
        figure, axis = subplots(figsize=(7, 4))
        for kind in controllers:
            axis.plot(range(len(labels)), _cells(quantity.values, kinds == kind, (level,),
                                                 (len(labels),), quantity.reduce),
                      'o-', label=kind.upper())
        axis.set(xticks=range(len(labels)), xlabel=path, ylabel=quantity.label)
        axis.set_xticklabels(labels, rotation=45)
        axis.legend()
        figures.append(_save(figure, out / f'{quantity.name}-{_slug(path)}.png'))
    for first, second in itertools.combinations(axes, 2):
        shape = (len(levels[first].labels), len(levels[second].labels))
        cells = (levels[first].index, levels[second].index)
        per_kind = {kind: _cells(quantity.values, kinds == kind, cells, shape, quantity.reduce)
                    for kind in controllers}
        panels = [(kind.upper(), values, False) for kind, values in per_kind.items()]
        if len(controllers) > 1:
            panels.append((f'{controllers[-1].upper()} - {controllers[0].upper()}',
                           per_kind[controllers[-1]] - per_kind[controllers[0]], True))
        figure, plots = subplots(1, len(panels), figsize=(4.2 * len(panels), 4.0),
                                     squeeze=False, constrained_layout=True)
        finite = np.concatenate([v[np.isfinite(v)] for v in per_kind.values()])
        low, high = quantity.limits or ((float(np.min(finite)), float(np.max(finite)))
                                        if finite.size else (0.0, 1.0))
        log = quantity.log and low > 0
        spread = max(abs(low), abs(high))
        for axis, (title, values, difference) in zip(plots[0], panels):
            if difference:
                scale = {'vmin': -spread, 'vmax': spread,
                         'cmap': 'RdBu' if quantity.higher_is_better else 'RdBu_r'}
            elif log:
                scale = {'norm': LogNorm(low, high), 'cmap': quantity.colours}
            else:
                scale = {'vmin': low, 'vmax': high, 'cmap': quantity.colours}
            image = axis.imshow(values, origin='lower', aspect='auto', **scale)
            for (i, j), value in np.ndenumerate(values):
                if math.isfinite(value):
                    axis.text(j, i, f'{value:.3g}', ha='center', va='center', fontsize=6.5)
            axis.set(title=title, xlabel=second, ylabel=first,
                     xticks=range(shape[1]), yticks=range(shape[0]))
            axis.set_xticklabels(levels[second].labels, rotation=45, fontsize=7)
            axis.set_yticklabels(levels[first].labels, fontsize=7)
            label = f'difference of {quantity.label}' if difference else quantity.label
            figure.colorbar(image, ax=axis, shrink=0.8, label=label)
        figures.append(_save(figure, out / f'{quantity.name}-{_slug(first)}-{_slug(second)}.png'))
    return figures


def quantities(campaign: Campaign, table: pa.Table, held: np.ndarray) -> list[Quantity]:
    """What the maps show: the share of runs that hold, and the worst value of the metric of the
    first success rule (the largest for an `at_most` rule, else the smallest)."""
    rule = campaign.spec.success[0]
    metric = _column(table, f'{METRIC_PREFIX}{rule.metric}').astype(float)
    sign = 1.0 if rule.at_most is not None else -1.0
    return [Quantity('success', 'share of runs that hold', held.astype(float), 'mean',
                     (0.0, 1.0), 'RdYlGn', higher_is_better=True),
            Quantity('worst', f'worst {rule.metric}' + ('' if sign > 0 else ' (negated)'),
                     sign * metric, 'max', None, 'viridis_r', higher_is_better=False,
                     log=sign > 0),
            Quantity('infeasible', 'share of the time the reference is infeasible',
                     _column(table, INFEASIBLE_FRACTION).astype(float), 'mean', (0.0, 1.0),
                     'Reds', higher_is_better=False)]


def feasibility_summary(campaign: Campaign, table: pa.Table, held: np.ndarray
                        ) -> dict[str, Any]:
    """Per controller: the runs whose reference is feasible with margin (module docstring), how
    many of them hold and their worst value of the first rule's metric; the same for the rest."""
    rule = campaign.spec.success[0]
    metric = _column(table, f'{METRIC_PREFIX}{rule.metric}').astype(float)
    margin = _column(table, WORST_MARGIN).astype(float)
    kinds = _column(table, 'controller')
    spare = np.nan_to_num(margin, nan=-np.inf) >= SPARE_MARGIN
    summary: dict[str, Any] = {'spare_margin': SPARE_MARGIN, 'metric': rule.metric}
    for kind in campaign.spec.controllers:
        summary[kind] = {}
        for name, group in (('feasible_with_margin', spare), ('others', ~spare)):
            rows = (kinds == kind) & group
            values = metric[rows][np.isfinite(metric[rows])]
            summary[kind][name] = {'runs': int(rows.sum()), 'held': int(np.sum(rows & held)),
                                   'worst': float(values.max() if rule.at_most is not None
                                                  else values.min()) if values.size else None}
    return summary


def envelope_edges(campaign: Campaign, table: pa.Table, held: np.ndarray) -> dict[str, Any]:
    """Per controller, per value of `per` (or 'all'): the largest value of `along` up to which
    every run holds (None if it fails at the smallest)."""
    envelope = campaign.spec.envelope
    if envelope is None:
        return {}
    along = axis_levels(campaign, table, envelope.along)
    per = (axis_levels(campaign, table, envelope.per) if envelope.per is not None
           else Levels(np.zeros(len(table), dtype=int), ['all'], ['all']))
    kinds = _column(table, 'controller')
    edges: dict[str, Any] = {}
    for kind in campaign.spec.controllers:
        share = _share(held, kinds == kind, (per.index, along.index),
                       (len(per.labels), len(along.labels)))
        edges[kind] = {}
        for i, label in enumerate(per.labels):
            edge = None
            for j, value in enumerate(share[i]):
                if value != 1.0:              # a cell that fails, or has no run, ends the edge
                    break
                edge = along.values[j]
            edges[kind][label] = edge
    return {'along': envelope.along, 'per': envelope.per, 'edges': edges}


def envelope_figure(edges: dict[str, Any], out: Path) -> Path | None:
    """The edge per controller against `per` (PNG)."""
    if not edges:
        return None
    figure, axis = subplots(figsize=(7, 4))
    for kind, by_per in edges['edges'].items():
        labels = list(by_per)
        values = np.array([np.nan if v is None else v for v in by_per.values()], dtype=float)
        line, = axis.plot(range(len(labels)), values, 'o-', label=kind.upper())
        none = np.flatnonzero(np.isnan(values))              # fails at the smallest value
        axis.plot(none, np.zeros(len(none)), 'x', color=line.get_color(), markersize=9)
        axis.set_xticks(range(len(labels)))
        axis.set_xticklabels(labels)
    axis.set(xlabel=edges['per'] or '', ylabel=f'largest {edges["along"]} that holds',
             title='x: fails at the smallest value', ylim=(-0.1, None))
    axis.legend()
    return _save(figure, out / 'envelope.png')


def worst_runs(campaign: Campaign, table: pa.Table, out: Path,
               command_flags: list[str]) -> dict[str, list[dict[str, Any]]]:
    """Per controller the `WORST_RUNS` runs furthest from the first success rule (those that did
    not finish first); each gets its scenario file in `out`/cases and its command."""
    rule = campaign.spec.success[0]
    metric = _column(table, f'{METRIC_PREFIX}{rule.metric}').astype(float)
    badness = metric if rule.at_most is not None else -metric
    status, kinds = _column(table, 'status'), _column(table, 'controller')
    badness = np.where((status == 'ok') & np.isfinite(badness), badness, np.inf)
    worst: dict[str, list[dict[str, Any]]] = {}
    for kind in campaign.spec.controllers:
        rows = np.flatnonzero(kinds == kind)
        rows = rows[np.argsort(-badness[rows], kind='stable')][:WORST_RUNS]
        worst[kind] = []
        for row in rows:
            record = {name: table.column(name)[row].as_py() for name in
                      ('key', 'case', 'status', 'error')}
            scenario_file = (out / 'cases' / f'{record["key"]}.yaml').resolve()
            scenario_file.parent.mkdir(exist_ok=True)
            scenario = json.loads(table.column('scenario')[row].as_py())
            scenario_file.write_text(
                f'# Case {record["case"]} of campaign {campaign.spec.name} ({kind.upper()}).\n'
                + yaml.safe_dump(scenario, sort_keys=False))
            record |= {
                'values': {path: table.column(f'{AXIS_PREFIX}{path}')[row].as_py()
                           for path in campaign.axes},
                rule.metric: metric[row] if math.isfinite(metric[row]) else None,
                **{name: _finite_or_none(table.column(column)[row].as_py()) for name, column in
                   (('worst_margin', WORST_MARGIN), ('infeasible_fraction', INFEASIBLE_FRACTION))},
                'command': shlex.join(['airship-sil', 'run', '--scenario', str(scenario_file),
                                       '--controller', kind, *command_flags])}
            worst[kind].append(record)
    return worst


def _finite_or_none(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


def _slug(path: str) -> str:
    return path.replace('.', '_')


def _save(figure: Figure, path: Path) -> Path:
    figure.savefig(path, dpi=110)
    return path


def campaign_summary(campaign: Campaign, table: pa.Table, held: np.ndarray) -> dict[str, Any]:
    """Counts per status and the share of runs that hold, per controller."""
    kinds, status = _column(table, 'controller'), _column(table, 'status')
    summary = {}
    for kind in campaign.spec.controllers:
        mine = kinds == kind
        summary[kind] = {'runs': int(mine.sum()),
                         **{name: int(np.sum(mine & (status == name))) for name in STATUSES},
                         'held': int(np.sum(mine & held)),
                         'share_held': float(np.mean(held[mine])) if mine.any() else math.nan}
    return summary


def write_campaign_report(campaign: Campaign, table: pa.Table, out: Path,
                          command_flags: list[str], engine: dict[str, Any]
                          ) -> tuple[Path, dict[str, Any]]:
    """report.html, its PNGs and campaign.json of the stored rows `table` in `out`; the
    report's path and the document of campaign.json."""
    rows = table.to_pylist()
    held = np.array([succeeded(row, campaign.spec.success) for row in rows], dtype=bool)
    figures = [path for quantity in quantities(campaign, table, held)
               for path in maps(campaign, table, quantity, out)]
    edges = envelope_edges(campaign, table, held)
    envelope = envelope_figure(edges, out)
    worst = worst_runs(campaign, table, out, command_flags)
    summary = campaign_summary(campaign, table, held)
    document = {'campaign': campaign.spec.name, 'source': str(campaign.source),
                'success': [rule.describe() for rule in campaign.spec.success],
                'axes': campaign.axes, 'runs': len(campaign.cases), 'stored': len(rows),
                'controllers': summary, 'feasibility': feasibility_summary(campaign, table, held),
                'envelope': edges, 'worst': worst, 'engine': engine}
    (out / 'campaign.json').write_text(
        json.dumps(strict_json(document), indent=2, allow_nan=False) + '\n')
    path = out / 'report.html'
    path.write_text(_html(campaign, document, figures + ([envelope] if envelope else [])))
    return path, document


def _html(campaign: Campaign, document: dict[str, Any], figures: list[Path]) -> str:
    esc = html.escape
    parts = [f'<!doctype html><meta charset="utf-8"><title>{esc(campaign.spec.name)}</title>',
             ('<style>body{font-family:sans-serif;max-width:1300px;margin:auto}'
              'table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 6px}'
              'code{font-size:85%}</style>'),
             f'<h1>Campaign {esc(campaign.spec.name)}</h1><p>{esc(campaign.spec.description)}</p>',
             (f'<p>{document["stored"]} of {document["runs"]} runs stored; a run holds when it '
              f'was flown to the end and {esc(" and ".join(document["success"]))}.</p>'),
             '<h2>Runs per controller</h2><table><tr><th>controller</th><th>runs</th>'
             + ''.join(f'<th>{s}</th>' for s in STATUSES) + '<th>hold</th></tr>']
    for kind, counts in document['controllers'].items():
        parts.append(f'<tr><td>{kind.upper()}</td><td>{counts["runs"]}</td>'
                     + ''.join(f'<td>{counts[s]}</td>' for s in STATUSES)
                     + f'<td>{counts["held"]} ({counts["share_held"]:.0%})</td></tr>')
    parts.append('</table>')
    feasibility = document['feasibility']
    parts.append(f'<h2>Feasibility</h2><p>A reference is feasible with margin when no instant of '
                 f'the run needs more than {1 - feasibility["spare_margin"]:.0%} of an actuator\'s '
                 'limit (worst margin at least '
                 f'{feasibility["spare_margin"]:g}); the others need more, or more than the '
                 'actuators have, somewhere.</p><table><tr><th>controller</th><th>reference</th>'
                 f'<th>runs</th><th>hold</th><th>worst {esc(feasibility["metric"])}</th></tr>')
    for kind in campaign.spec.controllers:
        for group, counts in feasibility[kind].items():
            worst_value = 'none' if counts['worst'] is None else f'{counts["worst"]:.3g}'
            parts.append(f'<tr><td>{kind.upper()}</td><td>{group.replace("_", " ")}</td>'
                         f'<td>{counts["runs"]}</td><td>{counts["held"]}</td>'
                         f'<td>{worst_value}</td></tr>')
    parts.append('</table>')
    edges = document['envelope']
    if edges:
        parts.append(f'<h2>Envelope edge: the largest {esc(edges["along"])} up to which every '
                     f'run holds, per {esc(edges["per"] or "campaign")}</h2><table><tr><th></th>'
                     + ''.join(f'<th>{esc(label)}</th>'
                               for label in next(iter(edges['edges'].values())))
                     + '</tr>')
        for kind, by_per in edges['edges'].items():
            parts.append(f'<tr><td>{kind.upper()}</td>' + ''.join(
                f'<td>{"none" if v is None else esc(f"{v:g}")}</td>' for v in by_per.values())
                + '</tr>')
        parts.append('</table>')
    parts.append('<h2>Success maps</h2>')
    parts += [f'<p><img src="{esc(figure.name)}" alt="{esc(figure.stem)}"></p>'
              for figure in figures]
    rule = campaign.spec.success[0]
    parts.append(f'<h2>Worst runs by {esc(rule.metric)}</h2><p>Each command flies the run again '
                 'through the graph and records its bag (add <code>--in-process</code> for the '
                 'loop without ROS).</p><table><tr><th>controller</th><th>case</th><th>values</th>'
                 f'<th>{esc(rule.metric)}</th><th>reference infeasible</th><th>worst margin</th>'
                 '<th>status</th><th>command</th></tr>')
    for kind, runs in document['worst'].items():
        for run in runs:
            value = run[rule.metric]
            shown = f'{value:.3g}' if value is not None else esc(run['error'] or 'not computed')
            values = ', '.join(f'{esc(k)}={v:g}' if isinstance(v, float) else
                               f'{esc(k)}={esc(str(v))}' for k, v in run['values'].items())
            parts.append(f'<tr><td>{kind.upper()}</td><td>{run["case"]}</td><td>{values}</td>'
                         f'<td>{shown}</td><td>{_shown(run["infeasible_fraction"], ".0%")}</td>'
                         f'<td>{_shown(run["worst_margin"], ".2f")}</td>'
                         f'<td>{esc(run["status"])}</td>'
                         f'<td><code>{esc(run["command"])}</code></td></tr>')
    parts.append('</table>')
    return '\n'.join(parts) + '\n'


def _shown(value: float | None, style: str) -> str:
    return 'n/a' if value is None else format(value, style)


__all__ = ['envelope_edges', 'maps', 'worst_runs', 'write_campaign_report']
