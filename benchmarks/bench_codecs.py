"""Cost of the contract's codecs per message: encode (core arrays -> CDR), decode (CDR -> core
arrays, with the checks a receiving node makes) and `carried` (what the in-process loop does
instead of both), for every topic the loop writes, on the outputs of a real step.

Writes benchmarks/results/codecs.json. Run: .venv/bin/python benchmarks/bench_codecs.py
"""

from __future__ import annotations

import functools
import timeit
from typing import Any

from results_file import write_results

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_msgs.convert import topic_codec
from airship_runtime.inprocess import run_in_process
from airship_runtime.step import Step, message_kind
from airship_runtime.topology import topology
from airship_sil.loop import loop_steps

CALLS = 20_000
REPEATS = 3
#: The step whose outputs are measured (s into the paper scenario: flying, not at rest).
AT_S = 5.0


class Recording:
    """A step that keeps the outputs (as the node makes them, before any codec) of its step at
    `stamp`."""

    def __init__(self, step: Step, stamp: int, outputs: dict[str, Any]) -> None:
        self._step, self._stamp, self._outputs = step, stamp, outputs

    def __getattr__(self, name: str) -> Any:
        return getattr(self._step, name)

    def step(self, stamp: int, inputs: dict[str, Any]) -> Any:
        outputs = self._step.step(stamp, inputs)
        if stamp == self._stamp and outputs is not None:
            self._outputs.update(outputs)
        return outputs


def microseconds(call: Any) -> float:
    """Best of REPEATS timings of CALLS calls, us a call."""
    return min(timeit.repeat(call, number=CALLS, repeat=REPEATS)) / CALLS * 1e6


def main() -> None:
    scenario = load_scenario('paper', duration_s=AT_S + 0.01)
    steps = loop_steps(scenario, load_controller_config(kind='usmc'), load_observer_config())
    stamp = round(AT_S / scenario.step_s) * round(scenario.step_s * 1e9)
    outputs: dict[str, Any] = {}
    graph = topology('simulator')
    run_in_process(graph, {name: Recording(step, stamp, outputs) for name, step in steps.items()})
    figures: dict[str, dict[str, float]] = {}
    for spec in graph.nodes:
        for topic in spec.outputs:
            codec = topic_codec(topic, message_kind(steps[spec.name]))
            arrays = outputs[topic.name]
            data = codec.encode(stamp, arrays)
            calls = {'encode_us': functools.partial(codec.encode, stamp, arrays),
                     'decode_us': functools.partial(codec.decode, data),
                     'carried_us': functools.partial(codec.carried, arrays)}
            figures[topic.name] = {'type': topic.type_name, 'bytes': len(data)} | {
                name: round(microseconds(call), 2) for name, call in calls.items()}
    write_results('codecs', {'calls': CALLS, 'repeats': REPEATS, 'at_s': AT_S, 'topics': figures})


if __name__ == '__main__':
    main()
