"""Bags of the graph: rosbag2 format version 9, MCAP storage, written with rosbags from raw CDR.

The message definitions travel inside the bag (standard types from rosbags' Jazzy store, ours
from the installed airship_msgs package), so that any ROS 2 tool or Foxglove can decode them.
Every contract message starts with a builtin_interfaces/Time (a header stamp or the clock), so
a message's sim time is read from its first eight bytes after the CDR encapsulation
(`airship_msgs.codec.stamp_ns`); topics are decoded with the contract's codecs.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from airship_msgs.codec import CodecError, decode_tree, message_class, stamp_ns
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from airship_msgs import contract, convert
from airship_sil.loop import SIGNALS, SOURCES_OF_SIGNALS, RunLog, wrap_pose_angles

#: Where the interface package installs its .msg files (under the environment's prefix).
MSG_DIRECTORY = Path(sys.prefix) / 'share' / 'airship_msgs' / 'msg'

def typestore() -> Typestore:
    """rosbags' Jazzy types plus the airship_msgs types found in this environment."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(MSG_DIRECTORY.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'airship_msgs/msg/{path.stem}'))
    store.register(types)
    return store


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


def read_run(path: Path, observation_points: dict[str, float],
             namespace: str = contract.NAMESPACE) -> RunLog:
    """The signals of one recorded run, one row per step of truth/odom, in the cores' frames
    (converted back through the airship_msgs.convert functions the nodes use, one call per
    topic). Steps a topic lacks are NaN; `extra['missing_steps']` counts them per topic;
    `extra['diagnostics']` holds the last /diagnostics values of each node."""
    try:
        reader = Reader(Path(path))
        reader.open()
    except Exception as exc:                                  # rosbags raises several kinds
        raise BagError(f'{path}: cannot open the bag ({exc})') from exc
    names = {topic.resolved(namespace): topic.name for topic in contract.TOPICS}
    rows: dict[str, list[tuple[int, bytes]]] = {topic.name: [] for topic in contract.TOPICS}
    try:                                        # one pass: rosbags scans every chunk per query
        for connection, _, raw in reader.messages():
            if connection.topic in names:
                rows[names[connection.topic]].append((stamp_ns(raw), bytes(raw)))
    except Exception as exc:                                  # rosbags raises several kinds
        raise BagError(f'{path}: corrupt data ({exc})') from exc
    finally:
        reader.close()
    truth = rows[contract.TRUTH_ODOM.name]
    if not truth:
        raise BagError(f'{path}: no {contract.TRUTH_ODOM.resolved(namespace)} messages')
    steps_ns = np.array([ns for ns, _ in truth], dtype=np.int64)
    signals = {name: np.full((len(truth), width), np.nan) for name, width in SIGNALS.items()}
    signals['t'][:, 0] = steps_ns / 1e9
    states = rows[contract.CONTROLLER_STATE.name]
    kind = (decode_tree(message_class(contract.CONTROLLER_STATE.type_name), states[0][1])['controller']
            if states else 'unknown')
    missing: dict[str, int] = {}
    decoded: dict[str, tuple[np.ndarray, dict[str, np.ndarray]]] = {}
    for topic in contract.TOPICS:
        if topic is contract.DIAGNOSTICS:
            continue
        items = rows[topic.name]
        stamps = np.array([ns for ns, _ in items], dtype=np.int64)
        index = np.searchsorted(steps_ns, stamps)
        known = (index < len(steps_ns)) & (steps_ns[np.minimum(index, len(steps_ns) - 1)] == stamps)
        missing[topic.name] = int(len(steps_ns) - len(np.unique(stamps[known])))   # repeats once
        if items:
            try:
                arrays = convert.topic_codec(topic, kind).decode_many([raw for _, raw in items])
            except CodecError as exc:
                raise BagError(f'{path}: {topic.resolved(namespace)}: {exc}') from None
            decoded[topic.name] = (index[known], {key: values[known] for key, values in arrays.items()})
    for signal, (topic_name, key) in SOURCES_OF_SIGNALS.items():
        if topic_name in decoded:
            rows_of_steps, arrays = decoded[topic_name]
            signals[signal][rows_of_steps] = arrays[key]
    wrap_pose_angles(signals)
    diagnostics: dict[str, dict[str, str]] = {}
    for _, raw in rows[contract.DIAGNOSTICS.name]:
        try:
            statuses = convert.decode_diagnostics(raw)
        except CodecError as exc:
            raise BagError(f'{path}: /diagnostics: {exc}') from None
        diagnostics.update({name: values for name, values in statuses.items()
                            if values['message'] != contract.READY_STATUS})
    log = RunLog(kind, signals, observation_points)
    observer = diagnostics.get(f'{namespace}/observer', {})
    log.covariance_resets = int(observer.get('covariance_resets', 0))
    log.extra['rejected_odometry'] = sum(int(value) for key, value in observer.items()
                                         if key.startswith('rejected_'))
    loop_wall_time = diagnostics.get(f'{namespace}/simulator', {}).get('wall_time_s')
    log.wall_time_s = float(loop_wall_time) if loop_wall_time is not None else 0.0
    log.extra['missing_steps'] = missing
    log.extra['diagnostics'] = diagnostics      # the last status of each node
    return log


def write_run_bag(log: RunLog, path: Path, run_metadata: dict[str, Any],
                  skip: tuple[contract.Topic, ...] = (), steps: int | None = None) -> Path:
    """Write the signals of an in-process run as the graph would have published them (through
    the contract's codecs), into a bag like the recorder's; `skip` leaves topics out, `steps`
    only the first steps."""
    topics = [topic for topic in contract.TOPICS if topic not in skip and topic is not contract.DIAGNOSTICS]
    writer = BagWriter(path, {topic.resolved(): topic.type_name for topic in topics})
    by_topic: dict[str, dict[str, str]] = {}
    for signal, (topic_name, key) in SOURCES_OF_SIGNALS.items():
        by_topic.setdefault(topic_name, {})[key] = signal
    for k in range(len(log['t']) if steps is None else steps):
        stamp = round(float(log['t'][k, 0]) * 1e9)
        for topic in topics:
            arrays = {key: log[signal][k] for key, signal in by_topic.get(topic.name, {}).items()}
            arrays.setdefault('eta_ddot', np.zeros(6))           # the log keeps no eta_ddot
            if topic is contract.CONTROLLER_STATE:
                arrays['saturated'] = arrays['saturated'].astype(bool)
            writer.write(topic.resolved(), stamp,
                         convert.topic_codec(topic, log.controller).encode(stamp, arrays))
        if k % 10 == 0:
            writer.flush()
    (path / RUN_METADATA_FILE).write_text(json.dumps(run_metadata) + '\n')
    writer.close({RUN_METADATA_KEY: json.dumps(run_metadata)})
    return path
