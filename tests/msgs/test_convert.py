"""The contract's codecs against rclpy's own serializer (the oracle), over random values.

Bytes agree everywhere but in alignment padding, whose content CDR leaves open (Fast DDS leaves
it uninitialised); decoding equals `deserialize_message`; core arrays survive a round trip.
"""

from __future__ import annotations

import math
import string

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from airship_msgs import codec, contract, convert

finite = st.floats(-1e6, 1e6, allow_nan=False)
vectors = st.lists(finite, min_size=6, max_size=6).map(np.array)
angles = st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1)).map(np.array)
stamps = st.integers(0, 2**31 * 10**9 - 1)
#: Frame ids, node and key names: ASCII (rclpy's serializer crashes on some other strings).
names = st.text(string.ascii_letters + string.digits + '_/. ', max_size=12)


def significant(cls: type, tree: object, data: bytes) -> bytes:
    """`data` with its padding bytes zeroed."""
    out = bytearray(data)
    for start, end in codec.padding_ranges(cls, tree):
        out[start:end] = bytes(end - start)
    return bytes(out)


def sample_message(type_name: str, draw: st.DrawFn) -> object:
    """A message object of `type_name` with random values, strings and sequence lengths."""
    cls = codec.message_class(type_name)

    def fill(slot_cls: type) -> object:
        message = slot_cls()
        for name, slot in zip(slot_cls.get_fields_and_field_types(), slot_cls.SLOT_TYPES):
            current = getattr(message, name)
            if isinstance(current, str):
                setattr(message, name, draw(names))
            elif isinstance(current, bool):
                setattr(message, name, draw(st.booleans()))
            elif isinstance(current, float):
                setattr(message, name, draw(finite))
            elif isinstance(current, bytes):
                setattr(message, name, bytes([draw(st.integers(0, 255))]))
            elif isinstance(current, int):
                setattr(message, name, draw(st.integers(0, 2**31 - 1)))
            elif isinstance(current, np.ndarray):
                current[:] = draw(st.lists(finite, min_size=len(current), max_size=len(current)))
            elif isinstance(current, list) and current and isinstance(current[0], bool):
                setattr(message, name, draw(st.lists(st.booleans(), min_size=len(current),
                                                     max_size=len(current))))
            elif isinstance(current, list):
                value_type = getattr(slot, 'value_type', None)
                count = draw(st.integers(0, 2))
                if hasattr(value_type, 'namespaces'):
                    nested = getattr(__import__('.'.join(value_type.namespaces), fromlist=['x']),
                                     value_type.name)
                    setattr(message, name, [fill(nested) for _ in range(count)])
                elif 'String' in type(value_type).__name__:
                    setattr(message, name, [draw(names) for _ in range(count)])
                else:
                    setattr(message, name, [draw(finite) for _ in range(count)])
            elif hasattr(current, 'get_fields_and_field_types'):
                setattr(message, name, fill(type(current)))
        return message

    return fill(cls)


CONTRACT_TYPES = sorted({topic.type_name for topic in contract.TOPICS})


@pytest.mark.parametrize('type_name', CONTRACT_TYPES)
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_encoding_matches_rclpy_and_decoding_matches_deserialize(type_name: str, data) -> None:
    cls = codec.message_class(type_name)
    message = sample_message(type_name, data.draw)
    oracle = serialize_message(message)
    ours = codec.encode_tree(cls, message)
    assert len(ours) == len(oracle)
    assert significant(cls, message, ours) == significant(cls, message, oracle)
    assert deserialize_message(ours, cls) == message
    assert codec.encode_tree(cls, codec.decode_tree(cls, oracle)) == ours


ODOMETRY_ARRAYS = st.fixed_dictionaries({
    'eta': st.tuples(finite, finite, finite).map(np.array), 'angles': angles, 'nu': vectors,
    'std': st.lists(st.floats(0, 10), min_size=12, max_size=12).map(np.array)})


def assert_carried_as_decoded(topic_codec: convert.MessageCodec, stamp: int, arrays: dict) -> None:
    """What the in-process loop hands a reader is, bit for bit, what decoding the bytes gives,
    and stays so while the codec carries the next message (no array of it shares the codec's
    buffer)."""
    decoded = topic_codec.decode(topic_codec.encode(stamp, arrays))
    carried = topic_codec.carried(arrays)
    topic_codec.carried(topic_codec.decode(topic_codec.layout.template))
    assert carried.keys() == decoded.keys()
    for key in decoded:
        np.testing.assert_array_equal(carried[key], decoded[key], err_msg=key)


