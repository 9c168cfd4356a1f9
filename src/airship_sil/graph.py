"""Runs the node graph: one process per node (or the loop composed in one), on a ROS domain id
of its own with discovery limited to this machine, and stops every process it started.

The runner itself is a small rclpy node that only listens to /diagnostics for progress.
"""

from __future__ import annotations

import contextlib
import ctypes
import fcntl
import functools
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from airship_msgs import contract
from airship_runtime.join import STALL_REPORT_S
from airship_runtime.scheduling import RT_PRIORITY_ENV
from airship_runtime.step import FAILURE_EXIT_CODE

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
#: The composed loop's option that composes the recorder in with it.
WITH_RECORDER = '--recorder'
#: The composed loop's options that put a replayed bag, or a vehicle outside (its telemetry),
#: in the simulator's place.
REPLAYED, TELEMETRY = '--replay', '--telemetry'


_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the runner dies, however it dies (Linux)."""
    ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


#: The Fast DDS profile of the graph's processes (see the file).
FASTDDS_PROFILES = Path(__file__).resolve().parents[1] / 'airship_runtime' / 'fastdds.xml'
#: How long the runner listens on its domain for another graph's nodes before it starts (s;
#: a busy graph is found within 1-2.5 s). What it misses, the start barrier catches: it wants
#: exactly the writers that the topology declares.
DISCOVERY_S = 2.0
#: The SCHED_FIFO priority of the graph's processes (0: the default scheduler). Low among
#: real-time priorities: the kernel's own threads keep theirs. On 2 cores it makes the lockstep
#: graph 1.3-1.5x as fast and takes the real-time loop's command latency p99 from 3.6 to 1.1-1.5
#: ms (README, Speed). The kernel keeps 5 % of each core for the other processes where it
#: throttles real-time threads (`/proc/sys/kernel/sched_rt_runtime_us`), and none where it does
#: not: a real-time loop that cannot keep up then stops itself (`airship_runtime.deadlines`).
RT_PRIORITY = 10
#: Default of the stall watchdog: the source's sim time has not advanced for this long (s).
STALL_TIMEOUT_S = 5.0
#: What rcutils writes before a log message: severity, time, logger name.
LOG_PREFIX = re.compile(r'^\[[A-Z]+\] \[[0-9.]+\] \[[^\]]+\]: ')
#: The stall watchdog before sim time has moved (the start barrier, the first steps): it stands
#: still this long (s). Generous: a fresh checkout's nodes compile numba's kernels first (about
#: 90 s of CPU on this machine; the setup compiles them ahead).
START_TIMEOUT_S = 300.0
#: When the graph is stopped early (a node died, a stall, a timeout), how long the recorder may
#: take to write what it has and close the bag once the loop has stopped (s): running below the
#: loop's priority it can lag by seconds of messages, and killed it leaves a bag only
#: `airship-sil recover` reads (2026-12-21: once in a test, at 1.5 s).
RECORDER_CLOSE_S = 10.0
#: Domain ids the runner picks from when none is given (tests use 100-219).
DEFAULT_DOMAIN_IDS = range(1, 100)
#: The range of ROS domain ids that Fast DDS can turn into ports.
DOMAIN_ID_RANGE = (0, 232)
#: On Ctrl-C, how long the loop, then the recorder, may take to stop (s).
INTERRUPT_GRACE_S = 5.0
LOCK_DIRECTORY = Path(tempfile.gettempdir()) / 'airship-sil-domains'


#: Set by `on_stop_signal` (Ctrl-C, SIGTERM).
STOP_REQUESTED = threading.Event()
#: Set while graphs start or are waited on (`deferred_stop`).
_DEFERRING = threading.Event()


def on_stop_signal(signum: int, frame: Any) -> None:
    """The CLI's SIGINT/SIGTERM handler. While graphs start or are waited on, it only asks for
    the stop, which the runner acts on at its next safe point (`stop_point`): a
    KeyboardInterrupt raised inside rclpy's C++ code (the listener's spin) comes out as a
    RuntimeError, and one inside an interpreter callback (the logging module's at-fork hook,
    as a node process starts) as a traceback on stderr. Elsewhere, or at a second signal, it
    raises KeyboardInterrupt at once."""
    first = not STOP_REQUESTED.is_set()
    STOP_REQUESTED.set()
    if not (_DEFERRING.is_set() and first):
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred_stop() -> Iterator[None]:
    """Within it, Ctrl-C and SIGTERM wait for the next `stop_point`."""
    _DEFERRING.set()
    try:
        yield
    finally:
        _DEFERRING.clear()


def stop_point() -> None:
    """KeyboardInterrupt if a stop was asked for: a safe point to act on Ctrl-C / SIGTERM."""
    if STOP_REQUESTED.is_set():
        raise KeyboardInterrupt


class GraphError(Exception):
    """A node of the graph died or the graph did not finish; the message names the node.
    `exit_code`: 1 for a failed run, 2 for bad input (a node refused its parameters, the
    domain is taken)."""

    def __init__(self, message: str, exit_code: int = 1) -> None:
        super().__init__(message)
        self.exit_code = exit_code
        #: The graph that failed, of several run at once (`wait_graphs` says which).
        self.graph: Graph | None = None


class DomainLock:
    """A ROS domain id held for one run on this machine (an exclusive `flock` on a file under
    LOCK_DIRECTORY, released when the run ends or its process dies)."""

    def __init__(self, domain_id: int, handle: Any) -> None:
        self.domain_id = domain_id
        self._handle = handle

    @classmethod
    def claim(cls, candidates: Iterable[int]) -> DomainLock:
        """The first free id of `candidates`; GraphError (exit 2) when none is."""
        LOCK_DIRECTORY.mkdir(parents=True, exist_ok=True)
        tried = []
        for domain_id in candidates:
            if not DOMAIN_ID_RANGE[0] <= domain_id <= DOMAIN_ID_RANGE[1]:
                raise GraphError(f'--domain-id: {domain_id}; allowed: {DOMAIN_ID_RANGE[0]} to '
                                 f'{DOMAIN_ID_RANGE[1]}', exit_code=2)
            handle = (LOCK_DIRECTORY / f'{domain_id}.lock').open('a+')
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                tried.append(domain_id)
                continue
            handle.truncate(0)
            handle.write(f'{os.getpid()}\n')
            handle.flush()
            return cls(domain_id, handle)
        named = ', '.join(map(str, tried[:5])) + (' ...' if len(tried) > 5 else '')
        raise GraphError(f'ROS domain {named}: in use by another airship-sil run on this machine '
                         '(give another --domain-id)', exit_code=2)

    def release(self) -> None:
        if not self._handle.closed:
            fcntl.flock(self._handle, fcntl.LOCK_UN)
            self._handle.close()


def claim_domain(domain_id: int | None) -> DomainLock:
    """The id asked for, or a free one of DEFAULT_DOMAIN_IDS (starting from the process id)."""
    if domain_id is not None:
        return DomainLock.claim([domain_id])
    start = os.getpid() % len(DEFAULT_DOMAIN_IDS)
    ids = list(DEFAULT_DOMAIN_IDS)
    return DomainLock.claim(ids[start:] + ids[:start])


#: Less free space than this (bytes) on the run directory's device: it is full.
DISK_FULL_BYTES = 1 << 20


def disk_full_note(directory: Path) -> str:
    """'the disk of DIRECTORY is full; ' when it has less than DISK_FULL_BYTES free (a node that
    cannot write dies without a word: its log cannot be written either), else ''."""
    try:
        free = shutil.disk_usage(directory).free
    except OSError:
        return ''
    return f'the disk of {directory} is full; ' if free < DISK_FULL_BYTES else ''


@dataclass
class NodeProcess:
    """One process of the graph and its log file."""

    name: str
    popen: subprocess.Popen[bytes]
    log_path: Path

    def error_line(self) -> str:
        """The node's one-line error (`error: ...`, printed on bad input), else its last line."""
        lines = self.log_path.read_text(errors='replace').splitlines()
        errors = [line for line in lines if line.startswith('error: ')]
        return (errors or lines or ['(no output)'])[-1].removeprefix('error: ')

    def last_message(self) -> str:
        """`error_line` without the log's severity, time and logger name."""
        return LOG_PREFIX.sub('', self.error_line())

    def last_lines(self, count: int = 12) -> str:
        lines = self.log_path.read_text(errors='replace').splitlines()
        return '\n'.join(f'    {line}' for line in lines[-count:]) or '    (no output)'


