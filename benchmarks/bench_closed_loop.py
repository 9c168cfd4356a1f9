"""In-process closed loop on the paper scenario: real-time factor and where the step's time goes.

Writes benchmarks/results/closed_loop.json. Run: .venv/bin/python benchmarks/bench_closed_loop.py
"""

from __future__ import annotations

import time

import numpy as np
from results_file import write_results

from airship_controller.smc import SlidingModeController, load_controller_config
from airship_controller.trajectory import make_trajectory
from airship_estimator.ukf import LumpedUncertaintyObserver, load_observer_config
from airship_model.scenario import load_scenario
from airship_sil.loop import run_scenario
from airship_sim.plant import Plant

STAGES = ('odometry_and_reference', 'observer', 'controller', 'true_lumped_uncertainty', 'plant')


def stage_breakdown(duration_s: float) -> dict[str, float]:
    """Mean time per 500 Hz step of each stage of the loop, us (same order as the loop)."""
    scenario = load_scenario('paper', duration_s=duration_s)
    plant = Plant(scenario)
    trajectory = make_trajectory(scenario.trajectory)
    observer = LumpedUncertaintyObserver(plant.vehicle, load_observer_config())
    controller = SlidingModeController(plant.vehicle, load_controller_config(kind='usmc'))
    totals = np.zeros(len(STAGES))
    for _ in range(scenario.steps):
        marks = [time.perf_counter()]
        odometry = plant.measured_odometry()
        reference = trajectory.reference(odometry.t)
        marks.append(time.perf_counter())
        stamp_ns = round(odometry.t * 1e9)
        estimate = observer.observe(stamp_ns, odometry.eta, odometry.nu, odometry.std)
        marks.append(time.perf_counter())
        output = controller.command(stamp_ns, estimate.eta, estimate.nu, reference,
                                    estimate.lumped_uncertainty)
        observer.command(output.command)
        marks.append(time.perf_counter())
        plant.true_lumped_uncertainty()
        marks.append(time.perf_counter())
        plant.step(output.command)
        marks.append(time.perf_counter())
        totals += np.diff(marks)
    return dict(zip(STAGES, (totals / scenario.steps * 1e6).round(1).tolist()))


def main() -> None:
    scenario = load_scenario('paper')
    run_scenario(load_scenario('paper', duration_s=1.0), 'usmc')          # compile / warm up
    runs = {}
    for kind in ('smc', 'usmc'):
        log = run_scenario(scenario, kind)
        runs[kind] = {'wall_time_s': log.wall_time_s,
                      'real_time_factor': scenario.duration_s / log.wall_time_s,
                      'step_us': log.wall_time_s / scenario.steps * 1e6}
    figures = {'scenario': 'paper', 'duration_s': scenario.duration_s, 'steps': scenario.steps,
               'runs': runs, 'stage_us_per_step': stage_breakdown(20.0),
               'target_real_time_factor': 10.0}
    write_results('closed_loop', figures)


if __name__ == '__main__':
    main()