@settings(max_examples=60, deadline=None)
@given(arrays=ODOMETRY_ARRAYS, stamp=stamps)
def test_odometry_codec_round_trip_and_oracle(arrays: dict, stamp: int) -> None:
    eta = np.concatenate([arrays['eta'], arrays['angles']])
    for topic in (contract.ODOM, contract.TRUTH_ODOM, contract.ESTIMATE_ODOM):
        topic_codec = convert.topic_codec(topic)
        data = topic_codec.encode(stamp, {'eta': eta, 'nu': arrays['nu'], 'std': arrays['std']})
        message = deserialize_message(data, topic_codec.message_class)
        header_stamp = message.header.stamp
        assert codec.stamp_ns(data) == stamp == header_stamp.sec * 10**9 + header_stamp.nanosec
        assert (message.header.frame_id, message.child_frame_id) == ('odom', 'base_link')
        assert message.pose.pose.position.z == pytest.approx(-eta[2])        # ENU: up
        assert message.twist.twist.linear.y == pytest.approx(-arrays['nu'][1])  # FLU: left
        back = topic_codec.decode(serialize_message(message))
        np.testing.assert_allclose(back['eta'], eta, rtol=1e-12, atol=1e-6)
        np.testing.assert_allclose(back['nu'], arrays['nu'])
        # std**2 underflows
        np.testing.assert_allclose(back['std'], arrays['std'], rtol=1e-12, atol=1e-150)
        assert_carried_as_decoded(topic_codec, stamp, {'eta': eta, 'nu': arrays['nu'],
                                                       'std': arrays['std']})


@settings(max_examples=60, deadline=None)
@given(a=vectors, b=vectors, c=vectors, angle=angles, flags=st.lists(st.booleans(), min_size=6,
                                                                    max_size=6), stamp=stamps,
       kind=st.sampled_from(['smc', 'usmc']))
def test_every_other_contract_codec_round_trips(a, b, c, angle, flags, stamp, kind) -> None:
    pose = np.concatenate([a[:3], angle])
    cases = {
        contract.ACTUATORS: {'u': a}, contract.APPLIED: {'u': b}, contract.WRENCH: {'wrench': a},
        contract.ESTIMATE_LUMPED_UNCERTAINTY: {'lumped_uncertainty': a,
                                               'covariance': np.outer(b, b)},
        contract.TRUTH_LUMPED_UNCERTAINTY: {'lumped_uncertainty': b, 'std': np.zeros(6)},
        contract.REFERENCE: {'eta': pose, 'eta_dot': b, 'eta_ddot': c},
        contract.CONTROLLER_STATE: {'sliding_surface': a, 'tracking_error': b,
                                    'eta_d': np.concatenate([a[:3], [0.0, 0.0, angle[2]]]),
                                    'saturated': np.array(flags)},
        contract.CLOCK: {},
    }
    for topic, arrays in cases.items():
        topic_codec = convert.topic_codec(topic, kind)
        data = topic_codec.encode(stamp, arrays)
        message = deserialize_message(data, topic_codec.message_class)       # the oracle reads it
        cls = topic_codec.message_class
        assert (significant(cls, message, serialize_message(message))
                == significant(cls, message, data))
        back = topic_codec.decode(serialize_message(message))
        assert codec.stamp_ns(data) == stamp
        assert_carried_as_decoded(topic_codec, stamp, arrays)
        for key, value in back.items():
            expected = arrays.get(key)
            if key == 'std' and expected is None:
                expected = np.sqrt(np.diag(arrays['covariance']))
            if expected is not None:
                np.testing.assert_allclose(np.asarray(value, dtype=float),
                                           np.asarray(expected, dtype=float),
                                           rtol=1e-12, atol=1e-9, err_msg=f'{topic.name} {key}')
    state = deserialize_message(convert.topic_codec(contract.CONTROLLER_STATE, kind).encode(
        stamp, cases[contract.CONTROLLER_STATE]),
        codec.message_class(contract.CONTROLLER_STATE.type_name))
    assert state.controller == kind and list(state.saturated) == flags


