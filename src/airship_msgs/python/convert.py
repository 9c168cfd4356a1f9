"""Core arrays (NED / FRD, SI) <-> CDR bytes of the contract's messages (ENU / FLU, REP 103).

One codec per message type of the contract: `encode(stamp_ns, arrays) -> bytes` for one message,
`decode(bytes) -> arrays` for one message and `decode_many(list of bytes) -> arrays` for a whole
recorded topic (every array with a leading axis). The CDR layout comes from the message's
definition (`airship_msgs.codec.Layout`); the frames from `airship_msgs.frames`. Nodes, the
recorder, the bag reader, replay and analysis all cross the boundary here and nowhere else.
Stamps are integer nanoseconds. Pure: no rclpy.
"""

from __future__ import annotations

from functools import cache, cached_property
from typing import Any, ClassVar

import numpy as np

from airship_msgs.codec import CodecError, Layout, decode_tree, encode_tree, message_class
from airship_msgs.contract import BASE_LINK_FRAME, ODOM_FRAME, Topic
from airship_msgs.frames import (
    body_wrench_frd_to_flu,
    dof_ned_to_enu,
    odometry_from_rows,
    position_ned_to_enu,
    read_odometry,
    read_reference,
    reference_from_rows,
    write_body_wrench_fields,
    write_controller_state_fields,
    write_odometry_fields,
    write_reference_fields,
    yaw_enu_from_ned,
)

Arrays = dict[str, Any]
NANOSECONDS = 1_000_000_000
#: |q| may differ from 1 by this much in odometry that is accepted.
QUATERNION_NORM_TOLERANCE = 1e-3
#: The rotation of a prototype message (geometry_msgs/Quaternion's default), so that every
#: codec's template decodes.
IDENTITY_ROTATION = {'x': 0.0, 'y': 0.0, 'z': 0.0, 'w': 1.0}


