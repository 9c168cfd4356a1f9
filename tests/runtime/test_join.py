"""The join rule (the lockstep and newest-wins protocol) and the topology's counts."""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from airship_msgs import contract
from airship_runtime.join import Joiner
from airship_runtime.topology import topology

STEP = 2_000_000
SIMULATION = topology('simulator')


def test_the_controller_steps_once_per_stamp_whatever_the_delivery_order() -> None:
    inputs = [contract.ESTIMATE_ODOM.name, contract.ESTIMATE_LUMPED_UNCERTAINTY.name,
              contract.REFERENCE.name]
    for order in itertools.permutations(inputs):
        joiner = Joiner(SIMULATION.node('controller'))
        steps = []
        for stamp in (0, STEP):
            for name in order:
                steps += joiner.offer(name, stamp, {'from': name})
        assert [stamp for stamp, _ in steps] == [0, STEP]
        assert all(set(given) == set(inputs) for _, given in steps)


def test_the_observer_fuses_odometry_k_only_after_the_command_answering_k_minus_1() -> None:
    joiner = Joiner(SIMULATION.node('observer'))
    assert [s for s, _ in joiner.offer(contract.ODOM.name, 0, {})] == [0]     # first: no command
    assert joiner.offer(contract.ODOM.name, STEP, {}) == []                    # odometry 1 early
    assert joiner.offer(contract.ACTUATORS.name, STEP, {}) == []              # not the answer to 0
    (stamp, given), = joiner.offer(contract.ACTUATORS.name, 0, {'u': 'u0'})
    assert stamp == STEP and given[contract.ACTUATORS.name] == {'u': 'u0'}


def test_the_simulator_advances_only_on_the_command_of_its_last_step() -> None:
    joiner = Joiner(SIMULATION.node('simulator'), next_stamp=lambda last: 0 if last is None
                    else last + STEP)
    assert joiner.begin() == (0, {})
    assert joiner.offer(contract.ACTUATORS.name, STEP, {'u': 2}) == []         # answers step 1
    steps = joiner.offer(contract.ACTUATORS.name, 0, {'u': 1})                 # answers step 0
    assert steps == [(STEP, {contract.ACTUATORS.name: {'u': 1}}),
                     (2 * STEP, {contract.ACTUATORS.name: {'u': 2}})]


def test_newest_wins_drops_overtaken_and_late_inputs_and_counts_them() -> None:
    joiner = Joiner(topology('telemetry').node('controller'), newest_wins=True)
    joiner.offer(contract.ESTIMATE_ODOM.name, 0, {})                         # stamp 0 incomplete
    for name in (contract.ESTIMATE_ODOM.name, contract.ESTIMATE_LUMPED_UNCERTAINTY.name):
        assert joiner.offer(name, STEP, {}) == []
    assert [s for s, _ in joiner.offer(contract.REFERENCE.name, STEP, {})] == [STEP]
    assert joiner.overtaken == 1                                              # stamp 0 dropped
    assert joiner.offer(contract.ESTIMATE_ODOM.name, 0, {}) == [] and joiner.late == 1


def test_barrier_counts_follow_from_who_reads_what() -> None:
    recorded = topology('simulator', recorded=True)
    assert SIMULATION.readers(contract.ACTUATORS) == 2                        # plant and observer
    assert recorded.readers(contract.ACTUATORS) == 3
    assert SIMULATION.readers(contract.TRUTH_ODOM) == 0            # the loop never reads truth
    assert SIMULATION.readers(contract.CLOCK) == 1
    telemetry = topology('telemetry')
    assert telemetry.source is None and telemetry.newest_wins
    assert telemetry.writers(contract.ODOM) == 0                   # the vehicle is outside
    assert all(not spec.is_source for spec in telemetry.nodes)
    assert topology('replay').source.name == 'replay'


STEPS = 6
LOCKSTEP_NODES = ('observer', 'controller', 'trajectory_generator')


@settings(max_examples=200, deadline=None)
@given(name=st.sampled_from(LOCKSTEP_NODES), data=st.data())
def test_lockstep_joins_every_stamp_once_in_order_whatever_the_interleaving(name: str, data
                                                                           ) -> None:
    """Each topic arrives in stamp order (one reliable writer), the topics interleaved at random:
    the node steps at every stamp, in order, on the `same` inputs of that stamp and the
    `previous` inputs of the stamp before (none at the first)."""
    spec = SIMULATION.node(name)
    topics = [item.topic.name for item in spec.inputs]
    arrivals = data.draw(st.permutations([topic for topic in topics for _ in range(STEPS)]))
    joiner = Joiner(spec)
    sent = dict.fromkeys(topics, 0)
    steps = []
    for topic in arrivals:
        stamp = sent[topic] * STEP
        sent[topic] += 1
        steps += joiner.offer(topic, stamp, {'topic': topic, 'stamp': stamp})
    assert [stamp for stamp, _ in steps] == [k * STEP for k in range(STEPS)]
    for stamp, inputs in steps:
        expected = {item.topic.name: stamp if item.join == 'same' else stamp - STEP
                    for item in spec.inputs if item.join == 'same' or stamp > 0}
        assert {topic: arrays['stamp'] for topic, arrays in inputs.items()} == expected
    assert joiner.late == joiner.overtaken == 0

