"""The four nodes of the loop in one process on one executor (rclpy's EventsExecutor), with
`--recorder` the recorder too; with `--replay` a bag's replay in the simulator's place, with
`--telemetry` nothing there (the vehicle outside sends the odometry).

Same steps, same parameters file, same messages as the multi-process graph; only the transport
between them changes: the topics go from node to node in the process as the same CDR bytes,
through `airship_runtime.bus` (as rclcpp's intra-process communication), and through the
middleware only to readers outside it. `python -m airship_sil.compose [--recorder]
[--replay | --telemetry] --ros-args --params-file FILE`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, NoReturn

from airship_controller.node import ControllerStep
from airship_controller.trajectory_node import TrajectoryStep
from airship_estimator.node import ObserverStep
from airship_runtime.bus import LocalBus
from airship_runtime.ros import NodeRuntime, run
from airship_runtime.step import Step
from airship_runtime.topology import RECORDER
from airship_sil.graph import REPLAYED, TELEMETRY, WITH_RECORDER
from airship_sil.recorder import RecorderNode


def source(options: list[str]) -> dict[str, Callable[[dict[str, Any]], Step]]:
    """The node that owns the clock: a bag's replay, the simulator (imported only then), or
    none (a vehicle's telemetry)."""
    if TELEMETRY in options:
        return {}
    if REPLAYED in options:
        from airship_sil.replay import ReplayStep

        return {'replay': ReplayStep.from_parameters}
    from airship_sim.node import SimulatorStep

    return {'simulator': SimulatorStep.from_parameters}


def main() -> NoReturn:
    recorded = WITH_RECORDER in sys.argv
    args = [arg for arg in sys.argv if arg not in (WITH_RECORDER, REPLAYED, TELEMETRY)]
    steps = {'observer': ObserverStep.from_parameters,
             'controller': ControllerStep.from_parameters,
             'trajectory_generator': TrajectoryStep.from_parameters,
             **source(sys.argv)}
    bus = LocalBus((*steps, *((RECORDER,) if recorded else ())))
    run(lambda: [*([RecorderNode(bus)] if recorded else []),
                 *(NodeRuntime(name, make_step, bus) for name, make_step in steps.items())],
        args, bus)


if __name__ == '__main__':
    main()