@dataclass
class GraphResult:
    """What one graph run left: its bag, the wall time of the loop and the processes' logs."""

    bag: Path
    wall_time_s: float
    logs: dict[str, Path] = field(default_factory=dict)


def graph_environment(domain_id: int, rt_priority: int = RT_PRIORITY) -> dict[str, str]:
    """The environment of every process: own domain id, discovery on localhost only, and the
    real-time priority each node asks for (0: the default scheduler)."""
    environment = dict(os.environ)
    environment.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                       PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0',
                       FASTRTPS_DEFAULT_PROFILES_FILE=str(FASTDDS_PROFILES),
                       **{RT_PRIORITY_ENV: str(rt_priority)})
    return environment


def parameter_file(path: Path, parameters: dict[str, dict[str, Any]]) -> Path:
    """Write a ROS parameter file: {node: {ros__parameters: ...}} under the vehicle namespace."""
    document = {f'{contract.NAMESPACE}/{node}': {'ros__parameters': values}
                for node, values in parameters.items()}
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


class Graph:
    """Starts the processes of one run and watches them until the simulator finishes.
    `rt_priority`: the processes' SCHED_FIFO priority (0: the default scheduler)."""

    def __init__(self, directory: Path, parameters_path: Path, domain_id: int, *,
                 compose: bool = False, record: bool = True, telemetry: bool = False,
                 replay: bool = False, stall_timeout_s: float = STALL_TIMEOUT_S,
                 start_timeout_s: float = START_TIMEOUT_S, rt_priority: int = RT_PRIORITY) -> None:
        self.stall_timeout_s = stall_timeout_s
        self.start_timeout_s = start_timeout_s
        self.listener: GraphListener | None = None
        self.directory = directory
        self.parameters_path = parameters_path
        self.domain_id = domain_id
        self.compose = compose
        self.record = record
        self.telemetry = telemetry
        self.replay = replay
        self.rt_priority = rt_priority
        self.environment = graph_environment(domain_id, rt_priority)
        self.processes: dict[str, NodeProcess] = {}
        #: Processes that did not stop within their grace and were killed.
        self.killed: list[str] = []
        #: Whether the loop ran to its last step and the graph was finished (`finish`).
        self.finished = False
        # The stall watch of `wait`: when it began, the source's last sim time (its text) and
        # when that last moved, and whether it has moved since the start.
        self._wait_start = self._advanced = 0.0
        self._sim_time: str | None = None
        self._armed = False
        self._source_cpu_s = 0.0

    def _start(self, name: str, module: str, options: tuple[str, ...] = ()) -> None:
        log_path = self.directory / 'logs' / f'{name}.log'
        log_path.parent.mkdir(parents=True, exist_ok=True)
        with log_path.open('wb') as log:
            popen = subprocess.Popen(
                [sys.executable, '-m', module, *options, '--ros-args', '--params-file',
                 str(self.parameters_path)],
                stdout=log, stderr=subprocess.STDOUT, env=self._environment_of(name),
                start_new_session=True,          # the runner alone decides when they stop
                preexec_fn=_die_with_parent)  # noqa: PLW1509 (one prctl call, before exec)
        self.processes[name] = NodeProcess(name, popen, log_path)

    def start(self) -> None:
        """Listen on the domain for DISCOVERY_S (GraphError, exit 2, if nodes of another graph
        are on it), then start the processes."""
        start_graphs([self])

    def _environment_of(self, name: str) -> dict[str, str]:
        """The environment of process `name`. Paced by the wall clock (real time, telemetry),
        the source (the simulator, a replayed bag), whose clock ticks and which takes the
        command, runs one real-time priority above the loop, and the recorder, off the command's
        path, one below: the loop then never waits for it, and it has the rest of the cores. In
        lockstep the loops (two at once) would take every core, so all share one priority and
        the recorder keeps up. A composed loop in lockstep never waits for another process, so
        it gains nothing from the priority and would leave the runner (SCHED_OTHER, which
        watches its progress) nothing of a core: it runs on the default scheduler."""
        if name == COMPOSED and not self._paced_by_wall_clock:
            return {**self.environment, RT_PRIORITY_ENV: '0'}
        if not self.rt_priority or not self._paced_by_wall_clock:
            return self.environment
        if name == 'recorder':
            return {**self.environment, RT_PRIORITY_ENV: str(max(1, self.rt_priority - 1))}
        if name == self.source:
            return {**self.environment, RT_PRIORITY_ENV: str(min(99, self.rt_priority + 1))}
        return self.environment

    @property
    def asks_rt_priority(self) -> bool:
        """Whether any of the graph's processes asks for a real-time priority."""
        return any(int(self._environment_of(name)[RT_PRIORITY_ENV]) for name in self.processes)

    @functools.cached_property
    def _recorder_parameters(self) -> dict[str, Any]:
        """The recorder's parameters in the parameter file (the graph parameters and the bag)."""
        document = yaml.safe_load(self.parameters_path.read_text())
        return document.get(f'{contract.NAMESPACE}/recorder', {}).get('ros__parameters', {})

    @property
    def _paced_by_wall_clock(self) -> bool:
        """Whether the graph parameters in the parameter file say real time or telemetry."""
        recorder = self._recorder_parameters
        return bool(recorder.get('realtime')) or recorder.get('source') == 'telemetry'

    def _refuse_foreign(self) -> None:
        """GraphError (exit 2) if the listener has found nodes of another graph."""
        assert self.listener is not None
        foreign = self.listener.graph_nodes()
        if foreign:
            self.listener.close()
            self.listener = None
            raise GraphError(f'ROS domain {self.domain_id}: nodes of another graph are on it '
                             f'({", ".join(foreign)}); give another --domain-id', exit_code=2)

    def _launch(self) -> None:
        """Start the processes."""
        if self.record and self._bag_holder == 'recorder':
            self._start('recorder', NODE_MODULES['recorder'])
        if self.compose:
            recorder = self.record and self._bag_holder == COMPOSED
            self._start(COMPOSED, COMPOSED_MODULE, (*((WITH_RECORDER,) if recorder else ()),
                                                    *((REPLAYED,) if self.replay else ()),
                                                    *((TELEMETRY,) if self.telemetry else ())))
        elif self.telemetry:                       # the vehicle outside takes the simulator's place
            for name in TELEMETRY_NODES:
                self._start(name, NODE_MODULES[name])
        elif self.replay:                          # a bag takes the simulator's place
            for name in REPLAY_NODES:
                self._start(name, NODE_MODULES[name])
        else:
            for name in LOOP_NODES:
                self._start(name, NODE_MODULES[name])

    @property
    def clock_owner(self) -> str | None:
        """The process whose exit ends the run (None in telemetry: it ends when stopped)."""
        if self.telemetry:
            return None
        return COMPOSED if self.compose else 'replay' if self.replay else 'simulator'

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

    @property
    def source(self) -> str | None:
        """The node that owns the clock (None in telemetry)."""
        return None if self.telemetry else 'replay' if self.replay else 'simulator'

    def waiting_chain(self) -> list[str]:
        """Who the stalled graph waits for, the source first: follow each node's recent
        `waiting_for` report to a node that waits for nobody (or has stopped reporting)."""
        assert self.listener is not None and self.source is not None
        chain = [self.source]
        while True:
            waiting_for = self.listener.recent(chain[-1], 2.5).get('waiting_for', '')
            following = next((name for name in waiting_for.split(',') if name), None)
            if following is None or following in chain:
                return chain
            chain.append(following)

    def wait(self, progress: Callable[[], None] | None = None, timeout_s: float | None = None
             ) -> float:
        """Until the clock owner exits (its wall time, s); GraphError if a node dies first, or
        if the source's sim time stands still for `start_timeout_s` before it has moved (each
        process's last log line said) or for `stall_timeout_s` after (naming the node waited
        for). In telemetry, until `timeout_s` has passed (no error then) or KeyboardInterrupt."""
        return wait_graphs([self], [progress], timeout_s)[0]

    def _begin_wait(self) -> None:
        # Armed once sim time has moved: the first steps may wait for numba's first compile
        # of a fresh checkout (seconds), which is no stall; until then `start_timeout_s`.
        self._wait_start = self._advanced = time.monotonic()
        self._sim_time, self._armed = None, False

    def _poll(self, timeout_s: float | None) -> float | None:
        """One look at the graph (see `wait`): its wall time (s) once the clock owner has
        exited, else None."""
        owner = self.processes.get(self.clock_owner) if self.clock_owner else None
        dead = self.failed()
        if dead is not None:
            self.stop(grace_s=1.5)
            code = dead.popen.returncode
            if code == 2:                      # it refused its parameters or the domain
                raise GraphError(f'node {dead.name}: {dead.error_line()}', exit_code=2)
            if code == FAILURE_EXIT_CODE:        # it stopped itself, and says why
                raise GraphError(f'node {dead.name}: {dead.error_line()}; {self._stopped_note()}')
            raise GraphError(f'node {dead.name} exited with code {code}; {self._stopped_note()}; '
                             f'the last line of its log {dead.log_path}: {dead.error_line()}')
        if self.listener is not None and self.source is not None:
            self.listener.poll(timeout_s=0.0, callbacks=50)
            source = self.listener.recent(self.source, 2 * STALL_REPORT_S)
            waited_s = float(source.get('waiting_s', 0.0))    # its own count, while waiting
            if source.get('sim_time_s', self._sim_time) != self._sim_time:
                self._armed = self._sim_time is not None
                self._sim_time, self._advanced = source['sim_time_s'], time.monotonic()
            elif self._source_ticked(owner):
                self._advanced = time.monotonic()
            still_s = max(waited_s, time.monotonic() - self._advanced)
            if not self._armed and still_s > self.start_timeout_s:
                said = '; '.join(f'{process.name}: {process.last_message()}'
                                 for process in self.processes.values())
                self.stop(grace_s=1.5)
                raise GraphError(f'the graph did not get going: sim time stood still for '
                                 f'{self.start_timeout_s:g} s before its first steps; the last '
                                 f'line of each log: {said}; {self._stopped_note()}')
            if self._armed and still_s > self.stall_timeout_s:
                chain = self.waiting_chain()
                # The loop has nothing left to save, and a node whose reader is gone would
                # wait for acknowledgements that never come: the loop is killed, the
                # recorder stopped (it closes the bag).
                for process in self.processes.values():
                    if process.name != self._bag_holder and process.popen.poll() is None:
                        process.popen.kill()
                        process.popen.wait()
                self.stop(grace_s=1.5)
                raise GraphError(f'the graph stalled at {self._sim_time} s of sim time: no step '
                                 f'for {self.stall_timeout_s:g} s; waiting for: '
                                 f'{" <- ".join(reversed(chain))}; {self._stopped_note()}')
        waited = time.monotonic() - self._wait_start
        if owner is not None and owner.popen.poll() == 0:
            return waited
        if owner is None and timeout_s is not None and waited > timeout_s:
            return waited
        if timeout_s is not None and waited > timeout_s:
            self.stop(grace_s=1.5)
            raise GraphError(f'the graph did not finish within {timeout_s:.0f} s (--timeout); '
                             f'the last line of the {owner.name} log: {owner.error_line()}')
        return None

    def run(self, progress: Callable[[], None] | None = None, timeout_s: float | None = None
            ) -> float:
        """Start, wait (see `wait`), finish; whatever happens, no process is left running."""
        return run_graphs([self], [progress], timeout_s)[0]

    def _source_ticked(self, owner: NodeProcess | None) -> bool:
        """In real time, whether the source's process has run for 50 ms of CPU since the last
        look (/proc). Its timer steps it whatever its inputs do, so that is progress: the runner,
        below the loop's priority, may see the source's diagnostics seconds late when the loop
        takes the cores, but the kernel counts the source's time all the same."""
        if owner is None or not self._recorder_parameters.get('realtime'):
            return False
        try:
            fields = Path(f'/proc/{owner.popen.pid}/stat').read_text().rsplit(')', 1)[1].split()
        except (OSError, IndexError):
            return False
        cpu_s = (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
        if cpu_s < self._source_cpu_s + 0.05:
            return False
        self._source_cpu_s = cpu_s
        return True

    def finish(self) -> None:
        """After the last step: stop the loop, then the recorder (it writes what it has left
        and closes the bag); a process that has not stopped within its grace is killed and
        named in `killed`."""
        self._stop_loop_then_recorder(loop_grace_s=15.0,   # they wait for the recorder's acks
                                      recorder_grace_s=20.0)
        self.finished = True

    def stop(self, grace_s: float = 1.5) -> None:
        """Stop every process still running (a node died, a stall, a timeout): the loop gets
        `grace_s`, then the recorder RECORDER_CLOSE_S to close the bag."""
        self._stop_loop_then_recorder(grace_s, RECORDER_CLOSE_S)
        if self.listener is not None:
            self.listener.close()
            self.listener = None

    def _stop_loop_then_recorder(self, loop_grace_s: float, recorder_grace_s: float) -> None:
        """SIGINT to the loop's processes, SIGKILL to those left after `loop_grace_s` (s); then
        the same to the recorder with `recorder_grace_s`, so that it writes the loop's last
        messages and closes the bag. Those killed are named in `killed`."""
        loop, holder = self._loop_and_bag_holder()
        self.killed += self._signal(loop, loop_grace_s)
        self.killed += self._signal(holder, recorder_grace_s)

    def _loop_and_bag_holder(self) -> tuple[list[NodeProcess], list[NodeProcess]]:
        """The loop's processes, and the one that writes the bag (none if none does)."""
        loop = [p for name, p in self.processes.items() if name != self._bag_holder]
        holder = [self.processes[self._bag_holder]] if self._bag_holder in self.processes else []
        return loop, holder

    @property
    def bag(self) -> Path | None:
        """The bag directory the graph records into (None if it records none)."""
        if not self.record or 'bag' not in self._recorder_parameters:
            return None
        return Path(self._recorder_parameters['bag'])

    @property
    def bag_closed(self) -> bool:
        """Whether its bag was closed (its metadata.yaml written)."""
        return self.bag is not None and (self.bag / 'metadata.yaml').exists()

    def unclosed_bag_note(self) -> str:
        """'its bag was not closed: ...; ' when the recorder died before closing the bag."""
        if self.bag is None or self.bag_closed or not self.bag.exists():
            return ''
        return f'its bag was not closed (`airship-sil recover {self.bag}` rescues its messages); '

    def _stopped_note(self) -> str:
        """'the graph was stopped' and what the stop left to know: a full disk, a bag that the
        recorder did not close (each note after a '; ')."""
        notes = f'{disk_full_note(self.directory)}{self.unclosed_bag_note()}'
        return f'the graph was stopped; {notes}'.removesuffix('; ')

    @property
    def _bag_holder(self) -> str:
        """The process whose recorder writes the bag: the recorder's, or the composed loop's.
        A vehicle's commands do not wait for the bag: in telemetry the recorder runs apart, one
        priority below the loop."""
        composed_loop = self.compose and not self.telemetry
        return COMPOSED if composed_loop and self.record else 'recorder'

    @staticmethod
    def _signal(processes: list[NodeProcess], grace_s: float) -> list[str]:
        """SIGINT, then SIGKILL after `grace_s` (s); the names of the processes killed."""
        return Graph._reap(Graph._interrupt(processes), time.monotonic() + grace_s)

    @staticmethod
    def _interrupt(processes: list[NodeProcess]) -> list[NodeProcess]:
        """SIGINT to those of `processes` still running; those."""
        running = [p for p in processes if p.popen.poll() is None]
        for process in running:
            process.popen.send_signal(signal.SIGINT)
        return running

    @staticmethod
    def _reap(running: list[NodeProcess], deadline: float) -> list[str]:
        """Wait for `running` until `deadline` (monotonic s), then SIGKILL the rest; the
        names of those killed."""
        killed = []
        for process in running:
            try:
                process.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                process.popen.kill()
                process.popen.wait()
                killed.append(process.name)
        return killed


def wait_graphs(graphs: list[Graph], progress: list[Callable[[], None] | None],
                timeout_s: float | None, on_done: Callable[[Graph], None] | None = None
                ) -> list[float]:
    """`Graph.wait` for several graphs at once (each its own domain): their wall times (s).
    `on_done` is called on each as it finishes; an error in one raises at once, naming the
    graph in its `graph` (the caller stops the others)."""
    with deferred_stop():
        for graph in graphs:
            graph._begin_wait()
        walls: dict[int, float] = {}
        while len(walls) < len(graphs):
            stop_point()
            for index, (graph, report) in enumerate(zip(graphs, progress)):
                if index in walls:
                    continue
                try:
                    wall_time_s = graph._poll(timeout_s)
                    if wall_time_s is not None:
                        walls[index] = wall_time_s
                        if on_done is not None:
                            on_done(graph)
                    elif report is not None:
                        report()
                except GraphError as error:
                    error.graph = graph
                    raise
            if len(walls) < len(graphs):
                time.sleep(0.05)
        return [walls[index] for index in range(len(graphs))]


def start_graphs(graphs: list[Graph]) -> None:
    """`Graph.start` for several graphs at once: they listen on their domains together."""
    with deferred_stop():
        for graph in graphs:
            graph.listener = GraphListener(graph.domain_id)
        deadline = time.monotonic() + DISCOVERY_S
        while time.monotonic() < deadline:
            stop_point()
            for graph in graphs:
                assert graph.listener is not None
                graph.listener.poll(timeout_s=0.05 / len(graphs))
        for graph in graphs:
            graph._refuse_foreign()
        for graph in graphs:
            stop_point()
            graph._launch()
        stop_point()


def run_graphs(graphs: list[Graph], progress: list[Callable[[], None] | None],
               timeout_s: float | None) -> list[float]:
    """Start the graphs, wait for them all, finish each as it ends (`Graph.run` for several at
    once); whatever happens, no process of any is left running."""
    try:
        start_graphs(graphs)
        try:
            return wait_graphs(graphs, progress, timeout_s, on_done=Graph.finish)
        except KeyboardInterrupt:
            # Ctrl-C, SIGTERM: every process at once. The loop's have INTERRUPT_GRACE_S; a bag's
            # writer then has RECORDER_CLOSE_S more to write what it holds (until 0.3 s of
            # silence) and close the bag.
            interrupted = time.monotonic()
            running = [(graph, *map(Graph._interrupt, graph._loop_and_bag_holder()))
                       for graph in graphs]
            for graph, loop, _ in running:
                graph.killed += Graph._reap(loop, interrupted + INTERRUPT_GRACE_S)
            for graph, _, holder in running:
                graph.killed += Graph._reap(holder, interrupted + INTERRUPT_GRACE_S
                                            + RECORDER_CLOSE_S)
            raise
    finally:
        for graph in graphs:
            graph.stop()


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
        self._node = rclpy.create_node(f'runner_{os.getpid()}_{id(self) % 10_000}',
                                       namespace=contract.NAMESPACE, context=self._context)
        self._node.create_subscription(DiagnosticArray, contract.DIAGNOSTICS.name,
                                       self._on_array, 10)
        if clock:
            self._node.create_subscription(Clock, contract.CLOCK.name, self._on_clock,
                                           ros_qos(contract.LOCKSTEP_QOS))
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self._node)
        self.values: dict[str, dict[str, str]] = {}
        self.received: dict[str, float] = {}
        self.clock_ns: int | None = None

    def _on_array(self, array: Any) -> None:
        for status in array.status:
            self.values[status.name] = {item.key: item.value for item in status.values}
            self.received[status.name] = time.monotonic()

    def recent(self, node: str, within_s: float) -> dict[str, str]:
        """The latest values of `node` if they arrived in the last `within_s` s, else {}."""
        name = f'{contract.NAMESPACE}/{node}'
        if time.monotonic() - self.received.get(name, -math.inf) > within_s:
            return {}
        return self.values.get(name, {})

    def graph_nodes(self) -> list[str]:
        """The nodes of a graph (the names a runner starts) on this domain, fully qualified."""
        return sorted(f'{namespace}/{name}'
                      for name, namespace in self._node.get_node_names_and_namespaces()
                      if namespace == contract.NAMESPACE and name in NODE_MODULES)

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


