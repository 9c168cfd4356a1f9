"""Tracking, estimation and actuation metrics of a run, from its logged signals.

One module for the in-process loop and (later) for bags: it takes a `RunLog`. Positions are the
true ones against the path reference (NED, m); the heading error is against the path tangent.
Windows: `initial` (0-30 s) and one per disturbance event, named as in the scenario. The
lumped-uncertainty error of a window is taken after `SETTLING_S` from its start (the observer
needs that long to follow a step); its peak is the true signal's largest magnitude in the window.
Windows are clipped to the time flown. Figures skip the steps a bag lacks (NaN); a figure with
no sample to compute it from is NaN here and null in metrics.json, whose `not_computed` lists
them (and a window's `note` says why).

Feasibility (`airship_controller.feasibility`) is of the logged reference against the scenario's
true disturbances, every FEASIBILITY_PERIOD_S: per window the fraction of those instants with a
negative margin and the worst margin. A real flight has no truth to judge it on: null there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from airship_controller.feasibility import reference_margins
from airship_model.scenario import Scenario
from airship_model.vehicle import ACTUATOR_NAMES, Vehicle
from airship_sil.runlog import RunLog
from airship_sim.environment import Environment

INITIAL_WINDOW_S = (0.0, 30.0)
SETTLING_S = 2.0
FEASIBILITY_PERIOD_S = 0.1


@dataclass(frozen=True)
class Feasibility:
    """The reference's feasibility margin (>= 0 feasible) and the crab that needs the least
    (rad, > 0 nose right of the path), at the times t (s); NaN where the log lacks the step."""

    t: np.ndarray
    margin: np.ndarray
    crab: np.ndarray

    def infeasible_spans(self) -> list[tuple[float, float]]:
        """The time spans (s) whose instants have a negative margin."""
        infeasible = np.concatenate([[False], self.margin < 0.0, [False]])
        edges = np.flatnonzero(np.diff(infeasible.astype(np.int8)))
        half = 0.5 * FEASIBILITY_PERIOD_S
        return [(float(self.t[start] - half), float(self.t[end - 1] + half))
                for start, end in zip(edges[::2], edges[1::2])]


def feasibility(log: RunLog, scenario: Scenario, vehicle: Vehicle) -> Feasibility:
    """The feasibility of the run's reference (module docstring); computed once per log."""
    cached = log.extra.get('feasibility')
    if isinstance(cached, Feasibility):
        return cached
    t = log['t'][:, 0]
    every = max(1, round(FEASIBILITY_PERIOD_S / scenario.step_s))
    picked = np.arange(0, len(t), every)
    margin, crab = np.full(len(picked), np.nan), np.full(len(picked), np.nan)
    if log.tracked_from == 'truth' and len(t) > 1:
        eta, eta_dot = log['reference_eta'], log['reference_eta_dot']
        eta_ddot = np.gradient(eta_dot, t, axis=0)
        environment = Environment(scenario, vehicle)
        sampled = range(int(picked[-1]) + 1) if environment.turbulent else picked
        samples = []
        for k in sampled:
            sample = environment.sample(k * scenario.step_s)
            if k % every == 0:
                samples.append(sample.params)
        margin, crab = reference_margins(t[picked], eta_dot[picked, :3], eta_ddot[picked, :3],
                                         eta[picked, 5], eta_dot[picked, 5], eta_ddot[picked, 5],
                                         samples)
    result = Feasibility(t[picked], margin, crab)
    log.extra['feasibility'] = result
    return result


def _finite(values: np.ndarray) -> np.ndarray:
    """The finite values (a step a bag lacks is NaN in every signal of its topic)."""
    return values[np.isfinite(values)]


def _rms(values: np.ndarray) -> float:
    """RMS of the finite values; NaN (null in metrics.json) if there is none."""
    values = _finite(values)
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def _max(values: np.ndarray) -> float:
    """Largest magnitude of the finite values; NaN if there is none."""
    values = _finite(values)
    return float(np.max(np.abs(values))) if values.size else math.nan


def _mean(values: np.ndarray) -> float:
    values = _finite(values)
    return float(np.mean(values)) if values.size else math.nan


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles to [-pi, pi), rad."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


def tracking_errors(log: RunLog) -> dict[str, np.ndarray]:
    """Per-step horizontal and vertical position error (m) and heading error (rad), of the
    true pose, or of the estimate for a real flight (`RunLog.tracked_from`)."""
    true_eta, reference = log.tracked_eta(), log['reference_eta']
    return {
        'horizontal': np.hypot(true_eta[:, 0] - reference[:, 0], true_eta[:, 1] - reference[:, 1]),
        'vertical': true_eta[:, 2] - reference[:, 2],
        'heading': wrap(true_eta[:, 5] - reference[:, 5]),
    }


def window_metrics(log: RunLog, name: str, start_s: float, end_s: float,
                   reference: Feasibility) -> dict[str, Any]:
    """The WIN record of one time window [start_s, end_s), with the reference's feasibility."""
    t = log['t'][:, 0]
    errors = tracking_errors(log)
    inside = (t >= start_s) & (t < end_s)
    settled = inside & (t >= start_s + SETTLING_S)
    truth, estimate = log['true_lumped_uncertainty'], log['estimate_lumped_uncertainty']
    estimation_error = estimate[settled] - truth[settled]
    notes = []
    if not inside.any():
        notes.append('no step of the run lies in this window')
    elif not settled.any():
        notes.append(f'shorter than the {SETTLING_S:g} s the observer needs to settle: no '
                     'lumped-uncertainty error')
    return {
        **({'note': '; '.join(notes)} if notes else {}),
        'name': name,
        'start_s': float(start_s),
        'end_s': float(end_s),
        'horizontal_error_m': {'rms': _rms(errors['horizontal'][inside]),
                               'max': _max(errors['horizontal'][inside])},
        'vertical_error_m': {'rms': _rms(errors['vertical'][inside]),
                             'max': _max(errors['vertical'][inside])},
        'heading_error_deg': {'rms': float(np.degrees(_rms(errors['heading'][inside]))),
                              'max': float(np.degrees(_max(errors['heading'][inside])))},
        'lumped_uncertainty_rmse': [_rms(estimation_error[:, i]) for i in range(6)],
        'lumped_uncertainty_peak': [_max(truth[inside, i]) for i in range(6)],
        'feasibility': _feasibility_record(reference, start_s, end_s),
    }


