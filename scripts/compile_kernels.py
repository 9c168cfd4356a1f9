"""Compile the project's numba kernels into their on-disk caches, for `scripts/setup.sh`: the
graph's nodes all start at once and would otherwise compile the same kernels together in their
first step.

`python scripts/compile_kernels.py cores`: the plant, observer, controller and reference (they
need nothing of airship_msgs, so they compile while it builds). `... io`: the codecs' frame
conversions, the bag writer and the bag reader, on a bag of each topic's neutral message (no
cores needed, so it runs beside `cores`). `... loop`: a 10 ms run of the in-process loop, its
metrics and its bag written and read back, which loads what the two compiled and compiles what
is left.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path


def compile_cores() -> None:
    from airship_controller.smc import SlidingModeController, load_controller_config
    from airship_controller.trajectory import make_trajectory
    from airship_estimator.ukf import LumpedUncertaintyObserver, load_observer_config
    from airship_model.scenario import load_scenario
    from airship_sim.plant import Plant

    scenario = load_scenario('paper', duration_s=0.01)
    vehicle = scenario.load_vehicle()
    Plant.compile(scenario)
    LumpedUncertaintyObserver.compile(vehicle, load_observer_config())
    SlidingModeController.compile(vehicle, load_controller_config())
    make_trajectory(scenario.trajectory).path.reference_rows(0.0)


def compile_io() -> None:
    from airship_msgs import contract
    from airship_msgs.convert import topic_codec
    from airship_sil.bag import BagWriter, read_run

    topics = [topic for topic in contract.TOPICS if topic is not contract.DIAGNOSTICS]
    with tempfile.TemporaryDirectory(prefix='airship-sil-compile-') as scratch:
        path = Path(scratch) / 'bag'
        writer = BagWriter(path, {topic.resolved(): topic.type_name for topic in topics})
        for stamp in (0, 2_000_000):
            for topic in topics:
                writer.write(topic.resolved(), stamp, topic_codec(topic).layout.template)
            writer.flush()
        writer.close()
        read_run(path, {})


def compile_loop() -> None:
    from airship_model.scenario import load_scenario
    from airship_sil.bag import read_run, write_run_bag
    from airship_sil.loop import run_scenario
    from airship_sil.metrics import run_metrics

    scenario = load_scenario('paper', duration_s=0.01)
    log = run_scenario(scenario, 'usmc')
    run_metrics(log, scenario, scenario.load_vehicle())
    with tempfile.TemporaryDirectory(prefix='airship-sil-compile-') as scratch:
        read_run(write_run_bag(log, Path(scratch) / 'bag', {}), {})


STAGES = {'cores': compile_cores, 'io': compile_io, 'loop': compile_loop}

if __name__ == '__main__':
    if len(sys.argv) != 2 or sys.argv[1] not in STAGES:
        sys.exit(f'usage: python {sys.argv[0]} {{{"|".join(STAGES)}}}')
    try:
        STAGES[sys.argv[1]]()
    except KeyboardInterrupt:              # the setup says it once
        sys.exit(130)
