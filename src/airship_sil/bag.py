"""Bags of the graph: rosbag2 format version 9, MCAP storage, written with rosbags from raw CDR.

The message definitions travel inside the bag (standard types from rosbags' Jazzy store, ours
from the installed airship_msgs package), so that any ROS 2 tool or Foxglove can decode them.
Every contract message starts with a builtin_interfaces/Time (a header stamp or the clock), so
a message's sim time is read from its first eight bytes after the CDR encapsulation
(`airship_msgs.codec.stamp_ns`); topics are decoded with the contract's codecs.
"""

from __future__ import annotations

import base64
import json
import sys
import zlib
from pathlib import Path
from typing import Any, ClassVar, cast

import numpy as np
import yaml
from rosbags.interfaces import Connection, MessageDefinitionFormat
from rosbags.rosbag2 import CompressionMode, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from airship_msgs import contract, convert
from airship_msgs.codec import CodecError, decode_tree, message_class
from airship_sil.chunks import ChunkError, read_topics
from airship_sil.mcap_writer import ChunkedMcapWriter
from airship_sil.runlog import SIGNALS, SOURCES_OF_SIGNALS, RunLog, wrap_pose_angles

#: Uncompressed size at which the writer closes a chunk (bytes); the recorder also closes one
#: every flush period.
CHUNK_BYTES = 1 << 20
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


class ChunkedMcapStorage:
    """rosbags' storage-writer protocol on our chunked MCAP writer (`airship_sil.mcap_writer`,
    the `mcap` library's file laid out a chunk at a time): chunks of up to 1 MiB compressed with
    zstd (as rosbag2's own MCAP presets do), a CRC of every chunk and of the data section,
    message indexes and a summary. rosbags' own MCAP writer leaves chunks uncompressed and every
    CRC 0."""

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        del compression                      # compression is the storage's: always zstd chunks
        self.path = path / f'{path.name}.mcap'
        self._file = self.path.open('xb')
        self.mcap = ChunkedMcapWriter(self._file, CHUNK_BYTES, profile='ros2',
                                      library='airship-sil')
        self._schemas: dict[str, int] = {}
        #: The MCAP channel id of each rosbags connection id.
        self.channels: dict[int, int] = {}

    def add_msgtype(self, connection: Connection) -> None:
        msg = connection.msgdef.format == MessageDefinitionFormat.MSG
        encoding = 'ros2msg' if msg else 'ros2idl'
        self._schemas[connection.msgtype] = self.mcap.register_schema(
            connection.msgtype, encoding, connection.msgdef.data.encode())

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        self.channels[connection.id] = self.mcap.register_channel(
            connection.topic, 'cdr', self._schemas[connection.msgtype],
            {'offered_qos_profiles': offered_qos_profiles})

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        self.mcap.add_message(self.channels[connection.id], timestamp, bytes(data))

    def flush(self) -> None:
        """End the chunk in progress and push it to the file."""
        self.mcap.flush()

    def close(self, version: int, metadata: str) -> None:
        del version
        self.mcap.add_metadata('rosbag2', {'serialized_metadata': metadata})
        self.mcap.finish()
        self._file.close()

    def abort(self) -> None:
        self._file.close()


class _Rosbag2Writer(Writer):
    """rosbags' rosbag2 writer (metadata.yaml, connections, message definitions) on
    ChunkedMcapStorage."""

    STORAGE_PLUGINS: ClassVar = {StoragePlugin.MCAP: ChunkedMcapStorage}


class BagWriter:
    """One rosbag2 bag (version 9, MCAP, zstd chunks with CRCs) with one connection per topic,
    flushable mid-run."""

    def __init__(self, path: Path, topics: dict[str, str]) -> None:
        """Create the bag directory `path` (must not exist) with `topics`: name -> ROS type."""
        self.path = Path(path)
        self._writer = _Rosbag2Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        store = typestore()
        self._connections = {name: self._writer.add_connection(name, type_name, typestore=store)
                             for name, type_name in topics.items()}
        storage = cast(ChunkedMcapStorage, self._writer.storage)
        self._mcap = storage.mcap
        self._channels = {name: storage.channels[connection.id]
                          for name, connection in self._connections.items()}
        self.counts = dict.fromkeys(topics, 0)

    def write(self, topic: str, stamp_ns: int, cdr: bytes) -> None:
        """Append one serialized message stamped `stamp_ns` (sim time, ns); straight to the
        MCAP writer (rosbags' Writer.write looks the connection up in a list: 1.5 us), its
        counts given to rosbags at `close`."""
        self._mcap.add_message(self._channels[topic], stamp_ns, cdr)
        self.counts[topic] += 1

    def flush(self) -> None:
        """Close the pending MCAP chunk and push it to the file, so that a crash loses nothing
        written before this call (the writer otherwise holds up to a chunk in memory)."""
        self._mcap.flush()

    def close(self, custom_data: dict[str, str] | None = None) -> None:
        """Write the MCAP summary and metadata.yaml (with `custom_data`; a run description
        under RUN_METADATA_KEY is stored as `run_custom_data` splits it)."""
        custom_data = dict(custom_data or {})
        if RUN_METADATA_KEY in custom_data:
            custom_data.update(run_custom_data(json.loads(custom_data.pop(RUN_METADATA_KEY))))
        for key, value in custom_data.items():
            self._writer.set_custom_data(key, value)
        self._mcap.flush()                       # every message into the statistics
        statistics = self._mcap.statistics
        for name, connection in self._connections.items():
            self._writer.counts[connection.id] = self.counts[name]
        if statistics.message_count:
            self._writer.min_timestamp = statistics.message_start_time
            self._writer.max_timestamp = statistics.message_end_time
        self._writer.close()


