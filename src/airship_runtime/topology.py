"""The graph's topology, declared once: each node's inputs, outputs and join rule.

A node steps at a stamp s when every `same` input stamped s is in and every `previous` input
stamped like the node's previous step (none before the first). A node without `same` inputs is a
source: it steps on its own clock (the simulator, a replayed bag). Start-barrier counts follow
from who reads and who writes each topic. Pure data: no rclpy.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

from airship_msgs import contract
from airship_msgs.contract import Qos, Topic

Join = Literal['same', 'previous']
Source = Literal['simulator', 'replay', 'telemetry']
SOURCES: tuple[Source, ...] = ('simulator', 'replay', 'telemetry')
#: The recorder's node name (it reads every topic; see `Topology.recorded`).
RECORDER = 'recorder'


@dataclass(frozen=True)
class Input:
    """One input of a node: the topic, how it joins a step, and the QoS of the subscription."""

    topic: Topic
    join: Join
    qos: Qos = contract.LOCKSTEP_QOS


@dataclass(frozen=True)
class NodeSpec:
    """A node of the graph: its name under the namespace, inputs and outputs (in publishing
    order)."""

    name: str
    inputs: tuple[Input, ...]
    outputs: tuple[Topic, ...]

    @functools.cached_property
    def is_source(self) -> bool:
        """Steps on its own clock (no input of the step's stamp)."""
        return not any(item.join == 'same' for item in self.inputs)


@dataclass(frozen=True)
class Topology:
    """The nodes of one graph; `external` topics come from outside it (a real vehicle), and a
    recorder, if any, reads every topic."""

    nodes: tuple[NodeSpec, ...]
    recorded: bool = False
    external: tuple[Topic, ...] = ()
    #: Real time (the source's clock is the wall clock) or telemetry: newest input wins.
    realtime: bool = False

    @property
    def newest_wins(self) -> bool:
        """Whether inputs join by 'newest wins' rather than lockstep."""
        return self.realtime or self.source is None

    def node(self, name: str) -> NodeSpec:
        """The spec of node `name` (KeyError naming the nodes otherwise)."""
        for spec in self.nodes:
            if spec.name == name:
                return spec
        raise KeyError(f'no node {name!r} in this graph; nodes: {[s.name for s in self.nodes]}')

    def readers(self, topic: Topic, besides: frozenset[str] = frozenset()) -> int:
        """Subscriptions to `topic` inside the graph (the recorder's included) by nodes not
        named in `besides`."""
        return (sum(any(item.topic == topic for item in spec.inputs) for spec in self.nodes
                    if spec.name not in besides)
                + int(self.recorded and RECORDER not in besides))

    def writers(self, topic: Topic) -> int:
        """Publishers of `topic` inside the graph."""
        return sum(topic in spec.outputs for spec in self.nodes)

    def required_writers(self, topic: Topic) -> int | None:
        """How many publishers a subscription to `topic` must match: the graph's writers, or
        None (any number) for a topic written from outside."""
        return None if topic in self.external else self.writers(topic)

    def writer_names(self, topic_name: str) -> tuple[str, ...]:
        """The nodes that publish the topic named `topic_name` (as in the specs; every node,
        the recorder included, publishes /diagnostics)."""
        if topic_name == contract.DIAGNOSTICS.name:
            return (*(spec.name for spec in self.nodes), *((RECORDER,) if self.recorded else ()))
        return tuple(spec.name for spec in self.nodes
                     if any(topic.name == topic_name for topic in spec.outputs))

    @property
    def source(self) -> NodeSpec | None:
        """The node that owns the clock (None in telemetry: the vehicle does)."""
        return next((spec for spec in self.nodes if spec.is_source), None)


def topology(source: Source = 'simulator', *, recorded: bool = False,
             odometry_qos: Qos = contract.SENSOR_QOS, realtime: bool = False,
             retimed: bool = False) -> Topology:
    """The graph of the control loop around `source`: the simulator, a replayed bag (its clock
    and odometry), or a real vehicle's odometry (telemetry: `odometry_qos`, the reference timed by
    the estimate of each accepted odometry). In real time, inputs keep only the newest sample.
    `retimed`: the trajectory generator re-times the path with the observer's estimates (of the
    previous step; in telemetry, of the same)."""
    loop_qos = contract.REALTIME_QOS if realtime or source == 'telemetry' else contract.LOCKSTEP_QOS
    odometry = Input(contract.ODOM, 'same', odometry_qos if source == 'telemetry' else loop_qos)
    observer = NodeSpec('observer', (odometry, Input(contract.ACTUATORS, 'previous', loop_qos)),
                        (contract.ESTIMATE_ODOM, contract.ESTIMATE_LUMPED_UNCERTAINTY))
    controller = NodeSpec('controller', tuple(Input(topic, 'same', loop_qos) for topic in (
        contract.ESTIMATE_ODOM, contract.ESTIMATE_LUMPED_UNCERTAINTY, contract.REFERENCE)),
        (contract.ACTUATORS, contract.WRENCH, contract.CONTROLLER_STATE))
    timing = contract.ESTIMATE_ODOM if source == 'telemetry' else contract.CLOCK
    estimates: tuple[Input, ...] = ()
    if retimed and source == 'telemetry':
        estimates = (Input(contract.ESTIMATE_LUMPED_UNCERTAINTY, 'same', loop_qos),)
    elif retimed:
        estimates = tuple(Input(topic, 'previous', loop_qos) for topic in (
            contract.ESTIMATE_ODOM, contract.ESTIMATE_LUMPED_UNCERTAINTY))
    trajectory = NodeSpec('trajectory_generator', (Input(timing, 'same', loop_qos), *estimates),
                          (contract.REFERENCE,))
    commands = (Input(contract.ACTUATORS, 'previous', loop_qos),)
    sources = {
        'simulator': (NodeSpec('simulator', commands, (
            contract.ODOM, contract.CLOCK, contract.TRUTH_ODOM,
            contract.TRUTH_LUMPED_UNCERTAINTY, contract.APPLIED)),),
        'replay': (NodeSpec('replay', commands, (contract.CLOCK, contract.ODOM)),),
        'telemetry': (),
    }
    return Topology((observer, trajectory, controller, *sources[source]), recorded,
                    (contract.ODOM,) if source == 'telemetry' else (), realtime)
