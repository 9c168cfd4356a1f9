"""Cost of one plant step at the default step: RK4 alone, and the scenario plant around it.

Writes benchmarks/results/plant.json. Run: .venv/bin/python benchmarks/bench_plant.py
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable

from results_file import write_results

from airship_model import model
from airship_model.scenario import load_scenario
from airship_sim.plant import Plant


def best_of(repeats: int, run: Callable[[], None]) -> float:
    """Fastest of `repeats` timings of `run()`, s (the machine is noisy; the minimum is stable)."""
    timings = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        timings.append(time.perf_counter() - start)
    return min(timings)


def main() -> None:
    scenario = load_scenario('paper')
    plant = Plant(scenario)
    x, command, params = plant.x.copy(), plant.trim.actuators, plant.nominal_params
    packed_params = model.packed(params)
    model.rk4_step(0.0, x, command, scenario.step_s, packed_params)   # compile or load the cache
    steps = 20_000

    def rk4_only() -> None:
        state = x
        for k in range(steps):
            state = model.rk4_step(k * 0.002, state, command, 0.002, packed_params)

    def rhs_only() -> None:
        for _ in range(steps):
            model.plant_rhs(0.0, x, command, params)

    def plant_steps(start_s: float, count: int) -> float:
        """Mean time of a plant step (RK4 and the disturbance schedule) over `count` steps from
        `start_s` of the paper scenario, s; best of 3, each on a plant made beforehand."""
        def run(local: Plant) -> None:
            for _ in range(count):
                local.step(command)

        timings = []
        for _ in range(3):
            local = Plant(scenario)
            local.k = round(start_s / scenario.step_s)
            timings.append(best_of(1, functools.partial(run, local)))
        return min(timings) / count

    rk4_s = best_of(5, rk4_only) / steps
    rhs_s = best_of(5, rhs_only) / steps
    figures = {
        'step_s': scenario.step_s,
        'rk4_step_us': rk4_s * 1e6,
        'rhs_evaluation_us': rhs_s * 1e6,
        # the paper scenario's windows: aerodynamic change 31-40 s, CG shift 60-75 s (1 s ramps),
        # wind 120-130 s (2 s ramps) with its gust 123-127 s
        'plant_step_us': {
            'quiet': plant_steps(0.0, 10_000) * 1e6,
            'aerodynamic_change_steady': plant_steps(32.0, 3_000) * 1e6,
            'cg_shift_steady': plant_steps(62.0, 5_000) * 1e6,
            'wind_with_gust': plant_steps(123.0, 2_000) * 1e6,
            'aerodynamic_change_ramp': plant_steps(31.0, 500) * 1e6,
        },
        'rk4_real_time_factor': scenario.step_s / rk4_s,
        'target_rk4_step_us': 100.0,
    }
    write_results('plant', figures)


if __name__ == '__main__':
    main()
