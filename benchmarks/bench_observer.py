"""UKF step: the subclassed filter against stock filterpy with the same parameters, one run.

Writes benchmarks/results/observer.json. Run: .venv/bin/python benchmarks/bench_observer.py
"""

from __future__ import annotations

import time

import numpy as np
from results_file import write_results

from airship_estimator.ukf import LumpedUncertaintyObserver, load_observer_config
from airship_model.scenario import load_scenario
from airship_sim.plant import Plant


def odometry(steps: int) -> list[tuple[float, np.ndarray, np.ndarray]]:
    plant = Plant(load_scenario('paper', duration_s=steps * 0.002))
    samples = []
    for _ in range(steps):
        sample = plant.measured_odometry()
        samples.append((sample.t, sample.eta, sample.nu))
        plant.step(plant.trim.actuators)
    return samples


def seconds_per_step(observer: LumpedUncertaintyObserver, samples: list, command: np.ndarray
                     ) -> float:
    start = time.perf_counter()
    for t, eta, nu in samples:
        observer.observe(round(t * 1e9), eta, nu)
        observer.command(command)
    return (time.perf_counter() - start) / len(samples)


def main() -> None:
    config = load_observer_config()
    vehicle = load_scenario('paper').load_vehicle()
    samples = odometry(3000)
    command = np.array([3.73, 0.0, 0.106, 0.106, 0.0, 0.0])
    rounds: dict[str, list[float]] = {'subclassed': [], 'stock': []}
    for _ in range(3):                     # interleaved, so that machine noise hits both alike
        for kind in rounds:
            observer = LumpedUncertaintyObserver(vehicle, config, stock=kind == 'stock')
            seconds_per_step(observer, samples[:50], command)          # compile / warm up
            rounds[kind].append(seconds_per_step(observer, samples, command))
    best = {kind: min(values) for kind, values in rounds.items()}
    figures = {
        'steps_per_round': len(samples),
        'subclassed_step_us': best['subclassed'] * 1e6,
        'stock_filterpy_step_us': best['stock'] * 1e6,
        'speedup': best['stock'] / best['subclassed'],
        'target_speedup': 5.0,
    }
    write_results('observer', figures)


if __name__ == '__main__':
    main()
