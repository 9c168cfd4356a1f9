"""The four nodes of the loop in one process on one executor (rclpy's EventsExecutor).

Same steps, same parameters file, same messages as the multi-process graph; only the transport
between them changes. `python -m airship_sil.compose --ros-args --params-file FILE`.
"""

from __future__ import annotations

import sys
from typing import NoReturn

from airship_controller.node import ControllerStep
from airship_controller.trajectory_node import TrajectoryStep
from airship_estimator.node import ObserverStep
from airship_runtime.ros import NodeRuntime, run
from airship_sim.node import SimulatorStep


def main() -> NoReturn:
    run(lambda: [NodeRuntime('observer', ObserverStep.from_parameters),
                        NodeRuntime('controller', ControllerStep.from_parameters),
                        NodeRuntime('trajectory_generator', TrajectoryStep.from_parameters),
                        NodeRuntime('simulator', SimulatorStep.from_parameters)], sys.argv)


if __name__ == '__main__':
    main()
