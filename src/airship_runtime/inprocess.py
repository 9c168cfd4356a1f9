"""The graph in one process without ROS: the same steps and join rules, no bytes.

Each output goes straight to the joiners of the nodes that read its topic (the topology says
which), in first-in first-out order, so a run is deterministic. A topic that a node reads goes
through its message's fields first (`MessageCodec.carried`: what decoding the encoded message
gives, the Euler angles through a quaternion, without making the bytes), so each node gets the
numbers it gets in the graph, to the last bit, and the run is the graph's. (Without it the
quaternion's round-off, 1e-16, grew to 1.6e-9 N in the tail rotor within 4 s.) The topics no
node reads skip that. `on_output(topic, stamp, arrays)` sees every output, as the recorder
would.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from airship_msgs.convert import topic_codec
from airship_runtime.join import Arrays, Joiner
from airship_runtime.step import Step, message_kind
from airship_runtime.topology import Topology

Output = Callable[[str, int, Arrays], None]


def run_in_process(topology: Topology, steps: dict[str, Step], on_output: Output | None = None
                   ) -> int:
    """Run the lockstep graph until its source finishes; the number of source steps."""
    source = topology.source
    if source is None:
        raise ValueError('an in-process graph needs a source (the simulator or a replay)')
    joiners = {spec.name: Joiner(spec, next_stamp=getattr(steps[spec.name], 'next_stamp',
                                                          lambda _: 0))
               for spec in topology.nodes}
    readers = {topic.name: [spec.name for spec in topology.nodes
                            if any(item.topic == topic for item in spec.inputs)]
               for spec in topology.nodes for topic in spec.outputs}
    specs = {spec.name: spec for spec in topology.nodes}
    carriers = {topic.name: topic_codec(topic, message_kind(steps[spec.name]))
                for spec in topology.nodes for topic in spec.outputs if readers[topic.name]}
    queue = deque([(source.name, *joiners[source.name].begin())])
    source_steps = 0
    while queue:
        name, stamp, inputs = queue.popleft()
        outputs = steps[name].step(stamp, inputs)
        if outputs is None:
            return source_steps
        source_steps += name == source.name
        for topic in specs[name].outputs:
            arrays = outputs[topic.name]
            if topic.name in carriers:
                arrays = carriers[topic.name].carried(arrays)
            if on_output is not None:
                on_output(topic.name, stamp, arrays)
            for reader in readers[topic.name]:
                ready = joiners[reader].offer(topic.name, stamp, arrays)
                queue.extend((reader, *inputs) for inputs in ready)
    raise RuntimeError('the in-process graph stalled: a join waits for an input no node makes')
