"""Bags of the graph: rosbag2 format version 9, MCAP storage, written with rosbags from raw CDR.

The message definitions travel inside the bag (standard types from rosbags' Jazzy store, ours
from the installed airship_msgs package), so that any ROS 2 tool or Foxglove can decode them.
Every contract message starts with a builtin_interfaces/Time (a header stamp or the clock), so
a message's sim time is read from its first eight bytes after the CDR encapsulation.
"""

from __future__ import annotations

import json
import struct
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Typestore

from airship_msgs import contract, convert
from airship_sil.loop import SIGNALS, RunLog

#: Where the interface package installs its .msg files (under the environment's prefix).
MSG_DIRECTORY = Path(sys.prefix) / 'share' / 'airship_msgs' / 'msg'

_LITTLE_ENDIAN_TIME = struct.Struct('<iI')
_BIG_ENDIAN_TIME = struct.Struct('>iI')


def typestore() -> Typestore:
    """rosbags' Jazzy types plus the airship_msgs types found in this environment."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(MSG_DIRECTORY.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'airship_msgs/msg/{path.stem}'))
    store.register(types)
    return store


def leading_stamp_ns(cdr: bytes | memoryview) -> int:
    """The builtin_interfaces/Time that opens a CDR message, in ns (byte 1 of the
    encapsulation header says the byte order: 0x01 little endian)."""
    layout = _LITTLE_ENDIAN_TIME if cdr[1] == 1 else _BIG_ENDIAN_TIME
    sec, nanosec = layout.unpack_from(cdr, 4)
    return sec * 1_000_000_000 + nanosec


class BagWriter:
    """One rosbag2 bag (version 9, MCAP) with one connection per topic, flushable mid-run."""

    def __init__(self, path: Path, topics: dict[str, str]) -> None:
        """Create the bag directory `path` (must not exist) with `topics`: name -> ROS type."""
        self.path = Path(path)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        store = typestore()
        self._connections = {name: self._writer.add_connection(name, type_name, typestore=store)
                             for name, type_name in topics.items()}
        self.counts = dict.fromkeys(topics, 0)

    def write(self, topic: str, stamp_ns: int, cdr: bytes | memoryview) -> None:
        """Append one serialized message stamped `stamp_ns` (sim time, ns)."""
        self._writer.write(self._connections[topic], stamp_ns, cdr)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Close the pending MCAP chunk and push it to the file, so that a crash loses nothing
        written before this call (rosbags otherwise holds up to 1 MiB in memory)."""
        storage = self._writer.storage
        if not storage.chunk.msgs:
            return
        storage.close_chunk()
        storage.bio.flush()

    def close(self, custom_data: dict[str, str] | None = None) -> None:
        """Write the MCAP summary and metadata.yaml (with `custom_data`)."""
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(key, value)
        self._writer.close()


class BagError(Exception):
    """A bag that cannot be read as a run of the graph; the message names the problem."""


#: The bag metadata key (custom data) holding the run's scenario, seed and controller (JSON).
RUN_METADATA_KEY = 'airship_sil.run'


#: A copy of the run description that the recorder writes into the bag directory at the start,
#: so that a bag whose recorder was killed (no metadata.yaml) still says what it holds.
RUN_METADATA_FILE = 'airship_sil_run.json'


def bag_metadata(path: Path) -> dict[str, Any]:
    """The run description the runner stored with the bag ({} if none): from metadata.yaml, or
    from the recorder's start-up copy if the bag was never closed."""
    path = Path(path)
    metadata = path / 'metadata.yaml'
    if not metadata.is_file():
        early = path / RUN_METADATA_FILE
        return json.loads(early.read_text()) if early.is_file() else {}
    try:
        information = yaml.safe_load(metadata.read_text())['rosbag2_bagfile_information']
        return json.loads((information.get('custom_data') or {}).get(RUN_METADATA_KEY, '{}'))
    except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
        raise BagError(f'{metadata}: unreadable bag metadata ({exc})') from None


def _topic_rows(reader: Reader, topic: str) -> list[tuple[int, bytes]]:
    connections = [c for c in reader.connections if c.topic == topic]
    if not connections:
        return []                      # (rosbags reads every topic when given none)
    try:
        return [(leading_stamp_ns(raw), raw) for _, _, raw in reader.messages(connections=connections)]
    except Exception as exc:                                  # rosbags raises several kinds
        raise BagError(f'{reader.path}: corrupt data in {topic} ({exc})') from exc


