"""A node imports only what it runs: the observer, the controller and the trajectory generator of
a real vehicle (telemetry) load nothing of the simulator."""

from __future__ import annotations

import subprocess
import sys

TELEMETRY_NODES = ('airship_estimator.node', 'airship_controller.node',
                   'airship_controller.trajectory_node')


def test_telemetry_nodes_import_nothing_of_the_simulator() -> None:
    probe = ('import sys\n'
             + ''.join(f'import {module}\n' for module in TELEMETRY_NODES)
             + 'import airship_runtime.ros\n'
             + 'print(sorted(m for m in sys.modules if m.split(".")[0] == "airship_sim"))\n')
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, check=True)
    assert result.stdout.strip() == '[]', result.stdout


def test_the_simulator_node_is_the_one_that_loads_the_plant() -> None:
    probe = 'import sys\nimport airship_sim.node\nprint("airship_sim.plant" in sys.modules)\n'
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, check=True)
    assert result.stdout.strip() == 'True'


def test_the_recorder_loads_none_of_the_loops_nodes() -> None:
    probe = ('import sys\nimport airship_sil.recorder\n'
             'print(sorted({m.split(".")[0] for m in sys.modules} & {"airship_sim", '
             '"airship_estimator", "airship_controller", "filterpy"}))\n')
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, check=True)
    assert result.stdout.strip() == '[]', result.stdout
