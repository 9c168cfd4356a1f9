"""The recorder's MCAP writer makes the file the `mcap` library's Writer makes, byte for byte,
whatever the messages, their order and the flushes."""

from __future__ import annotations

import io

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.writer import CompressionType, Writer

from airship_sil.mcap_writer import ChunkedMcapWriter

TOPICS = ('/a', '/b', '/c')
#: (channel id, stamp in ns, data, flush after it)
messages = st.lists(st.tuples(st.integers(1, len(TOPICS)), st.integers(0, 2**63 - 1),
                              st.binary(max_size=300), st.booleans()), max_size=200)


def written(ours: bool, sequence: list[tuple[int, int, bytes, bool]], chunk_size: int) -> bytes:
    """The file of `sequence` with two schemas, three channels and a metadata record."""
    stream = io.BytesIO()
    if ours:
        writer: Writer | ChunkedMcapWriter = ChunkedMcapWriter(stream, chunk_size, 'ros2', 'test')
    else:
        writer = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                        enable_crcs=True, enable_data_crcs=True)
        writer.start(profile='ros2', library='test')
    schemas = [writer.register_schema(name, 'ros2msg', definition)
               for name, definition in (('p/msg/A', b'int32 x'), ('p/msg/B', b'float64 y\n' * 40))]
    for k, topic in enumerate(TOPICS):
        writer.register_channel(topic, 'cdr', schemas[k % 2], {'offered_qos_profiles': topic})
    for channel_id, stamp, data, flush in sequence:
        if ours:
            writer.add_message(channel_id, stamp, data)
        else:
            writer.add_message(channel_id, stamp, data, stamp)
        if flush:
            writer.flush()
    writer.add_metadata('rosbag2', {'serialized_metadata': 'x'})
    writer.finish()
    return stream.getvalue()


@settings(max_examples=60, deadline=None)
@given(sequence=messages, chunk_size=st.sampled_from([64, 1000, 1 << 20]))
def test_the_same_bytes_as_the_library(sequence: list[tuple[int, int, bytes, bool]],
                                       chunk_size: int) -> None:
    """Any messages (empty ones, stamps out of order, channels in any order), any flushes,
    chunks closed by size (64 bytes: after every message; the schemas alone fill one)."""
    assert written(True, sequence, chunk_size) == written(False, sequence, chunk_size)


def test_a_log_time_outside_uint64_is_refused() -> None:
    """The library's Writer raises struct.error; a jitted layout would wrap it silently."""
    writer = ChunkedMcapWriter(io.BytesIO(), 1 << 20, 'ros2', 'test')
    channel = writer.register_channel('/a', 'cdr', writer.register_schema('p/msg/A', 'ros2msg',
                                                                          b''), {})
    for stamp in (-1, 1 << 64):
        with pytest.raises(ValueError, match='MCAP times'):
            writer.add_message(channel, stamp, b'x')
