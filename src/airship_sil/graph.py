"""Runs the node graph: one process per node (or the loop composed in one), on a ROS domain id
of its own with discovery limited to this machine, and stops every process it started.

The runner itself is a small rclpy node that only listens to /diagnostics for progress.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from airship_msgs import contract

#: Node name -> module run with `python -m`.
NODE_MODULES = {
    'recorder': 'airship_sil.recorder',
    'observer': 'airship_estimator.node',
    'controller': 'airship_controller.node',
    'trajectory_generator': 'airship_controller.trajectory_node',
    'simulator': 'airship_sim.node',
    'replay': 'airship_sil.replay',
}
LOOP_NODES = ('observer', 'controller', 'trajectory_generator', 'simulator')
TELEMETRY_NODES = ('observer', 'controller', 'trajectory_generator')
REPLAY_NODES = ('observer', 'controller', 'trajectory_generator', 'replay')
COMPOSED = 'loop'                         #: the process name of the composed loop
COMPOSED_MODULE = 'airship_sil.compose'


_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the runner dies, however it dies (Linux)."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


class GraphError(Exception):
    """A node of the graph died or the graph did not finish; the message names the node."""


@dataclass
class NodeProcess:
    """One process of the graph and its log file."""

    name: str
    popen: subprocess.Popen[bytes]
    log_path: Path

    def last_lines(self, count: int = 12) -> str:
        lines = self.log_path.read_text(errors='replace').splitlines()
        return '\n'.join(f'    {line}' for line in lines[-count:]) or '    (no output)'


@dataclass
class GraphResult:
    """What one graph run left: its bag, the wall time of the loop and the processes' logs."""

    bag: Path
    wall_time_s: float
    logs: dict[str, Path] = field(default_factory=dict)


def graph_environment(domain_id: int) -> dict[str, str]:
    """The environment of every process: own domain id, discovery on localhost only."""
    environment = dict(os.environ)
    environment.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                       PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0')
    return environment


def parameter_file(path: Path, parameters: dict[str, dict[str, Any]]) -> Path:
    """Write a ROS parameter file: {node: {ros__parameters: ...}} under the vehicle namespace."""
    document = {f'{contract.NAMESPACE}/{node}': {'ros__parameters': values}
                for node, values in parameters.items()}
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


class Graph:
    """Starts the processes of one run and watches them until the simulator finishes."""

    def __init__(self, directory: Path, parameters_path: Path, domain_id: int, *,
                 compose: bool = False, record: bool = True, telemetry: bool = False,
                 replay: bool = False) -> None:
        self.directory = directory
        self.parameters_path = parameters_path
        self.domain_id = domain_id
        self.compose = compose
        self.record = record
        self.telemetry = telemetry
        self.replay = replay
        self.environment = graph_environment(domain_id)
        self.processes: dict[str, NodeProcess] = {}

    def _start(self, name: str, module: str) -> None:
        log_path = self.directory / 'logs' / f'{name}.log'
        log_path.parent.mkdir(parents=True, exist_ok=True)
        with log_path.open('wb') as log:
            popen = subprocess.Popen(
                [sys.executable, '-m', module, '--ros-args', '--params-file',
                 str(self.parameters_path)],
                stdout=log, stderr=subprocess.STDOUT, env=self.environment,
                start_new_session=True,          # the runner alone decides when they stop
                preexec_fn=_die_with_parent)
        self.processes[name] = NodeProcess(name, popen, log_path)

    def start(self) -> None:
        if self.record:
            self._start('recorder', NODE_MODULES['recorder'])
        if self.telemetry:                         # the vehicle outside takes the simulator's place
            for name in TELEMETRY_NODES:
                self._start(name, NODE_MODULES[name])
        elif self.replay:                          # a bag takes the simulator's place
            for name in REPLAY_NODES:
                self._start(name, NODE_MODULES[name])
        elif self.compose:
            self._start(COMPOSED, COMPOSED_MODULE)
        else:
            for name in LOOP_NODES:
                self._start(name, NODE_MODULES[name])

    @property
    def clock_owner(self) -> str | None:
        """The process whose exit ends the run (None in telemetry: it ends when stopped)."""
        if self.telemetry:
            return None
        return 'replay' if self.replay else COMPOSED if self.compose else 'simulator'

    def failed(self) -> NodeProcess | None:
        """A process that exited before the clock owner finished, or with an error."""
        owner = self.processes.get(self.clock_owner) if self.clock_owner else None
        for process in self.processes.values():
            code = process.popen.poll()
            if code is None:
                continue
            if code != 0 or owner is None or (process is not owner and owner.popen.poll() is None):
                return process
        return None

    def wait(self, progress: Callable[[], None] | None = None, timeout_s: float | None = None
             ) -> float:
        """Until the clock owner exits (its wall time, s); GraphError if a node dies first. In
        telemetry, until `timeout_s` has passed (no error then) or KeyboardInterrupt."""
        start = time.monotonic()
        owner = self.processes.get(self.clock_owner) if self.clock_owner else None
        while True:
            dead = self.failed()
            if dead is not None:
                self.stop(grace_s=1.5)
                raise GraphError(f'node {dead.name} exited with code {dead.popen.returncode}; '
                                 f'the graph was stopped. Last lines of {dead.log_path}:\n'
                                 f'{dead.last_lines()}')
            if owner is not None and owner.popen.poll() == 0:
                return time.monotonic() - start
            if owner is None and timeout_s is not None and time.monotonic() - start > timeout_s:
                return time.monotonic() - start
            if timeout_s is not None and time.monotonic() - start > timeout_s:
                self.stop(grace_s=1.5)
                raise GraphError(f'the graph did not finish within {timeout_s:.0f} s; '
                                 f'{owner.name} log:\n{owner.last_lines()}')
            if progress is not None:
                progress()
            time.sleep(0.05)

    def run(self, progress: Callable[[], None] | None = None, timeout_s: float | None = None
            ) -> float:
        """Start, wait (see `wait`), finish; whatever happens, no process is left running."""
        try:
            self.start()
            wall_time_s = self.wait(progress, timeout_s)
            self.finish()
            return wall_time_s
        finally:
            self.stop()

    def finish(self) -> None:
        """After the last step: stop the loop, then the recorder (it writes what it has left)."""
        loop = [p for name, p in self.processes.items() if name != 'recorder']
        self._signal(loop, grace_s=15.0)            # they wait until the recorder has all
        if 'recorder' in self.processes:
            self._signal([self.processes['recorder']], grace_s=20.0)

    def stop(self, grace_s: float = 1.5) -> None:
        """Stop every process still running: SIGINT, then SIGKILL after `grace_s`."""
        self._signal(list(self.processes.values()), grace_s)

    @staticmethod
    def _signal(processes: list[NodeProcess], grace_s: float) -> None:
        running = [p for p in processes if p.popen.poll() is None]
        for process in running:
            process.popen.send_signal(signal.SIGINT)
        deadline = time.monotonic() + grace_s
        for process in running:
            try:
                process.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.popen.kill()
                process.popen.wait()


