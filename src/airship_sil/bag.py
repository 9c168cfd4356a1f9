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


FieldPath = tuple[object, ...]


def _xyz(*prefix: object, axes: str = 'xyz') -> list[FieldPath]:
    return [(*prefix, axis) for axis in axes]


def _items(name: str, indices: range | list[int]) -> list[FieldPath]:
    return [(name, index) for index in indices]


_ODOMETRY = {
    'position': _xyz('pose', 'pose', 'position'),
    'quaternion': _xyz('pose', 'pose', 'orientation', axes='xyzw'),
    'linear': _xyz('twist', 'twist', 'linear'), 'angular': _xyz('twist', 'twist', 'angular'),
    'pose_variance': [('pose', 'covariance', i) for i in range(0, 36, 7)],
    'twist_variance': [('twist', 'covariance', i) for i in range(0, 36, 7)],
}
_LUMPED = {'force': _xyz('wrench', 'force'), 'torque': _xyz('wrench', 'torque'),
           'variance': _items('covariance', range(0, 36, 7))}
#: The fields read from each contract topic, grouped into the arguments of the
#: airship_msgs.convert *_fields functions (paths into the message; ints index arrays).
FIELDS: dict[str, dict[str, list[FieldPath]]] = {
    'nav_msgs/msg/Odometry': _ODOMETRY,
    'airship_msgs/msg/LumpedUncertainty': _LUMPED,
    'geometry_msgs/msg/WrenchStamped': {'force': _xyz('wrench', 'force'),
                                        'torque': _xyz('wrench', 'torque')},
    'airship_msgs/msg/ActuatorCommand': {'u': [(name,) for name in (
        'thrust', 'tilt', 'elevator_left', 'elevator_right', 'rudder', 'tail_thrust')]},
    'airship_msgs/msg/ControllerState': {
        'surface': _items('sliding_surface', range(6)), 'error': _items('tracking_error', range(6)),
        'pose': _items('desired_pose', range(6)), 'saturated': _items('saturated', range(6))},
    'trajectory_msgs/msg/MultiDOFJointTrajectory': {
        'translation': _xyz('points', 0, 'transforms', 0, 'translation'),
        'rotation': _xyz('points', 0, 'transforms', 0, 'rotation', axes='xyzw'),
        'velocity_linear': _xyz('points', 0, 'velocities', 0, 'linear'),
        'velocity_angular': _xyz('points', 0, 'velocities', 0, 'angular')},
}
_BOOLEAN_GROUPS = {'saturated'}


def _get(message: Any, path: FieldPath) -> Any:
    for key in path:
        message = message[key] if isinstance(key, int) else getattr(message, key)
    return message


def _set(message: Any, path: FieldPath, value: Any) -> None:
    parent = _get(message, path[:-1])
    if isinstance(path[-1], int):
        parent[path[-1]] = value
    else:
        setattr(parent, path[-1], value)


def _offsets(message_class: Any, sample: bytes, groups: dict[str, list[FieldPath]]
             ) -> dict[str, list[int]] | None:
    """Byte offsets of every field in CDR messages laid out like `sample` (found by writing
    distinct values into a copy and looking for them), or None if they cannot be found."""
    from rclpy.serialization import deserialize_message, serialize_message

    if sample[1] != 1:                                         # big-endian CDR: decode one by one
        return None
    probe = deserialize_message(sample, message_class)
    markers = {}
    for g, (group, paths) in enumerate(groups.items()):
        for i, path in enumerate(paths):
            if group in _BOOLEAN_GROUPS:
                _set(probe, path, False)
            else:
                markers[group, i] = 1.0e15 + 1000.0 * g + i
                _set(probe, path, markers[group, i])
    plain = serialize_message(probe)
    if len(plain) != len(sample):
        return None
    offsets: dict[str, list[int]] = {group: [] for group in groups}
    for group, paths in groups.items():
        for i, path in enumerate(paths):
            if group in _BOOLEAN_GROUPS:
                _set(probe, path, True)
                flagged = serialize_message(probe)
                _set(probe, path, False)
                changed = [k for k in range(len(plain)) if plain[k] != flagged[k]]
                if len(changed) != 1:
                    return None
                offsets[group].append(changed[0])
            else:
                offset = plain.find(struct.pack('<d', markers[group, i]))
                if offset < 0:
                    return None
                offsets[group].append(offset)
    return offsets


