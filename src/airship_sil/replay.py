"""The replay node: a recorded bag's /clock and odometry, played into a graph without simulator.

Lockstep, in the simulator's place (the topology's `replay` source): it publishes step k (the
recorded bytes of /clock and odom of that stamp) only when the command answering step k-1 has
arrived, and finishes after the command of the last step. Parameters: `bag` (the bag to play)
and the graph parameters of the runtime.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from rosbags.rosbag2 import Reader

from airship_msgs import contract, convert
from airship_msgs.codec import stamp_ns
from airship_runtime.step import ConfigError


def recorded_steps(bag: Path, namespace: str = contract.NAMESPACE
                   ) -> list[tuple[int, bytes, bytes]]:
    """(stamp ns, /clock CDR, odom CDR) of every step of `bag` that has both, in stamp order."""
    clock, odometry = contract.CLOCK.resolved(namespace), contract.ODOM.resolved(namespace)
    by_stamp: dict[int, dict[str, bytes]] = {}
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if c.topic in (clock, odometry)]
        for connection, _, raw in reader.messages(connections=connections):
            by_stamp.setdefault(stamp_ns(raw), {})[connection.topic] = bytes(raw)
    return [(ns, messages[clock], messages[odometry]) for ns, messages in sorted(by_stamp.items())
            if len(messages) == 2]


def recorded_commands(bag: Path, namespace: str = contract.NAMESPACE) -> dict[int, bytes]:
    """Stamp (ns) -> CDR of every control/actuators message of `bag`."""
    with Reader(bag) as reader:
        connections = [c for c in reader.connections
                       if c.topic == contract.ACTUATORS.resolved(namespace)]
        return {stamp_ns(raw): bytes(raw)
                for _, _, raw in reader.messages(connections=connections)} if connections else {}


def compare_commands(recorded: Path, replayed: Path) -> dict[str, object]:
    """Steps compared, whether the replayed commands are byte-identical to the recorded ones,
    and the largest difference per actuator (N, rad)."""
    from airship_model.vehicle import ACTUATOR_NAMES

    before, after = recorded_commands(recorded), recorded_commands(replayed)
    common = sorted(set(before) & set(after))
    difference = np.zeros(6)
    actuators = convert.topic_codec(contract.ACTUATORS)
    if common:
        u_before = actuators.decode_many([before[stamp] for stamp in common])['u']
        u_after = actuators.decode_many([after[stamp] for stamp in common])['u']
        difference = np.abs(u_after - u_before).max(axis=0)
    return {'steps': len(common), 'recorded_steps': len(before),
            'identical': bool(common) and len(common) == len(before) == len(after)
            and all(before[stamp] == after[stamp] for stamp in common),
            'max_abs_difference': dict(zip(ACTUATOR_NAMES, map(float, difference)))}


class ReplayStep:
    """A recorded bag as the graph's source: step k publishes the recorded bytes of /clock and
    odom of the k-th recorded stamp, once the command answering step k-1 is in."""

    def __init__(self, steps: list[tuple[int, bytes, bytes]]) -> None:
        self.steps = steps
        self.period_ns = steps[1][0] - steps[0][0] if len(steps) > 1 else 2_000_000
        self._index = {stamp: k for k, (stamp, _, _) in enumerate(steps)}
        self._replayed = 0

    @classmethod
    def from_parameters(cls, settings: dict[str, Any]) -> ReplayStep:
        if 'bag' not in settings:
            raise ConfigError('replay: parameter bag (the bag to play) is required')
        try:
            steps = recorded_steps(Path(settings['bag']))
        except Exception as exc:  # noqa: BLE001 (rosbags raises several kinds)
            raise ConfigError(f'replay: cannot read bag {settings["bag"]}: {exc}') from None
        if not steps:
            raise ConfigError(f'replay: bag {settings["bag"]} has no /clock and odometry to play')
        return cls(steps)

    def next_stamp(self, last: int | None) -> int:
        """The recorded stamp after `last`; past the end, one period later (the end)."""
        if last is None:
            return self.steps[0][0]
        k = self._index[last] + 1 if last in self._index else len(self.steps)
        return self.steps[k][0] if k < len(self.steps) else last + self.period_ns

    def step(self, stamp: int, inputs: dict[str, Any]) -> dict[str, Any] | None:
        k = self._index.get(stamp)
        if k is None:
            return None
        self._replayed = k + 1
        _, clock, odometry = self.steps[k]
        return {contract.CLOCK.name: clock, contract.ODOM.name: odometry}

    def status(self) -> dict[str, object]:
        return {'steps': len(self.steps), 'replayed': self._replayed}


def main() -> NoReturn:
    """Console entry: `python -m airship_sil.replay --ros-args --params-file FILE`."""
    from airship_runtime.ros import main as run_node

    run_node('replay', ReplayStep.from_parameters)


if __name__ == '__main__':
    main()
