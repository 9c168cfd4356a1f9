"""The graph's topology through the runtime with identity steps: the middleware's share.

The same topology, codecs, start barrier, join rules and executor as the real nodes; each step
answers with constant arrays. Run one node per process (`python benchmarks/null_ring.py NODE
STEPS --ros-args ...`) or all four in one (`composed`). The simulator prints
`steps_per_s=<figure>` when done.
"""

from __future__ import annotations

import sys
import time
from typing import Any, NoReturn

import numpy as np

from airship_msgs import contract
from airship_runtime.bus import LocalBus
from airship_runtime.ros import NodeRuntime, run
from airship_runtime.topology import topology

ZEROS = np.zeros(6)
#: What each topic carries in the ring: constant arrays of the contract's shapes (`constant`).
CONSTANT = {'eta': ZEROS, 'nu': ZEROS, 'lumped_uncertainty': ZEROS,
            'u': ZEROS, 'wrench': ZEROS, 'eta_dot': ZEROS, 'eta_ddot': ZEROS,
            'sliding_surface': ZEROS, 'tracking_error': ZEROS, 'eta_d': ZEROS,
            'saturated': np.zeros(6, dtype=bool)}


def constant(topic: contract.Topic) -> dict[str, np.ndarray]:
    """The ring's arrays for `topic`: CONSTANT and a per-axis std of its type's shape (12 for
    [eta, nu], 6 for the lumped uncertainty)."""
    return {**CONSTANT, 'std': np.zeros(12 if topic.type_name == 'nav_msgs/msg/Odometry' else 6)}


class IdentityStep:
    """A step that answers every input with constant outputs; as the source, it stops after
    `steps` steps and prints its rate."""

    kind = 'usmc'
    period_ns = 2_000_000

    def __init__(self, outputs: tuple[contract.Topic, ...], steps: int = 0) -> None:
        self._outputs = {topic.name: constant(topic) for topic in outputs}
        self._steps, self._k, self._started = steps, 0, 0.0

    def next_stamp(self, last: int | None) -> int:
        return 0 if last is None else last + self.period_ns

    def step(self, stamp: int, inputs: dict[str, Any]) -> dict[str, Any] | None:
        if self._steps:
            if self._k == 0:
                self._started = time.perf_counter()
            if self._k >= self._steps:
                print(f'steps_per_s={self._steps / (time.perf_counter() - self._started):.1f}',
                      flush=True)
                return None
            self._k += 1
        return self._outputs

    def status(self) -> dict[str, object]:
        return {}


def node(name: str, steps: int, bus: LocalBus | None) -> NodeRuntime:
    def make(settings: dict[str, Any]) -> IdentityStep:
        return IdentityStep(topology('simulator').node(name).outputs,
                            steps if name == 'simulator' else 0)
    return NodeRuntime(name, make, bus)


def main() -> NoReturn:
    role, steps = sys.argv[1], int(sys.argv[2])
    names = (['observer', 'controller', 'trajectory_generator', 'simulator'] if role == 'composed'
             else [role])
    bus = LocalBus(names) if role == 'composed' else None     # as airship_sil.compose
    run(lambda: [node(name, steps, bus) for name in names], sys.argv, bus)


if __name__ == '__main__':
    main()