class BagError(Exception):
    """A bag that cannot be read as a run of the graph; the message names the problem."""


#: The bag metadata key (custom data) holding the run's scenario, seed and controller (JSON).
RUN_METADATA_KEY = 'airship_sil.run'


#: A copy of the run description that the recorder writes into the bag directory at the start,
#: so that a bag whose recorder was killed (no metadata.yaml) still says what it holds.
RUN_METADATA_FILE = 'airship_sil_run.json'


#: The custom-data key of what a bag carries to be self-contained (`resolved_*`, `*_yaml`,
#: `*_csv`, `parameters`): JSON, zlib-compressed and base64-encoded, because rosbags writes
#: custom data into metadata.yaml as plain scalars that escaped newlines do not survive.
RESOLVED_KEY = 'airship_sil.resolved'
#: The keys of a run description that go under RESOLVED_KEY.
RESOLVED_FIELDS = ('resolved_scenario', 'vehicle_yaml', 'waypoints_csv', 'parameters')


def run_custom_data(run: dict[str, Any]) -> dict[str, str]:
    """A run description as bag custom data: the short fields as JSON under RUN_METADATA_KEY,
    the resolved ones packed under RESOLVED_KEY."""
    resolved = {key: run[key] for key in RESOLVED_FIELDS if key in run}
    short = {key: value for key, value in run.items() if key not in RESOLVED_FIELDS}
    data = {RUN_METADATA_KEY: json.dumps(short)}
    if resolved:
        data[RESOLVED_KEY] = base64.b64encode(zlib.compress(json.dumps(resolved).encode())).decode()
    return data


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
        custom = information.get('custom_data') or {}
        run = json.loads(custom.get(RUN_METADATA_KEY, '{}'))
        if RESOLVED_KEY in custom:
            run.update(json.loads(zlib.decompress(base64.b64decode(custom[RESOLVED_KEY]))))
        return run
    except (yaml.YAMLError, KeyError, TypeError, ValueError, zlib.error) as exc:
        raise BagError(f'{metadata}: unreadable bag metadata ({exc})') from None


def bag_mcap_files(path: Path) -> list[Path]:
    """The .mcap files of the bag directory `path`; BagError when it is no bag."""
    path = Path(path)
    if path.is_file():
        hint = f' (give the folder that holds it, {path.parent})' if path.suffix == '.mcap' else ''
        raise BagError(f'{path}: a file, not a bag directory{hint}')
    if not path.is_dir():
        raise BagError(f'{path}: no such bag directory')
    files = sorted(path.glob('*.mcap'))
    if not files:
        raise BagError(f'{path}: not a bag (no .mcap file)')
    return files


def mcap_file(path: Path) -> Path:
    """The one MCAP file of the bag directory `path` (BagError otherwise)."""
    files = bag_mcap_files(path)
    if len(files) != 1:
        raise BagError(f'{path}: {len(files)} .mcap files; a bag of this graph has one')
    return files[0]


def _controller(state: bytes) -> str:
    """The controller (smc, usmc) a controller-state message names."""
    return str(decode_tree(message_class(contract.CONTROLLER_STATE.type_name), state)['controller'])


