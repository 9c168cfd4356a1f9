"""The four nodes of the loop in one process on one executor (rclpy's EventsExecutor), and with
`--recorder` the recorder too.

Same steps, same parameters file, same messages as the multi-process graph; only the transport
between them changes: the topics go from node to node in the process as the same CDR bytes,
through `airship_runtime.bus` (as rclcpp's intra-process communication), and through the
middleware only to readers outside it. `python -m airship_sil.compose [--recorder] --ros-args
--params-file FILE`.
"""

from __future__ import annotations

import sys
from typing import NoReturn

from airship_controller.node import ControllerStep
from airship_controller.trajectory_node import TrajectoryStep
from airship_estimator.node import ObserverStep
from airship_runtime.bus import LocalBus
from airship_runtime.ros import NodeRuntime, run
from airship_runtime.topology import RECORDER
from airship_sil.graph import WITH_RECORDER
from airship_sil.recorder import RecorderNode
from airship_sim.node import SimulatorStep


def main() -> NoReturn:
    recorded = WITH_RECORDER in sys.argv
    args = [arg for arg in sys.argv if arg != WITH_RECORDER]
    steps = {'observer': ObserverStep.from_parameters,
             'controller': ControllerStep.from_parameters,
             'trajectory_generator': TrajectoryStep.from_parameters,
             'simulator': SimulatorStep.from_parameters}
    bus = LocalBus((*steps, *((RECORDER,) if recorded else ())))
    run(lambda: [*([RecorderNode(bus)] if recorded else []),
                 *(NodeRuntime(name, make_step, bus) for name, make_step in steps.items())],
        args, bus)


if __name__ == '__main__':
    main()