def resolved_run(scenario: Any, observer_config: Any, controller_config: Any) -> dict[str, Any]:
    """What a bag carries so that it alone says what was flown (`airship_sil.analysis.
    bag_scenario` reads it back): the resolved scenario, the text of its vehicle file (and
    waypoint file), and the resolved parameters of observer and controller."""
    from airship_model.config import packaged_or_path
    from airship_model.scenario import Waypoints
    from airship_sil.rundir import plain

    vehicle = packaged_or_path(scenario.vehicle, 'airship_model', 'vehicles')
    carried = {'resolved_scenario': plain(scenario), 'vehicle_yaml': vehicle.read_text(),
               'parameters': {'observer': plain(observer_config),
                              'controller': plain(controller_config)}}
    if isinstance(scenario.trajectory, Waypoints):
        carried['waypoints_csv'] = Path(scenario.trajectory.file).read_text()
    return carried


def graph_parameters(scenario_source: str, scenario: Any, observer_config: Any,
                     controller_config: Any, bag: Path, *, realtime: bool = False,
                     record: bool = True, telemetry: bool = False, replay: Path | None = None,
                     watchdog_timeout_s: float = 0.5) -> dict[str, dict[str, Any]]:
    """The resolved ROS parameters of every node of one graph run (scenario_source: packaged
    name or path; the configs are the validated dataclasses). Every node gets the graph's
    parameters (`source`, `record`, `realtime`, `retimed`), from which it builds the same
    topology.
    Telemetry: odometry from outside with the sensor-data QoS, the watchdog on. Replay: the
    bag `replay` takes the simulator's place."""
    from airship_sil.rundir import plain

    source_kind = 'telemetry' if telemetry else 'replay' if replay is not None else 'simulator'
    graph = {'source': source_kind, 'record': record, 'realtime': realtime,
             'retimed': scenario.reference_retiming.enabled}
    source = Path(scenario_source)
    scenario_source = str(source.resolve()) if source.is_file() else str(scenario_source)
    parameters = {
        'simulator': {**graph, 'scenario': scenario_source, 'duration_s': scenario.duration_s,
                      'seed': scenario.seed},
        'observer': {**graph, 'vehicle': str(scenario.vehicle), **plain(observer_config)},
        'controller': {**graph, 'vehicle': str(scenario.vehicle), **plain(controller_config)},
        'trajectory_generator': {**graph, 'scenario': scenario_source},
        'recorder': {**graph, 'bag': str(bag), 'run_metadata': json.dumps({
            'scenario_source': scenario_source, 'scenario': scenario.name,
            'duration_s': scenario.duration_s, 'seed': scenario.seed,
            'controller': controller_config.kind, 'realtime': realtime,
            'source': 'telemetry' if telemetry else 'simulator',
            **resolved_run(scenario, observer_config, controller_config)})},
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
