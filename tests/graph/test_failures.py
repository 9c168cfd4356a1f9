"""The graph when something dies: the runner stops the rest, and the bag can be read."""

from __future__ import annotations

import os
import shutil
import signal
import time

import pytest
from rosbags.rosbag2 import Reader, ReaderError

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_msgs import contract
from airship_sil import graph as graph_module
from airship_sil.graph import (
    Graph,
    GraphError,
    GraphListener,
    disk_full_note,
    graph_parameters,
    parameter_file,
    run_graphs,
)
from airship_sil.recover import recover

STEP_NS = 2_000_000
LOOP_TOPICS = len(contract.TOPICS) - 1            # all but /diagnostics: one message per step
#: The sim time of a graph that the test stops or kills itself: longer than any test waits
#: (composed, 30 s of sim took 2.7 s on 2026-12-24's faster machine: the graph had finished
#: before a listener started after it had matched).
ENDED_BY_THE_TEST_S = 600.0


def wait_for_sim_time(graph, listener: GraphListener, t_s: float, timeout_s: float = 120) -> None:
    deadline = time.monotonic() + timeout_s
    while (listener.clock_ns or 0) < t_s * 1e9:
        assert time.monotonic() < deadline, 'the graph did not get going:\n' + '\n'.join(
            f'{name}:\n{process.last_lines(5)}' for name, process in graph.processes.items())
        assert graph.failed() is None, graph.failed().last_lines()
        listener.poll(timeout_s=0.05, callbacks=500)


def test_a_killed_node_stops_the_graph_and_the_bag_reads_back(start_graph) -> None:
    graph = start_graph('killed_controller', duration_s=ENDED_BY_THE_TEST_S)
    listener = GraphListener(graph.domain_id, clock=True)
    try:
        wait_for_sim_time(graph, listener, 1.0)
    finally:
        listener.close()
    graph.processes['controller'].popen.kill()
    killed = time.monotonic()
    with pytest.raises(GraphError, match='node controller exited with code -9') as error:
        graph.wait(timeout_s=60)
    assert time.monotonic() - killed <= 12.0          # the loop 1.5 s, the recorder's close 10 s
    assert all(process.popen.poll() is not None for process in graph.processes.values())
    assert 'recorder' not in graph.killed             # it closed the bag itself
    assert 'the last line of its log' in str(error.value) and '\n' not in str(error.value)
    with Reader(graph.directory / 'bag') as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts[contract.ODOM.resolved()] >= 500     # at least the first second


def test_a_graph_that_never_starts_is_stopped_saying_what_its_nodes_last_said(start_graph) -> None:
    """A node frozen at once (SIGSTOP): the others wait at the start barrier for it; after the
    start timeout the runner stops the graph, in one line with each process's last log line."""
    graph = start_graph('never_starts', duration_s=ENDED_BY_THE_TEST_S, start_timeout_s=15.0)
    frozen = graph.processes['trajectory_generator']
    os.kill(frozen.popen.pid, signal.SIGSTOP)
    began = time.monotonic()
    expected = 'did not get going: sim time stood still for 15 s'
    with pytest.raises(GraphError, match=expected) as error:
        graph.wait(timeout_s=120)
    assert 15.0 <= time.monotonic() - began <= 15.0 + 12.0   # the loop 1.5 s, the recorder 10 s
    message = str(error.value)
    assert '\n' not in message and 'trajectory_generator: ' in message
    assert 'simulator: waiting for: /clock: 1/2 subscriptions' in message   # the frozen one's
    assert all(process.popen.poll() is not None for process in graph.processes.values())


def test_a_composed_loop_killed_with_its_recorder_names_the_unclosed_bag_and_recover_reads_it(
        start_graph, tmp_path) -> None:
    """Composed, the recorder shares the loop's process: killed together, the bag has no
    metadata, and the error says how to rescue it."""
    graph = start_graph('killed_composed', duration_s=ENDED_BY_THE_TEST_S, compose=True)
    listener = GraphListener(graph.domain_id, clock=True)
    try:
        wait_for_sim_time(graph, listener, 2.0)
    finally:
        listener.close()
    assert set(graph.processes) == {graph_module.COMPOSED}      # the recorder is inside it
    graph.processes[graph_module.COMPOSED].popen.kill()
    with pytest.raises(GraphError, match='node loop exited with code -9') as error:
        graph.wait(timeout_s=60)
    bag = graph.directory / 'bag'
    assert f'its bag was not closed (`airship-sil recover {bag}`' in str(error.value)
    recovery = recover(bag, tmp_path / 'recovered')
    flushed_steps = 1.0 / 0.002                    # the flushes of at least its first second
    assert recovery.messages[contract.ODOM.resolved()] >= flushed_steps
    assert recovery.messages[contract.CONTROLLER_STATE.resolved()] >= flushed_steps


