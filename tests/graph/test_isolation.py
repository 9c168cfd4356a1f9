"""A graph keeps to its own ROS domain, and a graph that stops stepping is stopped and named.

- A second graph started on a domain where one runs is refused (exit 2, one line naming the
  domain) before any of its processes starts; the first flies on as if alone.
- A foreign publisher on one of the loop's inputs (a tool, a graph started at the same moment)
  makes the start barrier refuse: it wants exactly the writers the topology declares.
- A node that stops answering (SIGSTOP) stalls the loop: the runner kills the loop within the
  stall timeout plus 2 s, naming the node waited for, and the recorder closes the bag.
"""

from __future__ import annotations

import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from airship_controller.trajectory import make_trajectory
from airship_model.scenario import load_scenario
from airship_msgs import contract
from airship_msgs.codec import message_class
from airship_runtime.ros import ros_qos
from airship_sil.bag import read_run
from airship_sil.graph import RECORDER_CLOSE_S, Graph, GraphError
from airship_sil.loop import run_scenario
from airship_sil.runlog import SIGNALS

GUST = Path(__file__).with_name('gust.yaml')
DURATION_S = 3.0
STALL_TIMEOUT_S = 2.0


def wait_for_steps(graph: Graph, sim_time_s: float, timeout_s: float = 120.0) -> None:
    """Until the source's diagnostics report `sim_time_s` (or more)."""
    deadline = time.monotonic() + timeout_s
    while float(graph.listener.status('simulator').get('sim_time_s', -1.0)) < sim_time_s:
        assert time.monotonic() < deadline, 'the graph did not get going'
        assert graph.failed() is None, graph.failed().last_lines()
        graph.listener.poll(timeout_s=0.05, callbacks=50)


class ExitWatch:
    """When a process ended (killed, or reaped: its /proc entry a zombie or gone), seen from a
    thread of its own while the test's thread waits on the graph (monotonic s)."""

    def __init__(self, pid: int) -> None:
        self._stat = Path(f'/proc/{pid}/stat')
        self._ended: float | None = None
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _watch(self) -> None:
        while self._ended is None:
            try:
                state = self._stat.read_text().rsplit(')', 1)[1].split()[0]
            except (OSError, IndexError):
                state = 'gone'
            if state in ('Z', 'X', 'gone'):
                self._ended = time.monotonic()
            time.sleep(0.01)

    def after_s(self, since: float) -> float:
        """Seconds from `since` (monotonic s) to the end; waits up to 10 s for it."""
        self._thread.join(timeout=10.0)
        assert self._ended is not None, 'the process did not end'
        return self._ended - since


def test_a_second_graph_on_the_domain_is_refused_and_the_first_flies_on(start_graph) -> None:
    first = start_graph('first', duration_s=DURATION_S)
    wait_for_steps(first, 0.0)
    # The first graph's clock held while the second tries: a fast machine flies its 3 s in less
    # than the second's 2 s of listening, and its nodes would be gone (lockstep: the pause
    # changes no number).
    clock = first.processes['simulator'].popen
    clock.send_signal(signal.SIGSTOP)
    directory = first.directory.parent / 'second'
    directory.mkdir()
    parameters = directory / 'ros_parameters.yaml'           # its own bag: only the domain
    parameters.write_text(first.parameters_path.read_text().replace(    # may refuse it
        str(first.directory / 'bag'), str(directory / 'bag')))
    second = Graph(directory, parameters, first.domain_id)
    refused_from = time.monotonic()
    # The runner finds the first graph's nodes, or else the start barrier its writers: either
    # the start or the wait refuses.
    try:
        with pytest.raises(GraphError, match=f'ROS domain {first.domain_id}: ') as error:  # noqa: PT012
            second.start()
            second.wait(timeout_s=30)
    finally:
        second.stop()
        clock.send_signal(signal.SIGCONT)
    assert time.monotonic() - refused_from <= 10.0
    assert error.value.exit_code == 2 and '\n' not in str(error.value)
    first.wait(timeout_s=240)
    first.finish()
    scenario = load_scenario(GUST, duration_s=DURATION_S)
    alone = run_scenario(scenario, 'usmc')
    flown = read_run(first.directory / 'bag',
                     make_trajectory(scenario.trajectory).observation_points)
    for name in SIGNALS:
        np.testing.assert_allclose(flown[name], alone[name], rtol=0, atol=1e-9, err_msg=name)


def test_a_foreign_publisher_on_an_input_makes_the_barrier_refuse(start_graph, domain_ids) -> None:
    domain_id = domain_ids()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    intruder = rclpy.create_node('intruder', namespace=contract.NAMESPACE, context=context)
    intruder.create_publisher(message_class(contract.ACTUATORS.type_name), contract.ACTUATORS.name,
                              ros_qos(contract.LOCKSTEP_QOS))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(intruder)
    try:
        graph = start_graph('intruded', duration_s=DURATION_S, domain_id=domain_id)
        with pytest.raises(GraphError, match=f'ROS domain {domain_id}: /airship/control/actuators '
                                             'has 2 publishers where the graph has 1') as error:
            graph.wait(timeout_s=120)
        assert error.value.exit_code == 2
    finally:
        executor.shutdown()
        intruder.destroy_node()
        context.try_shutdown()


def test_a_stalled_node_stops_the_graph_and_is_named(start_graph) -> None:
    # Long enough that it is still flying when stopped, on a fast machine too.
    graph = start_graph('stalled', duration_s=600.0, stall_timeout_s=STALL_TIMEOUT_S)
    wait_for_steps(graph, 1.0)
    observer = graph.processes['observer'].popen
    observer.send_signal(signal.SIGSTOP)
    stalled_from = time.monotonic()
    killed = ExitWatch(observer.pid)
    try:
        with pytest.raises(GraphError, match=r'the graph stalled at .* waiting for: '
                                             r'observer <- controller <- simulator'):
            graph.wait(timeout_s=120)
        stopped_s = time.monotonic() - stalled_from
    finally:
        observer.send_signal(signal.SIGCONT)
    # The watch fires, and kills the loop, within the stall timeout and 2 s of polling; the
    # recorder then has RECORDER_CLOSE_S to write what it holds and close the bag.
    assert killed.after_s(stalled_from) <= STALL_TIMEOUT_S + 2.0
    assert stopped_s <= STALL_TIMEOUT_S + 2.0 + RECORDER_CLOSE_S
    assert graph.bag_closed
    assert all(process.popen.poll() is not None for process in graph.processes.values())