def decode_columns(message_class: Any, type_name: str, raws: list[bytes]) -> dict[str, np.ndarray]:
    """The FIELDS of `raws` (CDR messages of one topic) as arrays of shape (messages, k):
    straight from the bytes when every message has one layout (the graph's do), else message
    by message."""
    from rclpy.serialization import deserialize_message

    groups = FIELDS[type_name]
    offsets = _offsets(message_class, raws[0], groups) if raws else None
    if offsets is not None and len({len(raw) for raw in raws}) == 1:
        table = np.frombuffer(b''.join(raws), dtype=np.uint8).reshape(len(raws), len(raws[0]))
        columns = {}
        for group, starts in offsets.items():
            if group in _BOOLEAN_GROUPS:
                columns[group] = table[:, starts].astype(float)
            else:
                columns[group] = np.stack([table[:, o:o + 8].copy().view('<f8')[:, 0] for o in starts],
                                          axis=1)
        return columns
    messages = [deserialize_message(raw, message_class) for raw in raws]
    return {group: np.array([[float(_get(message, path)) for path in paths] for message in messages],
                            dtype=float).reshape(len(messages), len(paths))
            for group, paths in groups.items()}


def read_run(path: Path, observation_points: dict[str, float],
             namespace: str = contract.NAMESPACE) -> RunLog:
    """The signals of one recorded run, one row per step of truth/odom, in the cores' frames
    (converted back through the airship_msgs.convert functions the nodes use, one call per
    topic). Steps a topic lacks are NaN; `extra['missing_steps']` counts them per topic;
    `extra['diagnostics']` holds the last /diagnostics values of each node."""
    from rclpy.serialization import deserialize_message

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
                rows[names[connection.topic]].append((leading_stamp_ns(raw), raw))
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
    missing: dict[str, int] = {}

    def fill(topic: contract.Topic, unpack: Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]]) -> None:
        items = rows[topic.name]
        stamps = np.array([ns for ns, _ in items], dtype=np.int64)
        index = np.searchsorted(steps_ns, stamps)
        known = (index < len(steps_ns)) & (steps_ns[np.minimum(index, len(steps_ns) - 1)] == stamps)
        missing[topic.name] = int(len(steps_ns) - np.count_nonzero(known))
        if not items:
            return
        columns = decode_columns(topic.message_class(), topic.type_name, [raw for _, raw in items])
        for name, values in unpack(columns).items():
            signals[name][index[known]] = values[known]

    def odometry(prefix: str) -> Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]]:
        def unpack(c: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
            eta, nu, _ = convert.odometry_fields(c['position'], c['quaternion'], c['linear'],
                                                 c['angular'], c['pose_variance'], c['twist_variance'])
            return {f'{prefix}_eta': eta, f'{prefix}_nu': nu}
        return unpack

    def lumped(name: str) -> Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]]:
        def unpack(c: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
            values = {name: convert.body_wrench_fields(c['force'], c['torque'])}
            if name.startswith('estimate'):            # FLU <-> FRD flips signs only: same variances
                values[f'{name}_std'] = np.sqrt(np.maximum(c['variance'], 0.0))
            return values
        return unpack

    def reference(c: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {'reference_eta': convert.reference_pose_fields(c['translation'], c['rotation']),
                'reference_eta_dot': convert.earth_rates_fields(c['velocity_linear'],
                                                                c['velocity_angular'])}

    def controller_state(c: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        surface, error, eta_d = convert.controller_state_fields(c['surface'], c['error'], c['pose'])
        return {'sliding_surface': surface, 'tracking_error': error, 'controller_eta_d': eta_d,
                'saturated': c['saturated']}

    fill(contract.TRUTH_ODOM, odometry('true'))
    fill(contract.ODOM, odometry('measured'))
    fill(contract.ESTIMATE_ODOM, odometry('estimate'))
    fill(contract.TRUTH_LUMPED_UNCERTAINTY, lumped('true_lumped_uncertainty'))
    fill(contract.ESTIMATE_LUMPED_UNCERTAINTY, lumped('estimate_lumped_uncertainty'))
    fill(contract.REFERENCE, reference)
    fill(contract.ACTUATORS, lambda c: {'command': c['u']})
    fill(contract.APPLIED, lambda c: {'applied': c['u']})
    fill(contract.WRENCH, lambda c: {'wrench': convert.body_wrench_fields(c['force'], c['torque'])})
    fill(contract.CONTROLLER_STATE, controller_state)
    states = rows[contract.CONTROLLER_STATE.name]
    kind = (deserialize_message(states[0][1], contract.CONTROLLER_STATE.message_class()).controller
            if states else 'unknown')
    diagnostics: dict[str, dict[str, str]] = {}
    for _, raw in rows[contract.DIAGNOSTICS.name]:
        for status in deserialize_message(raw, contract.DIAGNOSTICS.message_class()).status:
            diagnostics[status.name] = {item.key: item.value for item in status.values}
    log = RunLog(kind, signals, observation_points)
    loop_wall_time = diagnostics.get(f'{namespace}/simulator', {}).get('wall_time_s')
    log.wall_time_s = float(loop_wall_time) if loop_wall_time is not None else 0.0
    log.extra['missing_steps'] = missing
    log.extra['diagnostics'] = diagnostics      # the last status of each node
    return log


def write_run_bag(log: RunLog, path: Path, run_metadata: dict[str, Any],
                  skip: tuple[contract.Topic, ...] = (), steps: int | None = None) -> Path:
    """Write the signals of an in-process run as the graph would have published them (through
    airship_msgs.convert), into a bag like the recorder's; `skip` leaves topics out, `steps`
    only the first steps."""
    from rclpy.serialization import serialize_message

    topics = [topic for topic in contract.TOPICS if topic not in skip and topic is not contract.DIAGNOSTICS]
    writer = BagWriter(path, {topic.resolved(): topic.type_name for topic in topics})
    zero = np.zeros(6)
    kind = log.controller
    for k in range(len(log['t']) if steps is None else steps):
        t = float(log['t'][k, 0])
        builders: dict[contract.Topic, Callable[[], Any]] = {
            contract.CLOCK: lambda: convert.clock_message(t),
            contract.ODOM: lambda: convert.odometry_message(t, log['measured_eta'][k], log['measured_nu'][k]),
            contract.TRUTH_ODOM: lambda: convert.odometry_message(t, log['true_eta'][k], log['true_nu'][k]),
            contract.ESTIMATE_ODOM: lambda: convert.odometry_message(t, log['estimate_eta'][k],
                                                                     log['estimate_nu'][k]),
            contract.TRUTH_LUMPED_UNCERTAINTY: lambda: convert.lumped_uncertainty_message(
                t, log['true_lumped_uncertainty'][k]),
            contract.ESTIMATE_LUMPED_UNCERTAINTY: lambda: convert.lumped_uncertainty_message(
                t, log['estimate_lumped_uncertainty'][k],
                np.diag(log['estimate_lumped_uncertainty_std'][k] ** 2)),
            contract.REFERENCE: lambda: convert.reference_message(
                t, log['reference_eta'][k], log['reference_eta_dot'][k], zero),
            contract.ACTUATORS: lambda: convert.actuator_message(t, log['command'][k]),
            contract.APPLIED: lambda: convert.actuator_message(t, log['applied'][k]),
            contract.WRENCH: lambda: convert.wrench_message(t, log['wrench'][k]),
            contract.CONTROLLER_STATE: lambda: convert.controller_state_message(
                t, kind, log['sliding_surface'][k], log['tracking_error'][k],
                log['controller_eta_d'][k], log['saturated'][k]),
        }
        for topic in topics:
            writer.write(topic.resolved(), round(t * 1e9), serialize_message(builders[topic]()))
        if k % 10 == 0:
            writer.flush()
    (path / RUN_METADATA_FILE).write_text(json.dumps(run_metadata) + '\n')
    writer.close({RUN_METADATA_KEY: json.dumps(run_metadata)})
    return path