class Rejected(CodecError):
    """A message that decodes but must not reach a core; `reason` names why (counted)."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f'{reason}: {detail}')
        self.reason = reason


def _covariance(arrays: Arrays, diagonal: np.ndarray) -> np.ndarray:
    """The (n, n) `covariance` of core arrays, else their per-axis `std` squared on the
    diagonal of `diagonal` (a codec's zero (n, n) buffer, written in place: the writer reads it
    at once; np.diag made a new matrix at every encode), else zeros."""
    if 'covariance' in arrays:
        return np.asarray(arrays['covariance'], dtype=float)
    size = diagonal.shape[0]
    if 'std' in arrays:
        np.square(np.asarray(arrays['std'], dtype=float), out=diagonal.reshape(-1)[::size + 1])
        return diagonal
    return np.zeros((size, size))


def _std(covariance_rows: np.ndarray) -> np.ndarray:
    """Per-axis std from row-major 6x6 covariances, shape (..., 36) -> (..., 6)."""
    return np.sqrt(np.maximum(covariance_rows[..., ::7], 0.0))


#: Each array of a codec -> the path of its message field (or a pair of fields).
FieldPaths = dict[str, str | tuple[str, str]]


class MessageCodec:
    """Arrays <-> CDR of one message type with the frame ids of the contract."""

    type_name: str
    fields: ClassVar[FieldPaths]
    #: `read` takes one message's values from its float64 payload (`doubles`) in one jitted
    #: call, quicker than through its fields: `carried` reads what it writes so too.
    reads_doubles = False

    def prototype(self) -> dict[str, Any]:
        """The constant part of the message (frame ids, names)."""
        return {'header': {'frame_id': BASE_LINK_FRAME}}

    def __init__(self) -> None:
        self.message_class = message_class(self.type_name)
        self.layout = Layout(self.message_class, self.fields, self.prototype())
        # Every way once, on the template (a neutral message): numba loads the compiled frame
        # conversions at their first call, 0.2-0.6 s that would otherwise fall into a run's
        # first steps (in real time, 250 missed deadlines at the start).
        neutral = self.decode(self.layout.template)
        self.encode(0, neutral)
        self.carried(neutral)

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        """Write the message fields of one message from core arrays into `fields` (the
        layout's views of its buffer)."""
        raise NotImplementedError

    def from_fields(self, fields: Any) -> Arrays:
        """Core arrays from message fields (one message, or a leading axis of many)."""
        raise NotImplementedError

    def encode(self, stamp: int, arrays: Arrays) -> bytes:
        """CDR bytes stamped `stamp` (ns) from core arrays."""
        self.write(arrays, self.layout.views)
        return self.layout.pack(stamp)

    def decode(self, data: bytes | memoryview) -> Arrays:
        """Core arrays of one message; CodecError for bytes that do not decode, Rejected for
        values no core may take: other frames (`wrong_frame`), NaN or infinite values
        (`non_finite`) and what `read` rejects."""
        if not self.layout.fits(data):
            self._explain_misfit(data)
        doubles = self.layout.doubles(data)
        if not self.layout.finite(doubles):
            raise Rejected('non_finite', 'NaN or infinite values')
        return self.read(data, doubles)

    def read(self, data: bytes | memoryview, doubles: np.ndarray) -> Arrays:
        """Core arrays of one message that has the layout, its values finite; `doubles`: its
        payload read as float64 (`Layout.doubles`), for the codecs that read from it."""
        return self.from_fields(self.layout.fields(data))

    @cached_property
    def _starts(self) -> np.ndarray:
        """Where the named fields start in the payload read as float64 (for a codec whose
        fields are all float64, in the order of `fields`)."""
        return self.layout.double_starts(self.fields)

    def _explain_misfit(self, data: bytes | memoryview) -> None:
        tree = decode_tree(self.message_class, data)            # raises for undecodable bytes
        expected = self.prototype()
        frame = tree.get('header', {}).get('frame_id')
        child, expected_child = tree.get('child_frame_id', ''), expected.get('child_frame_id', '')
        if frame != expected['header']['frame_id'] or child != expected_child:
            raise Rejected('wrong_frame', f'frame {frame!r}, child '
                           f'{tree.get("child_frame_id")!r}; the contract says '
                           f'{expected["header"]["frame_id"]!r}, '
                           f'{expected.get("child_frame_id")!r}')
        raise Rejected('wrong_shape', f"{len(data)} bytes: not the shape of the contract's "
                       f'{self.type_name} ({self.layout.size} bytes)')

    def carried(self, arrays: Arrays) -> Arrays:
        """The arrays as a reader of the message gets them: `decode(encode(stamp, arrays))`
        without making the bytes (the fields hold float64 as the bytes do), so what the message
        changes (the frames, Euler angles through a quaternion) changes here too."""
        self.write(arrays, self.layout.views)
        if self.reads_doubles:
            return self.read(self.layout.buffer, self.layout.buffer_doubles)
        return self.from_fields(self.layout.views)

    def decode_many(self, messages: list[bytes]) -> Arrays:
        """Core arrays of many messages of the contract's shape, with a leading axis."""
        records = self.layout.decode_many(messages)
        return self.from_fields({name: records[name] for name in self.fields})

    def decode_fitting(self, rows: np.ndarray) -> tuple[np.ndarray, Arrays]:
        """Which rows of an (n, size) uint8 array are messages of the contract's shape, and
        the arrays of those (as `decode_many`)."""
        fit, records = self.layout.decode_fitting(rows)
        return fit, self.from_fields({name: records[name] for name in self.fields})


class ClockCodec(MessageCodec):
    """rosgraph_msgs/Clock: the stamp alone."""

    type_name = 'rosgraph_msgs/msg/Clock'
    fields: ClassVar[FieldPaths] = {}

    def prototype(self) -> dict[str, Any]:
        return {}

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        """The stamp is all."""

    def from_fields(self, fields: Any) -> Arrays:
        return {}


class OdometryCodec(MessageCodec):
    """nav_msgs/Odometry (pose in odom ENU, twist in base_link FLU) <-> eta (NED, ZYX Euler),
    nu (body FRD) and the covariance of [eta, nu]: a 12x12 `covariance` (only its two 6x6
    diagonal blocks travel) or 12 per-axis `std`; decoded as `std`."""

    type_name = 'nav_msgs/msg/Odometry'
    fields: ClassVar[FieldPaths] = {
        'position': 'pose.pose.position', 'orientation': 'pose.pose.orientation',
        'pose_covariance': 'pose.covariance', 'linear': 'twist.twist.linear',
        'angular': 'twist.twist.angular', 'twist_covariance': 'twist.covariance'}
    reads_doubles = True

    def prototype(self) -> dict[str, Any]:
        return {'header': {'frame_id': ODOM_FRAME}, 'child_frame_id': BASE_LINK_FRAME,
                'pose': {'pose': {'orientation': IDENTITY_ROTATION}}}

    @cached_property
    def _std_covariance(self) -> np.ndarray:
        """The buffer for a covariance given as `std` (`_covariance`), [eta, nu]."""
        return np.zeros((12, 12))

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        write_odometry_fields(np.asarray(arrays['eta'], dtype=float),
                              np.asarray(arrays['nu'], dtype=float),
                              _covariance(arrays, self._std_covariance),
                              *(fields[name] for name in self.fields))

    def from_fields(self, fields: Any) -> Arrays:
        single = np.ndim(fields['position']) == 1
        names = ('position', 'orientation', 'linear', 'angular', 'pose_covariance',
                 'twist_covariance')
        eta, nu, std = odometry_from_rows(*(fields[name][None] if single else fields[name]
                                            for name in names))
        if single:
            return {'eta': eta[0], 'nu': nu[0], 'std': std[0]}
        return {'eta': eta, 'nu': nu, 'std': std}

    def read(self, data: bytes | memoryview, doubles: np.ndarray) -> Arrays:
        """As MessageCodec.read; Rejected for a rotation no filter may fuse."""
        norm, eta, nu, std = read_odometry(doubles, self._starts)
        _accept_rotation(norm)
        return {'eta': eta, 'nu': nu, 'std': std}


class LumpedUncertaintyCodec(MessageCodec):
    """airship_msgs/LumpedUncertainty (base_link FLU) <-> `lumped_uncertainty` d (N, N m, body
    FRD) and its 6x6 `covariance` (FRD) or 6 per-axis `std`; decoded as `std`."""

    type_name = 'airship_msgs/msg/LumpedUncertainty'
    fields: ClassVar[FieldPaths] = {'wrench': 'wrench', 'covariance': 'covariance'}

    @cached_property
    def _std_covariance(self) -> np.ndarray:
        """The buffer for a covariance given as `std` (`_covariance`), d."""
        return np.zeros((6, 6))

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        write_body_wrench_fields(np.asarray(arrays['lumped_uncertainty'], dtype=float),
                                 _covariance(arrays, self._std_covariance), fields['wrench'],
                                 fields['covariance'])

    def from_fields(self, fields: Any) -> Arrays:
        wrench = fields['wrench']           # FLU <-> FRD flips signs only: same variances
        return {'lumped_uncertainty': body_wrench_frd_to_flu(wrench),
                'std': _std(fields['covariance'])}


class WrenchCodec(MessageCodec):
    """geometry_msgs/WrenchStamped (base_link) <-> `wrench` tau (N, N m, body FRD)."""

    type_name = 'geometry_msgs/msg/WrenchStamped'
    fields: ClassVar[FieldPaths] = {'wrench': 'wrench'}

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        fields['wrench'][:] = body_wrench_frd_to_flu(arrays['wrench'])

    def from_fields(self, fields: Any) -> Arrays:
        return {'wrench': body_wrench_frd_to_flu(fields['wrench'])}


class ActuatorCodec(MessageCodec):
    """airship_msgs/ActuatorCommand <-> `u` = [T, mu, deL, deR, dr, Tt] (N, rad, N): the
    vehicle's own signs, no frame change."""

    type_name = 'airship_msgs/msg/ActuatorCommand'
    fields: ClassVar[FieldPaths] = {'u': ('thrust', 'tail_thrust')}

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        fields['u'][:] = arrays['u']

    def from_fields(self, fields: Any) -> Arrays:
        return {'u': np.array(fields['u'], dtype=float)}


class ControllerStateCodec(MessageCodec):
    """airship_msgs/ControllerState of one controller `kind` <-> the core's per-DOF vectors
    (NED/FRD convention): `sliding_surface`, `tracking_error`, `eta_d`, `saturated` (bool)."""

    type_name = 'airship_msgs/msg/ControllerState'
    fields: ClassVar[FieldPaths] = {
        'sliding_surface': 'sliding_surface', 'tracking_error': 'tracking_error',
        'desired_pose': 'desired_pose', 'saturated': 'saturated'}

    def __init__(self, kind: str) -> None:
        self.kind = kind
        super().__init__()

    def prototype(self) -> dict[str, Any]:
        return {'header': {'frame_id': ODOM_FRAME}, 'controller': self.kind}

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        write_controller_state_fields(*(np.asarray(arrays[name], dtype=float) for name in
                                        ('sliding_surface', 'tracking_error', 'eta_d')),
                                      *(fields[name] for name in
                                        ('sliding_surface', 'tracking_error', 'desired_pose')))
        fields['saturated'][:] = arrays['saturated']

    def from_fields(self, fields: Any) -> Arrays:
        pose = np.asarray(fields['desired_pose'], dtype=float)
        eta_d = np.concatenate([position_ned_to_enu(pose[..., :3]), pose[..., 3:4], -pose[..., 4:5],
                                yaw_enu_from_ned(pose[..., 5:6])], axis=-1)   # its own inverse
        return {'sliding_surface': dof_ned_to_enu(fields['sliding_surface']),
                'tracking_error': dof_ned_to_enu(fields['tracking_error']), 'eta_d': eta_d,
                'saturated': np.array(fields['saturated'], dtype=bool)}


class ReferenceCodec(MessageCodec):
    """trajectory_msgs/MultiDOFJointTrajectory with one point (pose, velocity, acceleration in
    odom ENU; angular rates about the ENU axes) <-> `eta`, `eta_dot`, `eta_ddot` (NED)."""

    type_name = 'trajectory_msgs/msg/MultiDOFJointTrajectory'
    fields: ClassVar[FieldPaths] = {'translation': 'points.0.transforms.0.translation',
              'rotation': 'points.0.transforms.0.rotation',
              'velocity': 'points.0.velocities.0', 'acceleration': 'points.0.accelerations.0'}
    reads_doubles = True

    def prototype(self) -> dict[str, Any]:
        point = {'transforms': [{'rotation': IDENTITY_ROTATION}], 'velocities': [{}],
                 'accelerations': [{}]}
        return {'header': {'frame_id': ODOM_FRAME}, 'joint_names': [BASE_LINK_FRAME],
                'points': [point]}

    def write(self, arrays: Arrays, fields: Arrays) -> None:
        write_reference_fields(*(np.asarray(arrays[name], dtype=float)
                                 for name in ('eta', 'eta_dot', 'eta_ddot')),
                               *(fields[name] for name in self.fields))

    def from_fields(self, fields: Any) -> Arrays:
        names = ('translation', 'rotation', 'velocity', 'acceleration')
        single = np.ndim(fields['translation']) == 1
        rows = reference_from_rows(*(fields[name][None] if single else fields[name]
                                     for name in names))
        return dict(zip(('eta', 'eta_dot', 'eta_ddot'),
                        (row[0] for row in rows) if single else rows))

    def read(self, data: bytes | memoryview, doubles: np.ndarray) -> Arrays:
        """As MessageCodec.read; Rejected for a rotation no controller may track."""
        norm, eta, eta_dot, eta_ddot = read_reference(doubles, self._starts)
        _accept_rotation(norm)
        return {'eta': eta, 'eta_dot': eta_dot, 'eta_ddot': eta_ddot}


def _accept_rotation(norm: float) -> None:
    """Rejected (`non_unit_quaternion`) for a quaternion whose |q| (`norm`) is off 1 by more
    than QUATERNION_NORM_TOLERANCE."""
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise Rejected('non_unit_quaternion', f'|q| = {norm:.6f}')


#: Message type -> codec class (ControllerState takes the controller kind).
CODECS: dict[str, type[MessageCodec]] = {codec.type_name: codec for codec in (
    ClockCodec, OdometryCodec, LumpedUncertaintyCodec, WrenchCodec, ActuatorCodec,
    ControllerStateCodec, ReferenceCodec)}


@cache
def codec(type_name: str, kind: str = 'usmc') -> MessageCodec:
    """The codec of a contract message type (`kind`: the controller, for ControllerState)."""
    cls = CODECS[type_name]
    return cls(kind) if cls is ControllerStateCodec else cls()


def topic_codec(topic: Topic, kind: str = 'usmc') -> MessageCodec:
    """The codec of a contract topic."""
    return codec(topic.type_name, kind)


DIAGNOSTICS_TYPE = 'diagnostic_msgs/msg/DiagnosticArray'


def encode_diagnostics(stamp: int, name: str, values: dict[str, object], level: int = 0,
                       message: str = 'ok') -> bytes:
    """diagnostic_msgs/DiagnosticArray with one status of node `name` (level 0 OK, 1 WARN,
    2 ERROR), its values as strings, stamped `stamp` (ns)."""
    sec, nanosec = divmod(stamp, NANOSECONDS)
    status = {'level': level, 'name': name, 'message': message, 'hardware_id': 'airship-sil',
              'values': [{'key': key, 'value': str(value)} for key, value in values.items()]}
    return encode_tree(message_class(DIAGNOSTICS_TYPE),
                       {'header': {'stamp': {'sec': sec, 'nanosec': nanosec}}, 'status': [status]})


def decode_diagnostics(data: bytes | memoryview) -> dict[str, dict[str, str]]:
    """Node name -> {key: value} of every status in one /diagnostics message, plus `level` and
    `message`."""
    tree = decode_tree(message_class(DIAGNOSTICS_TYPE), data)
    return {status['name']: {'level': str(status['level']), 'message': status['message'],
                             **{item['key']: item['value'] for item in status['values']}}
            for status in tree['status']}