def _feasibility_record(reference: Feasibility, start_s: float, end_s: float) -> dict[str, float]:
    """The share of instants in [start_s, end_s) whose reference is infeasible, and the worst
    margin; NaN if none was judged."""
    inside = (reference.t >= start_s) & (reference.t < end_s)
    margin = _finite(reference.margin[inside])
    return {'infeasible_fraction': float(np.mean(margin < 0.0)) if margin.size else math.nan,
            'worst_margin': float(np.min(margin)) if margin.size else math.nan}


def chattering(log: RunLog, vehicle: Vehicle) -> tuple[float, dict[str, float]]:
    """Total variation of the actuator commands per second: summed over the actuators with each
    normalised by its full range (1/s), and per actuator in its own unit (N/s or rad/s)."""
    command = log['command']
    duration = float(log['t'][-1, 0] - log['t'][0, 0]) if len(command) > 1 else 0.0
    if duration <= 0.0:
        return math.nan, dict.fromkeys(ACTUATOR_NAMES, math.nan)
    variation = np.nansum(np.abs(np.diff(command, axis=0)), axis=0) / duration   # a gap adds 0
    span = vehicle.u_max - vehicle.u_min
    return float(np.sum(variation / span)), dict(zip(ACTUATOR_NAMES, map(float, variation)))


def run_metrics(log: RunLog, scenario: Scenario, vehicle: Vehicle) -> dict[str, Any]:
    """The RUN record: steps, timing, the whole run, the windows, effort, chattering."""
    t = log['t'][:, 0]
    duration = float(t[-1] + scenario.step_s) if len(t) else 0.0
    reference = feasibility(log, scenario, vehicle)
    windows = [window_metrics(log, 'initial', INITIAL_WINDOW_S[0],
                              min(INITIAL_WINDOW_S[1], duration), reference)]
    windows += [window_metrics(log, event.name, event.start_s, min(event.end_s, duration),
                               reference)
                for event in scenario.disturbances if event.start_s < duration]
    errors = tracking_errors(log)
    steps = len(t)
    total_chattering, per_actuator = chattering(log, vehicle)
    command, saturated = log['command'], log['saturated']
    known = np.all(np.isfinite(saturated), axis=1)
    observation = {}
    for name, t_point in log.observation_points.items():
        if t_point < duration:
            k = min(round(t_point / scenario.step_s), steps - 1)
            observation[name] = {'t_s': float(t_point),
                                 'horizontal_error_m': float(errors['horizontal'][k]),
                                 'vertical_error_m': float(abs(errors['vertical'][k]))}
            # (NaN, so null, when the bag lacks that step)
    return {
        'tracked_from': log.tracked_from,
        'steps': steps,
        'wall_time_s': log.wall_time_s,
        'real_time_factor': duration / log.wall_time_s if log.wall_time_s > 0 else math.nan,
        'whole_run': window_metrics(log, 'whole_run', 0.0, duration, reference),
        'windows': windows,
        'observation_points': observation,
        'chattering': total_chattering,
        'chattering_per_actuator': per_actuator,
        'saturated_fraction': _mean(np.where(known, np.any(saturated > 0.5, axis=1), np.nan)),
        'saturated_fraction_per_actuator': {
            name: _mean(np.where(known, saturated[:, i] > 0.5, np.nan))
            for i, name in enumerate(ACTUATOR_NAMES)},
        'control_effort_rms': {name: _rms(command[:, i]) for i, name in enumerate(ACTUATOR_NAMES)},
        'thrust_impulse_N_s': float(np.nansum(command[:, 0]) * scenario.step_s),
        'observer_covariance_resets': log.covariance_resets,
        # From bags only: steps a topic lacks, odometry the observer rejected; real-time mode:
        # missed deadlines, latency (ms).
        **{key: log.extra[key] for key in ('missing_steps', 'rejected_odometry', 'realtime')
           if key in log.extra},
        **node_scheduling(log),
    }


def node_scheduling(log: RunLog) -> dict[str, dict[str, str]]:
    """From bags only: {'scheduling': {node: 'SCHED_FIFO <priority>' or 'SCHED_OTHER'}}, as
    each node's last diagnostics said; {} when none did."""
    scheduling = {node.rsplit('/', 1)[-1]: status['scheduling']
                  for node, status in sorted(log.extra.get('diagnostics', {}).items())
                  if 'scheduling' in status}
    return {'scheduling': scheduling} if scheduling else {}


def metrics_document(scenario: Scenario, runs: dict[str, RunLog], vehicle: Vehicle
                     ) -> dict[str, Any]:
    """The metrics.json document: {"scenario", "seed", "controllers": {kind: RUN}}."""
    return {'scenario': scenario.name, 'seed': scenario.seed,
            'duration_s': scenario.duration_s, 'step_s': scenario.step_s,
            'controllers': {kind: run_metrics(log, scenario, vehicle)
                            for kind, log in runs.items()}}
