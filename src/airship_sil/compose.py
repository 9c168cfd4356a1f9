"""The four nodes of the loop in one process on one executor (rclpy's EventsExecutor).

Same nodes, same parameters file, same messages as the multi-process graph; only the transport
between them changes. `python -m airship_sil.compose --ros-args --params-file FILE`.
"""

from __future__ import annotations

import sys

from airship_controller.node import ControllerNode
from airship_controller.trajectory_node import TrajectoryNode
from airship_estimator.node import ObserverNode
from airship_sim.node import SimulatorNode
from airship_sim.ros_node import run


def main(args: list[str] | None = None) -> int:
    return run(lambda: [ObserverNode(), ControllerNode(), TrajectoryNode(), SimulatorNode()],
               args if args is not None else sys.argv)


if __name__ == '__main__':
    sys.exit(main())
