"""Figures and the self-contained HTML report of a run (one RunLog per controller).

Figures follow the paper's: the horizontal track with the observation points and the
disturbance windows (Fig. 17), actuator commands against their limits (Fig. 18), estimated
against true lumped uncertainty (Fig. 19), sliding surfaces (Fig. 20), plus position and
heading error over time. Plots are in ENU-style axes (east right, north up), errors in metres.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from airship_model.scenario import Scenario
from airship_model.vehicle import ACTUATOR_NAMES, Vehicle
from airship_sil.metrics import feasibility, tracking_errors
from airship_sil.runlog import RunLog

COLOURS = {'smc': 'tab:red', 'usmc': 'tab:blue'}
AXES_D = ('X (N)', 'Y (N)', 'Z (N)', 'K (N m)', 'M (N m)', 'N (N m)')
AXES_DOF = ('x', 'y', 'z', 'phi', 'theta', 'psi')
#: A time series is drawn through at most this many buckets of samples, each by its lowest and
#: highest sample in time order: an axis is some 450 pixels wide at the figures' 90 dpi, so the
#: picture stays the same while matplotlib draws 3,000 points of a line instead of 100,000.
PLOT_BUCKETS = 1500


def subplots(rows: int = 1, columns: int = 1, *, figsize: tuple[float, float],
             constrained_layout: bool = False, **grid: Any) -> tuple[Figure, Any]:
    """A figure of its own and its grid of axes (`Figure.subplots`; `figsize` in inches).
    Without pyplot's global figures: nothing to close, and safe in Dask's worker threads."""
    figure = Figure(figsize=figsize, constrained_layout=constrained_layout)
    return figure, figure.subplots(rows, columns, **grid)


def _envelope(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples of the series `values` at times `t` (s) that draw it: the first and the last,
    and each bucket's lowest and highest (a NaN, if a bucket has one)."""
    size = -(-len(t) // PLOT_BUCKETS)
    if size <= 2:
        return t, values
    whole = len(t) // size * size
    buckets = values[:whole].reshape(-1, size)
    starts = np.arange(0, whole, size)
    keep = np.unique(np.concatenate([[0], starts + buckets.argmin(axis=1),
                                     starts + buckets.argmax(axis=1),
                                     np.arange(whole, len(t)), [len(t) - 1]]))
    return t[keep], values[keep]


def _windows(scenario: Scenario) -> list[tuple[str, float, float]]:
    return [(event.name, event.start_s, event.end_s) for event in scenario.disturbances
            if event.start_s < scenario.duration_s]


def _shade(axis: Any, scenario: Scenario) -> None:
    for _, start, end in _windows(scenario):
        axis.axvspan(start, min(end, scenario.duration_s), color='0.9', zorder=0)


def _colour(kind: str) -> str:
    return COLOURS.get(kind, 'tab:green')


def figure_track(runs: dict[str, RunLog], scenario: Scenario) -> Figure:
    figure, axis = subplots(figsize=(7, 7))
    first = next(iter(runs.values()))
    reference = first['reference_eta']
    axis.plot(reference[:, 1], reference[:, 0], 'k--', lw=1, label='reference')
    for kind, log in runs.items():
        eta = log.tracked_eta()
        axis.plot(eta[:, 1], eta[:, 0], color=_colour(kind), lw=1, label=kind.upper())
    t = first['t'][:, 0]
    for name, start, end in _windows(scenario):
        inside = (t >= start) & (t <= end)
        axis.plot(reference[inside, 1], reference[inside, 0], color='orange', lw=6, alpha=0.35)
        if inside.any():
            k = int(np.argmax(inside))
            axis.annotate(name, (reference[k, 1], reference[k, 0]), fontsize=8)
    for name, t_point in first.observation_points.items():
        k = int(np.clip(np.searchsorted(t, t_point), 0, len(t) - 1))
        axis.plot(reference[k, 1], reference[k, 0], 'ko', ms=5)
        axis.annotate(name, (reference[k, 1], reference[k, 0]), textcoords='offset points',
                      xytext=(5, 5), fontsize=8)
    axis.set_xlabel('east (m)')
    axis.set_ylabel('north (m)')
    axis.set_aspect('equal')
    axis.legend(loc='best')
    axis.set_title('Horizontal track (orange: disturbance windows)' if first.tracked_from == 'truth'
                   else 'Horizontal track: the estimate (a real flight: no truth)')
    return figure


def _six(runs: dict[str, RunLog], scenario: Scenario, signal: str, labels: tuple[str, ...],
         title: str, truth: str | None = None, limits: tuple[np.ndarray, np.ndarray] | None = None
         ) -> Figure:
    figure, axes = subplots(3, 2, figsize=(11, 8), sharex=True)
    for index, axis in enumerate(axes.T.ravel()):
        _shade(axis, scenario)
        for kind, log in runs.items():
            axis.plot(*_envelope(log['t'][:, 0], log[signal][:, index]), color=_colour(kind),
                      lw=0.8, label=kind.upper())
        if truth is not None:
            log = next(iter(runs.values()))
            axis.plot(*_envelope(log['t'][:, 0], log[truth][:, index]), 'k', lw=0.8,
                      label='truth')
        if limits is not None:
            for bound in (limits[0][index], limits[1][index]):
                axis.axhline(bound, color='0.4', ls=':', lw=1)
        axis.set_ylabel(labels[index])
    for axis in axes[-1]:
        axis.set_xlabel('t (s)')
    axes[0, 0].legend(loc='best', fontsize=8)
    figure.suptitle(title)
    figure.tight_layout()
    return figure


def figure_errors(runs: dict[str, RunLog], scenario: Scenario,
                  infeasible: list[tuple[float, float]]) -> Figure:
    """Horizontal and heading errors; `infeasible`: the spans (s) whose reference the actuators
    cannot fly, shaded red."""
    figure, (top, bottom) = subplots(2, 1, figsize=(11, 6), sharex=True)
    for axis in (top, bottom):
        _shade(axis, scenario)
        for start, end in infeasible:
            axis.axvspan(start, end, color='tab:red', alpha=0.25, lw=0, zorder=0)
    for kind, log in runs.items():
        errors = tracking_errors(log)
        top.plot(*_envelope(log['t'][:, 0], errors['horizontal']), color=_colour(kind), lw=0.8,
                 label=kind.upper())
        bottom.plot(*_envelope(log['t'][:, 0], np.degrees(errors['heading'])),
                    color=_colour(kind), lw=0.8)
    top.set_ylabel('horizontal error (m)')
    bottom.set_ylabel('heading error (deg)')
    bottom.set_xlabel('t (s)')
    top.legend(loc='best')
    estimated = next(iter(runs.values())).tracked_from == 'estimate'
    figure.suptitle('Tracking errors of the estimate against the reference (no truth)' if estimated
                    else 'Tracking errors (grey: disturbance windows; red: the reference is '
                         'infeasible)')
    figure.tight_layout()
    return figure


def write_figures(runs: dict[str, RunLog], scenario: Scenario, vehicle: Vehicle, out: Path
                  ) -> dict[str, Path]:
    """Render every figure to out/<name>.png; name -> path."""
    estimates = {kind: log for kind, log in runs.items() if kind == 'usmc'} or runs
    truth = all(log.tracked_from == 'truth' for log in runs.values())
    first = next(iter(runs.values()))                  # the reference is the same in every run
    figures = {
        'track': figure_track(runs, scenario),
        'actuators': _six(runs, scenario, 'command', ACTUATOR_NAMES,
                          'Actuator commands (N, rad) and their limits',
                          limits=(vehicle.u_min, vehicle.u_max)),
        'lumped_uncertainty': _six(
            estimates, scenario, 'estimate_lumped_uncertainty', AXES_D,
            'Lumped uncertainty, body FRD: estimate and truth' if truth else
            'Lumped uncertainty, body FRD: the estimate (a real flight: no truth)',
            truth='true_lumped_uncertainty' if truth else None),
        'sliding_surfaces': _six(runs, scenario, 'sliding_surface', AXES_DOF,
                                 'Sliding surfaces s (m/s, rad/s)'),
        'errors': figure_errors(runs, scenario,
                                feasibility(first, scenario, vehicle).infeasible_spans()),
    }
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for name, figure in figures.items():
        paths[name] = out / f'{name}.png'
        figure.savefig(paths[name], dpi=90)
    return paths


def _table(metrics: dict[str, Any]) -> str:
    runs = metrics['controllers']
    header = ''.join(f'<th>{html.escape(kind.upper())} RMS / max (m)</th>' for kind in runs)
    rows = []
    first = next(iter(runs.values()))
    for index, window in enumerate([first['whole_run'], *first['windows']]):
        cells = []
        for run in runs.values():
            this = run['whole_run'] if index == 0 else run['windows'][index - 1]
            error = this['horizontal_error_m']
            cells.append(f'<td>{error["rms"]:.2f} / {error["max"]:.2f}</td>')
        rows.append(f'<tr><td>{html.escape(window["name"])}</td><td>{window["start_s"]:.0f}-'
                    f'{window["end_s"]:.0f} s</td>{"".join(cells)}</tr>')
    extra = ''.join(
        f'<tr><td>{label}</td><td></td>'
        f'{"".join(f"<td>{run[key]:.3f}</td>" for run in runs.values())}</tr>'
        for label, key in (('chattering (1/s)', 'chattering'),
                           ('saturated fraction', 'saturated_fraction')))
    return (f'<table><tr><th>window</th><th>time</th>{header}</tr>{"".join(rows)}{extra}</table>')


def write_report(metrics: dict[str, Any], figures: dict[str, Path], out: Path,
                 notes: list[str] | None = None) -> Path:
    """One self-contained HTML file (figures inlined) with the per-window table."""
    images = ''.join(
        f'<h2>{html.escape(name.replace("_", " "))}</h2><img alt="{name}" '
        f'src="data:image/png;base64,{base64.b64encode(path.read_bytes()).decode()}">'
        for name, path in figures.items())
    remarks = ''.join(f'<p class="note">{html.escape(note)}</p>' for note in notes or [])
    document = f'''<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>airship-sil: {html.escape(metrics["scenario"])}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}img{{max-width:100%}}
table{{border-collapse:collapse}}td,th{{border:1px solid #999;padding:3px 8px;text-align:right}}
.note{{color:#a40}}</style></head><body>
<h1>{html.escape(metrics["scenario"])}, seed {metrics["seed"]}</h1>{remarks}
<h2>Horizontal position error per window</h2>{_table(metrics)}{images}</body></html>
'''
    path = out / 'report.html'
    path.write_text(document)
    return path
