"""A node imports only what it runs: the observer, the controller and the trajectory generator of
a real vehicle (telemetry), alone or composed, load nothing of the simulator; the command line
loads what a command needs when it runs."""

from __future__ import annotations

import subprocess
import sys

TELEMETRY_NODES = ('airship_estimator.node', 'airship_controller.node',
                   'airship_controller.trajectory_node', 'airship_sil.compose')


def test_telemetry_nodes_import_nothing_of_the_simulator() -> None:
    probe = ('import sys\n'
             + ''.join(f'import {module}\n' for module in TELEMETRY_NODES)
             + 'import airship_runtime.ros\n'
             + 'print(sorted(m for m in sys.modules if m.split(".")[0] == "airship_sim"))\n')
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, check=True)
    assert result.stdout.strip() == '[]', result.stdout


def test_the_simulator_node_is_the_one_that_loads_the_plant() -> None:
    """... and not scipy.signal (2 s to import), which only turbulence needs."""
    probe = ('import sys\nimport airship_sim.node\n'
             'print("airship_sim.plant" in sys.modules, "scipy.signal" in sys.modules)\n')
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, check=True)
    assert result.stdout.strip() == 'True False'


def test_the_command_line_loads_the_cores_bags_and_analysis_only_for_a_command() -> None:
    """So that `--help`, a bad flag and a bad scenario file answer without their 4 s of
    imports."""
    probe = ('import sys\nimport airship_sil.cli\n'
             'print(sorted(m for m in sys.modules if m.split(".")[0] in {"airship_sim", '
             '"airship_estimator", "airship_controller", "filterpy", "rosbags", "mcap"} or m in '
             '{"airship_sil.analysis", "airship_sil.bag", "airship_sil.loop", "scipy.stats"}))\n')
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, check=True)
    assert result.stdout.strip() == '[]', result.stdout


def test_the_recorder_loads_none_of_the_loops_nodes() -> None:
    probe = ('import sys\nimport airship_sil.recorder\n'
             'print(sorted({m.split(".")[0] for m in sys.modules} & {"airship_sim", '
             '"airship_estimator", "airship_controller", "filterpy"}))\n')
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, check=True)
    assert result.stdout.strip() == '[]', result.stdout