@pytest.mark.parametrize('type_name', sorted(convert.CODECS))
def test_each_codec_template_is_a_neutral_message_that_any_reader_accepts(type_name: str) -> None:
    """A codec runs both ways on its template when made (numba's first calls); the template is
    a message a reader accepts (a unit rotation), and its arrays encode back to it (to the
    round-off of a yaw through a rotation)."""
    message_codec = convert.codec(type_name)
    template = message_codec.layout.template
    arrays = message_codec.decode(template)
    again = message_codec.decode(message_codec.encode(0, arrays))
    assert again.keys() == arrays.keys()
    for name, values in arrays.items():
        np.testing.assert_allclose(again[name], values, rtol=0, atol=1e-15)
    message = deserialize_message(template, message_codec.message_class)
    rotations = [getattr(message.pose.pose, 'orientation', None)] if hasattr(message, 'pose') else (
        [point.transforms[0].rotation for point in getattr(message, 'points', [])])
    for rotation in rotations:
        assert (rotation.x, rotation.y, rotation.z, rotation.w) == (0.0, 0.0, 0.0, 1.0)


def test_whole_topics_decode_in_one_call_like_single_messages() -> None:
    """A node reads one message with its own reader (`read_odometry`, `read_reference`), a bag
    reader a whole topic with the rows kernels: the same arrays, bit for bit."""
    rng = np.random.default_rng(4)

    def pose() -> np.ndarray:
        return np.concatenate([rng.normal(size=3) * 100, rng.uniform(-3, 3, 3)])

    rows = {contract.ODOM: lambda: {'eta': pose(), 'nu': rng.normal(size=6),
                                    'std': rng.uniform(0, 1, 12)},
            contract.REFERENCE: lambda: {'eta': pose(), 'eta_dot': rng.normal(size=6),
                                         'eta_ddot': rng.normal(size=6)}}
    for topic, row in rows.items():
        topic_codec = convert.topic_codec(topic)
        messages = [topic_codec.encode(k * 2_000_000, row()) for k in range(50)]
        many = topic_codec.decode_many(messages)
        assert many['eta'].shape == (50, 6)
        for k, data in enumerate(messages):
            single = topic_codec.decode(data)
            assert single.keys() == many.keys()
            for key in single:
                np.testing.assert_array_equal(many[key][k], single[key], err_msg=key)


@pytest.mark.parametrize(('data', 'reason'), [
    (b'', 'shorter than the CDR encapsulation header'),
    (b'\x00\x01\x00\x00\x01', 'needs bytes'),
    (b'\x07\x07\x00\x00' + bytes(200), 'not plain CDR'),
])
def test_bytes_that_do_not_decode_are_codec_errors(data: bytes, reason: str) -> None:
    with pytest.raises(codec.CodecError, match=reason):
        convert.topic_codec(contract.ODOM).decode(data)


@pytest.mark.parametrize('type_name', [name for name in CONTRACT_TYPES
                                       if name != convert.DIAGNOSTICS_TYPE])
@given(data=st.data())
@settings(max_examples=60, deadline=None)
def test_a_layout_fits_exactly_the_bytes_of_its_shape(type_name: str, data) -> None:
    """A byte changed where the layout has a constant (the encapsulation, a frame id, a string
    or sequence length) makes the bytes not fit; one changed anywhere else does not, as bytes
    or as a memoryview (a bag's)."""
    layout = convert.codec(type_name).layout
    message = bytearray(layout.template)
    constant = np.zeros(len(message), bool)
    for part, _ in layout._constants:
        constant[part] = True
    index = data.draw(st.integers(0, len(message) - 1))
    message[index] ^= data.draw(st.integers(1, 255))
    for form in (bytes(message), memoryview(bytes(message))):
        assert layout.fits(form) is not bool(constant[index])
        assert not layout.fits(form[:-1])


def test_a_stamp_before_0_is_a_codec_error() -> None:
    """builtin_interfaces/Time's int32 sec takes it; ROS time and MCAP log times do not."""
    data = convert.topic_codec(contract.CLOCK).encode(0, {})
    negative = data[:4] + (-1).to_bytes(4, 'little', signed=True) + data[8:]
    assert deserialize_message(negative, convert.topic_codec(contract.CLOCK).message_class
                               ).clock.sec == -1
    with pytest.raises(codec.CodecError, match='before 0'):
        codec.stamp_ns(negative)


