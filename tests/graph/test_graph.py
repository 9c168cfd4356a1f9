"""Integration tests of the node graph, asserting on what its topics carry (as recorded).

One multi-process graph and one composed graph of the same scenario run side by side on two
domain ids; their bags are compared with each other, with the contract and with the in-process
loop. A third graph re-times its reference (the trajectory generator then reads the observer's
estimates) and is compared with the in-process loop.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader

from airship_controller.trajectory import make_trajectory
from airship_model.scenario import load_scenario
from airship_msgs import contract
from airship_msgs.codec import message_class, stamp_ns
from airship_sil.bag import read_run
from airship_sil.loop import run_scenario
from airship_sil.runlog import SIGNALS

GUST = Path(__file__).with_name('gust.yaml')
GUST_RETIMED = Path(__file__).with_name('gust-retimed.yaml')
DURATION_S = 4.0
STEPS = 2000
STEP_NS = 2_000_000
LOOP_TOPICS = [topic for topic in contract.TOPICS if topic is not contract.DIAGNOSTICS]


def raw_messages(bag: Path) -> dict[str, list[bytes]]:
    """Topic (relative to the namespace, or absolute) -> CDR messages in arrival order."""
    by_topic: dict[str, list[bytes]] = defaultdict(list)
    names = {topic.resolved(): topic.name for topic in contract.TOPICS}
    with Reader(bag) as reader:
        for connection, _, raw in reader.messages():
            by_topic[names[connection.topic]].append(bytes(raw))
    return by_topic


@pytest.fixture(scope='module')
def runs(start_module_graph) -> dict[str, Path]:
    """The same scenario through the multi-process and the composed graph, in parallel."""
    graphs = {'multi_process': start_module_graph('multi_process', duration_s=DURATION_S),
              'composed': start_module_graph('composed', duration_s=DURATION_S, compose=True)}
    for graph in graphs.values():
        graph.wait(timeout_s=240)
    for graph in graphs.values():
        graph.finish()
    return {name: graph.directory / 'bag' for name, graph in graphs.items()}


@pytest.fixture(scope='module')
def messages(runs: dict[str, Path]) -> dict[str, dict[str, list[bytes]]]:
    return {name: raw_messages(bag) for name, bag in runs.items()}


def test_every_topic_at_500_hz_with_the_stamps_of_the_step(messages) -> None:
    for run in messages.values():
        expected = np.arange(STEPS, dtype=np.int64) * STEP_NS
        for topic in LOOP_TOPICS:
            stamps = np.array([stamp_ns(raw) for raw in run[topic.name]])
            assert len(stamps) == STEPS, topic.name           # every step, once (no cross-talk)
            np.testing.assert_array_equal(stamps, expected, err_msg=topic.name)
        assert run['/diagnostics'], 'no diagnostics'


def test_frames_and_units_follow_rep_103(messages) -> None:
    run = messages['multi_process']
    frames = {'odom': ('odom', 'base_link'), 'truth/odom': ('odom', 'base_link'),
              'estimate/odom': ('odom', 'base_link')}
    for name, (frame, child) in frames.items():
        odometry = deserialize_message(run[name][-1], message_class(contract.ODOM.type_name))
        assert (odometry.header.frame_id, odometry.child_frame_id) == (frame, child)
        position = odometry.pose.pose.position
        assert position.z == pytest.approx(50.0, abs=1.0)     # ENU: up is +z, 50 m altitude
        assert position.y == pytest.approx(5.0 * (DURATION_S - 0.002), abs=1.0)   # north leg
        assert odometry.twist.twist.linear.x == pytest.approx(5.0, abs=0.5)      # FLU: forward
    lumped = deserialize_message(run['estimate/lumped_uncertainty'][-1],
                                 message_class(contract.ESTIMATE_LUMPED_UNCERTAINTY.type_name))
    assert lumped.header.frame_id == 'base_link'
    reference = deserialize_message(run['reference'][-1],
                                    message_class(contract.REFERENCE.type_name))
    assert reference.header.frame_id == 'odom'


def test_tracking_and_lumped_uncertainty_estimate_within_bounds(runs) -> None:
    log = read_run(runs['multi_process'], {})
    t = log['t'][:, 0]
    horizontal = np.hypot(*(log['true_eta'][:, :2] - log['reference_eta'][:, :2]).T)
    assert horizontal.max() <= 3.0                    # the USMC bound of the paper test
    settled = t > 3.0                                  # wind fully on at 2.5 s, 0.5 s to settle
    truth = log['true_lumped_uncertainty'][settled]
    estimate = log['estimate_lumped_uncertainty'][settled]
    peak = np.abs(truth).max(axis=0)
    assert peak[:2].max() > 5.0                       # the wind step is there to be estimated
    strong = peak >= 0.1 * peak.max()
    rms = np.sqrt(np.mean((estimate - truth) ** 2, axis=0))
    assert np.all(rms[strong] <= 0.25 * peak[strong]), (rms, peak)


def test_graph_flies_as_the_in_process_loop(runs) -> None:
    scenario = load_scenario(GUST, duration_s=DURATION_S)
    in_process = run_scenario(scenario, 'usmc')
    graph = read_run(runs['multi_process'], make_trajectory(scenario.trajectory).observation_points)
    for name in SIGNALS:
        np.testing.assert_allclose(graph[name], in_process[name], rtol=0, atol=1e-9, err_msg=name)


def test_each_node_reports_the_time_its_steps_take(runs) -> None:
    """On /diagnostics, the wall time of each node's steps (and of the observer's prediction
    ahead, its only preparation) in its last period with steps: within one 2 ms period."""
    for name, bag in runs.items():
        diagnostics = read_run(bag, {}).extra['diagnostics']
        for node in ('simulator', 'observer', 'controller', 'trajectory_generator'):
            values = diagnostics[f'{contract.NAMESPACE}/{node}']
            mean, peak = float(values['step_time_mean_us']), float(values['step_time_max_us'])
            assert 0.0 < mean <= peak and mean < STEP_NS / 1e3, (name, node, values)
            assert ('prepare_time_mean_us' in values) == (node == 'observer'), (name, node)
        observer = diagnostics[f'{contract.NAMESPACE}/observer']
        assert 0.0 < float(observer['prepare_time_mean_us']) < STEP_NS / 1e3


def test_composed_graph_publishes_the_same_bytes(messages) -> None:
    for topic in LOOP_TOPICS:
        assert messages['composed'][topic.name] == messages['multi_process'][topic.name], topic.name


def test_a_retimed_graph_flies_as_the_in_process_loop(start_module_graph) -> None:
    graph = start_module_graph('retimed', duration_s=DURATION_S, scenario=GUST_RETIMED)
    graph.wait(timeout_s=240)
    graph.finish()
    scenario = load_scenario(GUST_RETIMED, duration_s=DURATION_S)
    flown = read_run(graph.directory / 'bag', {})
    in_process = run_scenario(scenario, 'usmc')
    for name in SIGNALS:
        np.testing.assert_allclose(flown[name], in_process[name], rtol=0, atol=1e-9, err_msg=name)
    speed = np.hypot(*flown['reference_eta_dot'][:, :2].T)
    assert speed[0] == pytest.approx(5.0) and speed[-1] < 4.8      # slowed (0.1 m/s^2 at most)