def read_run(path: Path, observation_points: dict[str, float],
             namespace: str = contract.NAMESPACE) -> RunLog:
    """The signals of one recorded run, one row per step of truth/odom, in the cores' frames
    (converted back through airship_msgs.convert, the same functions the nodes use). Steps a
    topic lacks are NaN; `extra['missing_steps']` counts them per topic; `extra['diagnostics']`
    holds the last /diagnostics values of each node."""
    from rclpy.serialization import deserialize_message

    def rows(topic: contract.Topic) -> tuple[np.ndarray, list[Any]]:
        items = _topic_rows(reader, topic.resolved(namespace))
        message_class = topic.message_class()
        return (np.array([ns for ns, _ in items], dtype=np.int64),
                [deserialize_message(raw, message_class) for _, raw in items])

    try:
        reader = Reader(Path(path))
        reader.open()
    except Exception as exc:                                  # rosbags raises several kinds
        raise BagError(f'{path}: cannot open the bag ({exc})') from exc
    try:
        steps_ns, truth = rows(contract.TRUTH_ODOM)
        if not truth:
            raise BagError(f'{path}: no {contract.TRUTH_ODOM.resolved(namespace)} messages')
        kind = 'unknown'
        signals = {name: np.full((len(truth), width), np.nan) for name, width in SIGNALS.items()}
        missing: dict[str, int] = {}

        def fill(topic: contract.Topic, unpack: Callable[[Any], dict[str, np.ndarray]]) -> None:
            stamps, messages = rows(topic)
            index = np.searchsorted(steps_ns, stamps)
            known = (index < len(steps_ns)) & (steps_ns[np.minimum(index, len(steps_ns) - 1)] == stamps)
            for row, message, ok in zip(index, messages, known):
                if ok:
                    for name, value in unpack(message).items():
                        signals[name][row] = value
            missing[topic.name] = int(len(steps_ns) - np.count_nonzero(known))

        def odometry(prefix: str) -> Callable[[Any], dict[str, np.ndarray]]:
            def unpack(message: Any) -> dict[str, np.ndarray]:
                _, eta, nu, _ = convert.odometry_arrays(message)
                return {f'{prefix}_eta': eta, f'{prefix}_nu': nu}
            return unpack

        def lumped(name: str) -> Callable[[Any], dict[str, np.ndarray]]:
            def unpack(message: Any) -> dict[str, np.ndarray]:
                _, value, covariance = convert.lumped_uncertainty_arrays(message)
                values = {name: value}
                if name.startswith('estimate'):
                    values[f'{name}_std'] = np.sqrt(np.maximum(np.diag(covariance), 0.0))
                return values
            return unpack

        def reference(message: Any) -> dict[str, np.ndarray]:
            _, eta, eta_dot, _ = convert.reference_arrays(message)
            return {'reference_eta': eta, 'reference_eta_dot': eta_dot}

        def controller_state(message: Any) -> dict[str, np.ndarray]:
            nonlocal kind
            kind = message.controller
            _, surface, error, eta_d, saturated = convert.controller_state_arrays(message)
            return {'sliding_surface': surface, 'tracking_error': error,
                    'controller_eta_d': eta_d, 'saturated': saturated}

        signals['t'][:, 0] = steps_ns / 1e9
        fill(contract.TRUTH_ODOM, odometry('true'))
        fill(contract.ODOM, odometry('measured'))
        fill(contract.ESTIMATE_ODOM, odometry('estimate'))
        fill(contract.TRUTH_LUMPED_UNCERTAINTY, lumped('true_lumped_uncertainty'))
        fill(contract.ESTIMATE_LUMPED_UNCERTAINTY, lumped('estimate_lumped_uncertainty'))
        fill(contract.REFERENCE, reference)
        fill(contract.ACTUATORS, lambda m: {'command': convert.actuator_array(m)[1]})
        fill(contract.APPLIED, lambda m: {'applied': convert.actuator_array(m)[1]})
        fill(contract.WRENCH, lambda m: {'wrench': convert.wrench_array(m)[1]})
        fill(contract.CONTROLLER_STATE, controller_state)
        diagnostics: dict[str, dict[str, str]] = {}
        for array in rows(contract.DIAGNOSTICS)[1]:
            for status in array.status:
                diagnostics[status.name] = {item.key: item.value for item in status.values}
    finally:
        reader.close()
    log = RunLog(kind, signals, observation_points)
    loop_wall_time = diagnostics.get(f'{namespace}/simulator', {}).get('wall_time_s')
    log.wall_time_s = float(loop_wall_time) if loop_wall_time is not None else 0.0
    log.extra['missing_steps'] = missing
    log.extra['diagnostics'] = diagnostics      # the last status of each node
    return log
