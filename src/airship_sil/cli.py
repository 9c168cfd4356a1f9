"""`airship-sil`: the command line of the toolkit."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np

from airship_sim.config import ConfigError
from airship_sim.plant import Plant, PlantDivergedError
from airship_sim.scenario import Scenario, load_scenario


def _scenario_from(args: argparse.Namespace) -> Scenario:
    overrides = {key: value for key, value in (('duration_s', args.duration), ('seed', args.seed))
                 if value is not None}
    return load_scenario(args.scenario, **overrides)


def demo(args: argparse.Namespace) -> int:
    """Fly the scenario open loop on the level-flight trim command and print a summary."""
    scenario = _scenario_from(args)
    plant = Plant(scenario)
    command = plant.trim.actuators
    peaks = {event.name: np.zeros(6) for event in scenario.disturbances}
    start = time.perf_counter()
    for _ in range(scenario.steps):
        plant.step(command)
        for event in scenario.disturbances:
            if event.start_s < plant.t < event.end_s:
                peaks[event.name] = np.maximum(peaks[event.name],
                                               np.abs(plant.true_lumped_uncertainty()))
    wall = time.perf_counter() - start
    eta = plant.x[:6]
    print(f'scenario {scenario.name}, seed {scenario.seed}: {scenario.steps} steps of '
          f'{scenario.step_s} s open loop on the trim command '
          f'(T {plant.trim.thrust_N:.2f} N, elevator {np.degrees(plant.trim.elevator):.1f} deg)')
    print(f'  wall time {wall:.2f} s, {scenario.duration_s / wall:.0f}x real time')
    print(f'  final position NED [{eta[0]:.1f}, {eta[1]:.1f}, {eta[2]:.1f}] m, '
          f'heading {np.degrees(eta[5]):.1f} deg, speed {np.linalg.norm(plant.x[6:9]):.2f} m/s')
    for name, peak in peaks.items():
        print(f'  peak true lumped uncertainty in {name}: '
              f'[{", ".join(f"{value:.2f}" for value in peak)}] (N, N m, body FRD)')
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='airship-sil', description=__doc__)
    commands = parser.add_subparsers(dest='command', required=True)
    plant_demo = commands.add_parser('demo', help='fly a scenario open loop (plant only)')
    plant_demo.add_argument('--scenario', default='paper', help='packaged name or YAML path')
    plant_demo.add_argument('--duration', type=float, help='override duration_s, s')
    plant_demo.add_argument('--seed', type=int, help='override the seed')
    plant_demo.set_defaults(handler=demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; configuration and model errors are reported in one line, exit code 2."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except (ConfigError, PlantDivergedError) as exc:
        print(f'airship-sil: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('airship-sil: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