class _StateCodec:
    """The controller state's codec for the chunk reader: its layout depends on the controller,
    which the first row of a batch names."""

    def __init__(self) -> None:
        self._codec = convert.topic_codec(contract.CONTROLLER_STATE)

    def decode_fitting(self, rows: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        if len(rows):
            try:
                self._codec = convert.topic_codec(contract.CONTROLLER_STATE,
                                                  _controller(rows[0].tobytes()))
            except CodecError:                       # not a controller of ours: none fits
                return np.zeros(len(rows), bool), {}
        return self._codec.decode_fitting(rows)


def read_run(path: Path, observation_points: dict[str, float],
             namespace: str = contract.NAMESPACE) -> RunLog:
    """The signals of one recorded run, one row per step of truth/odom, in the cores' frames
    (converted back through the airship_msgs.convert functions the nodes use, one call per
    topic). Steps a topic lacks are NaN; `extra['missing_steps']` counts them per topic;
    `extra['diagnostics']` holds the last /diagnostics values of each node;
    `extra['damaged_chunks']` describes the chunks that failed their CRC (their messages are
    missing steps)."""
    names = {topic.resolved(namespace): topic for topic in contract.TOPICS}
    # Every topic decoded in the read but the diagnostics (of no fixed layout).
    decoders = {name: _StateCodec() if topic is contract.CONTROLLER_STATE
                else convert.topic_codec(topic)
                for name, topic in names.items() if topic is not contract.DIAGNOSTICS}
    try:
        recording = read_topics(mcap_file(path), decoders)
    except ChunkError as exc:
        raise BagError(f'{exc} (a recorder killed mid-run? `airship-sil recover` reads '
                       'it)') from None
    except CodecError as exc:
        raise BagError(f'{path}: {exc}') from None
    except OSError as exc:
        raise BagError(f'{path}: cannot read the bag ({exc.strerror})') from None
    for name, type_name in recording.types.items():
        if name in names and type_name != names[name].type_name:
            raise BagError(f'{path}: {name} carries {type_name or "no schema"}, not '
                           f'{names[name].type_name} (not a bag of this graph)')
    messages = {topic.name: recording.topics.get(topic.resolved(namespace))
                for topic in contract.TOPICS}
    # A step per truth message (the simulator's), or, for a real flight, per estimate of the
    # observer: time then counts from the first (the vehicle stamps by its own clock).
    base = next(((topic, messages[topic.name]) for topic in (
        contract.TRUTH_ODOM, contract.ESTIMATE_ODOM) if messages[topic.name]), None)
    if base is None:
        raise BagError(f'{path}: no {contract.TRUTH_ODOM.resolved(namespace)} or '
                       f'{contract.ESTIMATE_ODOM.resolved(namespace)} messages')
    steps_ns = base[1].stamps_ns
    signals = {name: np.full((len(steps_ns), width), np.nan) for name, width in SIGNALS.items()}
    flight = base[0] is not contract.TRUTH_ODOM
    signals['t'][:, 0] = (steps_ns - steps_ns[0] if flight else steps_ns) / 1e9
    states = messages[contract.CONTROLLER_STATE.name]
    kind = _controller(states.first) if states is not None and len(states) else 'unknown'
    missing: dict[str, int] = {}
    decoded: dict[str, tuple[np.ndarray, dict[str, np.ndarray]]] = {}
    for topic in contract.TOPICS:
        items = messages[topic.name]
        if topic is contract.DIAGNOSTICS:
            continue
        topic_stamps = items.stamps_ns if items is not None else np.zeros(0, np.int64)
        index = np.searchsorted(steps_ns, topic_stamps)
        known = ((index < len(steps_ns))
                 & (steps_ns[np.minimum(index, len(steps_ns) - 1)] == topic_stamps))
        seen = np.zeros(len(steps_ns), bool)
        seen[index[known]] = True                                # a repeated stamp counts once
        missing[topic.name] = int(len(steps_ns) - np.count_nonzero(seen))
        if items is not None and items.decoded is not None:
            everything = bool(known.all())                       # no copy then
            decoded[topic.name] = (index[known], {key: values if everything else values[known]
                                                  for key, values in items.decoded.items()})
    for signal, (topic_name, key) in SOURCES_OF_SIGNALS.items():
        if topic_name in decoded:
            rows_of_steps, arrays = decoded[topic_name]
            signals[signal][rows_of_steps] = arrays[key]
    wrap_pose_angles(signals)
    diagnostics: dict[str, dict[str, str]] = {}
    for raw in (messages[contract.DIAGNOSTICS.name].items
                if messages[contract.DIAGNOSTICS.name] is not None else []):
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
    log.extra['damaged_chunks'] = [chunk.describe() for chunk in recording.damaged]
    log.extra['other_layout'] = {topic: items.skipped for topic, items in messages.items()
                                 if items is not None and items.skipped}
    if flight:
        log.extra['tracked_from'] = 'estimate'
    return log


def write_run_bag(log: RunLog, path: Path, run_metadata: dict[str, Any],
                  skip: tuple[contract.Topic, ...] = (), steps: int | None = None,
                  flush_steps: int = 10) -> Path:
    """Write the signals of an in-process run as the graph would have published them (through
    the contract's codecs), into a bag like the recorder's; `skip` leaves topics out, `steps`
    only the first steps; a chunk is closed every `flush_steps` steps."""
    topics = [topic for topic in contract.TOPICS
              if topic not in skip and topic is not contract.DIAGNOSTICS]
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
        if k % flush_steps == 0:
            writer.flush()
    (path / RUN_METADATA_FILE).write_text(json.dumps(run_metadata) + '\n')
    writer.close({RUN_METADATA_KEY: json.dumps(run_metadata)})
    return path