def test_a_tool_that_subscribes_mid_run_gets_the_composed_graphs_topics(start_graph) -> None:
    """Composed, a topic goes through the middleware only while a reader outside the process is
    matched (the publishers' matched events keep the count): one that comes late gets it."""
    graph = start_graph('late_reader', duration_s=ENDED_BY_THE_TEST_S, compose=True)
    watcher = GraphListener(graph.domain_id)            # /diagnostics only, as the runner's
    try:
        deadline = time.monotonic() + 120
        while float(watcher.status('simulator').get('sim_time_s', -1)) < 2.0:
            assert time.monotonic() < deadline and graph.failed() is None, 'no progress'
            watcher.poll(timeout_s=0.05, callbacks=50)
    finally:
        watcher.close()
    late = GraphListener(graph.domain_id, clock=True)   # /clock had no reader until now
    try:
        wait_for_sim_time(graph, late, 4.0)
    finally:
        late.close()
        graph.stop()
    assert late.clock_ns >= 4e9


def test_messages_of_a_recorder_killed_with_sigkill_are_recovered(start_graph, tmp_path) -> None:
    """The loop is frozen first (SIGSTOP) so that what was published before the kill is known
    exactly and has reached the recorder; the idle flush is off, so what the recorder holds in
    memory (up to one flush period, 0.02 s here) is lost as in a crash mid-stream."""
    graph = start_graph('killed_recorder', duration_s=ENDED_BY_THE_TEST_S,
                        recorder={'idle_flush_s': 0.0, 'flush_period_s': 0.02})
    listener = GraphListener(graph.domain_id, clock=True)
    simulator = graph.processes['simulator'].popen
    try:
        wait_for_sim_time(graph, listener, 4.0)
        simulator.send_signal(signal.SIGSTOP)
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            listener.poll(timeout_s=0.05, callbacks=500)
        published_steps = listener.clock_ns // STEP_NS + 1
        graph.processes['recorder'].popen.send_signal(signal.SIGKILL)
    finally:
        simulator.send_signal(signal.SIGCONT)
        listener.close()
    with pytest.raises(GraphError, match='node recorder exited'):
        graph.wait(timeout_s=60)
    with pytest.raises((ReaderError, FileNotFoundError)):   # no summary, or no metadata.yaml
        Reader(graph.directory / 'bag').open()         # yet: rosbags refuses it either way
    recovery = recover(graph.directory / 'bag', tmp_path / 'recovered')
    loop_messages = recovery.total - recovery.messages[contract.DIAGNOSTICS.resolved()]
    assert loop_messages >= 0.99 * published_steps * LOOP_TOPICS, (loop_messages, published_steps)
    with Reader(tmp_path / 'recovered') as reader:
        assert reader.message_count == recovery.total


def test_a_node_that_died_on_a_full_disk_is_said_to_have(tmp_path, monkeypatch) -> None:
    """Its log is empty (it could not write that either): the error names the full disk."""
    def usage(free: int):
        return lambda _path: shutil._ntuple_diskusage(total=1 << 30, used=(1 << 30) - free,
                                                      free=free)
    monkeypatch.setattr(graph_module.shutil, 'disk_usage', usage(4096))
    assert disk_full_note(tmp_path) == f'the disk of {tmp_path} is full; '
    monkeypatch.setattr(graph_module.shutil, 'disk_usage', usage(graph_module.DISK_FULL_BYTES))
    assert disk_full_note(tmp_path) == ''


def test_a_node_that_fails_in_one_of_two_graphs_at_once_stops_both(tmp_path, domain_ids) -> None:
    graphs = []
    for name in ('refused', 'sound'):
        directory = tmp_path / name
        directory.mkdir()
        scenario = load_scenario('paper', duration_s=30.0)
        parameters = graph_parameters('paper', scenario, load_observer_config(),
                                      load_controller_config(kind='usmc'), directory / 'bag')
        if name == 'refused':
            parameters['controller']['kind'] = 'pid'               # not a controller it knows
        graphs.append(Graph(directory, parameter_file(directory / 'ros_parameters.yaml',
                                                      parameters), domain_ids()))
    try:
        with pytest.raises(GraphError, match='node controller: ') as error:
            run_graphs(graphs, [None, None], timeout_s=120)
        assert error.value.exit_code == 2
        for graph in graphs:                                   # nothing of either is left
            assert graph.processes and all(process.popen.poll() is not None
                                           for process in graph.processes.values())
        assert graphs[1].listener is None
    finally:
        for graph in graphs:
            graph.stop()