class GraphListener:
    """A listener on a graph (its own rclpy context): the latest /diagnostics values of each
    node, for the progress display, and, if asked, the latest /clock stamp (ns)."""

    def __init__(self, domain_id: int, clock: bool = False) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock

        from airship_runtime.ros import ros_qos

        os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        self._context = rclpy.Context()
        rclpy.init(context=self._context, domain_id=domain_id)
        self._node = rclpy.create_node('listener', namespace=contract.NAMESPACE,
                                       context=self._context)
        self._node.create_subscription(DiagnosticArray, contract.DIAGNOSTICS.name, self._on_array, 10)
        if clock:
            self._node.create_subscription(Clock, contract.CLOCK.name, self._on_clock,
                                           ros_qos(contract.LOCKSTEP_QOS))
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self.values: dict[str, dict[str, str]] = {}
        self.clock_ns: int | None = None

    def _on_array(self, array: Any) -> None:
        for status in array.status:
            self.values[status.name] = {item.key: item.value for item in status.values}

    def _on_clock(self, message: Any) -> None:
        self.clock_ns = message.clock.sec * 1_000_000_000 + message.clock.nanosec

    def status(self, node: str) -> dict[str, str]:
        """The latest diagnostics values of `node` (name under the vehicle namespace)."""
        return self.values.get(f'{contract.NAMESPACE}/{node}', {})

    def poll(self, timeout_s: float = 0.0, callbacks: int = 100) -> None:
        """Run up to `callbacks` callbacks of what has arrived, waiting at most `timeout_s`."""
        self._executor.spin_once(timeout_sec=timeout_s)
        for _ in range(callbacks - 1):
            self._executor.spin_once(timeout_sec=0.0)

    def close(self) -> None:
        self._executor.shutdown()
        self._node.destroy_node()
        self._context.try_shutdown()


def graph_parameters(scenario_source: str, scenario: Any, observer_config: Any,
                     controller_config: Any, bag: Path, *, realtime: bool = False,
                     record: bool = True, telemetry: bool = False, replay: Path | None = None,
                     watchdog_timeout_s: float = 0.5) -> dict[str, dict[str, Any]]:
    """The resolved ROS parameters of every node of one graph run (scenario_source: packaged
    name or path; the configs are the validated dataclasses). Every node gets the graph's
    parameters (`source`, `record`, `realtime`), from which it builds the same topology.
    Telemetry: odometry from outside with the sensor-data QoS, the watchdog on. Replay: the
    bag `replay` takes the simulator's place."""
    from airship_sil.rundir import plain

    source_kind = 'telemetry' if telemetry else 'replay' if replay is not None else 'simulator'
    graph = {'source': source_kind, 'record': record, 'realtime': realtime}
    source = Path(scenario_source)
    scenario_source = str(source.resolve()) if source.is_file() else str(scenario_source)
    parameters = {
        'simulator': {**graph, 'scenario': scenario_source, 'duration_s': scenario.duration_s,
                      'seed': scenario.seed},
        'observer': {**graph, 'vehicle': str(scenario.vehicle), **plain(observer_config)},
        'controller': {**graph, 'vehicle': str(scenario.vehicle), **plain(controller_config)},
        'trajectory_generator': {**graph, 'scenario': scenario_source},
        'recorder': {'bag': str(bag), 'run_metadata': json.dumps({
            'scenario_source': scenario_source, 'scenario': scenario.name,
            'duration_s': scenario.duration_s, 'seed': scenario.seed,
            'controller': controller_config.kind, 'realtime': realtime,
            'source': 'telemetry' if telemetry else 'simulator'})},
    }
    if telemetry:
        parameters['observer'].update(odometry_qos='sensor_data')
        parameters['controller'].update(watchdog_timeout_s=watchdog_timeout_s)
        parameters['recorder']['odometry_qos'] = 'sensor_data'
    if telemetry or replay is not None:
        del parameters['simulator']
    if replay is not None:
        parameters['replay'] = {**graph, 'bag': str(replay)}
    return parameters