def test_a_sequence_length_past_the_end_is_a_codec_error() -> None:
    reference = convert.topic_codec(contract.REFERENCE)
    data = bytearray(reference.encode(0, {'eta': np.zeros(6), 'eta_dot': np.zeros(6),
                                          'eta_ddot': np.zeros(6)}))
    data[20:24] = (10**6).to_bytes(4, 'little')          # the joint_names count
    with pytest.raises(codec.CodecError):
        reference.decode(bytes(data))


def test_odometry_a_filter_must_not_fuse_is_rejected_with_its_reason() -> None:
    odometry = convert.topic_codec(contract.ODOM)
    cls = odometry.message_class
    good = deserialize_message(odometry.encode(0, {'eta': np.zeros(6), 'nu': np.zeros(6)}), cls)
    cases = {'non_finite': lambda m: setattr(m.pose.pose.position, 'x', math.nan),
             'non_unit_quaternion': lambda m: setattr(m.pose.pose.orientation, 'w', 2.0),
             'wrong_frame': lambda m: setattr(m.header, 'frame_id', 'map')}
    for reason, spoil in cases.items():
        message = deserialize_message(serialize_message(good), cls)
        spoil(message)
        with pytest.raises(convert.Rejected) as raised:
            odometry.decode(serialize_message(message))
        assert raised.value.reason == reason


@pytest.mark.parametrize('topic', [topic for topic in contract.TOPICS
                                   if topic not in (contract.CLOCK, contract.DIAGNOSTICS)],
                         ids=lambda topic: topic.name)
def test_a_value_no_core_may_take_is_rejected_in_every_field(topic: contract.Topic) -> None:
    """NaN or infinity in any float64 of any named field of a contract message: `non_finite`
    (a NaN command used to reach the plant and stop the run as a divergence)."""
    topic_codec = convert.topic_codec(topic)
    template = topic_codec.layout.template
    for name in topic_codec.fields:
        form, offset = topic_codec.layout.dtype.fields[name][:2]
        if form.base != np.float64:
            continue
        for index in range(max(form.shape[0] if form.shape else 1, 1)):
            for bad in (math.nan, math.inf):
                data = bytearray(template)
                data[offset + 8 * index:offset + 8 * index + 8] = np.float64(bad).tobytes()
                with pytest.raises(convert.Rejected) as raised:
                    topic_codec.decode(bytes(data))
                assert raised.value.reason == 'non_finite', (name, index)


@pytest.mark.parametrize('topic', [contract.ODOM, contract.REFERENCE], ids=lambda topic: topic.name)
def test_a_zero_or_stretched_rotation_is_rejected(topic: contract.Topic) -> None:
    """|q| off 1: `non_unit_quaternion` (a zero rotation in a reference used to raise
    ZeroDivisionError in the controller's decode and end its process)."""
    topic_codec = convert.topic_codec(topic)
    name = 'orientation' if topic is contract.ODOM else 'rotation'
    offset = topic_codec.layout.dtype.fields[name][1]
    for rotation in ([0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.01], [0.6, 0.0, 0.0, 0.9]):
        data = bytearray(topic_codec.layout.template)
        data[offset:offset + 32] = np.array(rotation).tobytes()
        with pytest.raises(convert.Rejected) as raised:
            topic_codec.decode(bytes(data))
        assert raised.value.reason == 'non_unit_quaternion', rotation
    near = bytearray(topic_codec.layout.template)                # within the tolerance
    near[offset:offset + 32] = np.array([0.0, 0.0, 0.0, 1.0005]).tobytes()
    assert np.isfinite(topic_codec.decode(bytes(near))['eta']).all()


def test_contract_names_resolve_under_the_namespace() -> None:
    assert contract.ODOM.resolved() == '/airship/odom'
    assert contract.CLOCK.resolved('/blimp2') == '/clock'
    assert (contract.ESTIMATE_LUMPED_UNCERTAINTY.resolved('/blimp2')
            == '/blimp2/estimate/lumped_uncertainty')
    assert ({topic.name for topic in contract.TOPICS if topic.truth}
            == {'truth/odom', 'truth/lumped_uncertainty'})
    assert len({t.name for t in contract.TOPICS}) == len(contract.TOPICS)
