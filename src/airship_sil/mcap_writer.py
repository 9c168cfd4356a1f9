"""Writing an MCAP file of many small messages: the file the `mcap` library's Writer makes,
with a chunk's Message records laid out at once when it closes.

The library's Writer builds a Python record per message (4.6 us each, 6.3 with rosbags'
Writer.write around it; at 500 Hz the recorder writes 11 a step, in the loop's own process when
composed). Here a message is three list entries until its chunk closes (about 0.6 us); then the
chunk's Message records are laid out in one jitted pass, compressed (zstd, level 3 as the
library's) and written with message indexes made from arrays. Every other record is written
by the library's own record classes, in the library's order: tests hold the files to the
library's Writer byte for byte (zstd chunks, chunk and data-section CRCs, message indexes,
statistics, summary offsets).

The chunk is written in the caller's thread: a writer thread of its own (as rosbag2's recorder
has) made the composed graph with its recorder slower (six alternating pairs of 8000 steps:
1318-1554 against 1482-1780 steps/s), the loop waiting on the GIL that the thread takes back.
"""

from __future__ import annotations

import struct
import zlib
from collections import Counter
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC
from numba import njit

#: A Message record before its data: opcode, length, channel id, sequence, log and publish time.
_MESSAGE_HEADER_BYTES = 1 + 8 + 2 + 4 + 8 + 8
#: A MessageIndex record before its (log time, offset) pairs: opcode, length, channel id, size.
_MESSAGE_INDEX_HEADER = struct.Struct('<BQHI')
_FOOTER_START = struct.Struct('<BQQQ')


@njit(cache=True)
def _put_u64(out: np.ndarray, position: int, value: int) -> None:
    for byte in range(8):
        out[position + byte] = (value >> (8 * byte)) & 0xFF


@njit(cache=True)
def _lay_out_messages(out: np.ndarray, start: int, payload: np.ndarray, lengths: np.ndarray,
                      channels: np.ndarray, stamps: np.ndarray, offsets: np.ndarray) -> None:
    """Write the Message records of `lengths.size` messages (data concatenated in `payload`)
    into `out` from byte `start` on, log and publish time the stamp, sequence 0; `offsets`
    gets each record's offset in `out`."""
    position, source = start, 0
    for k in range(lengths.size):
        offsets[k] = position
        length = lengths[k]
        out[position] = 0x05                              # Opcode.MESSAGE
        _put_u64(out, position + 1, _MESSAGE_HEADER_BYTES - 9 + length)
        out[position + 9] = channels[k] & 0xFF
        out[position + 10] = (channels[k] >> 8) & 0xFF
        out[position + 11:position + 15] = 0               # sequence
        _put_u64(out, position + 15, stamps[k])
        _put_u64(out, position + 23, stamps[k])
        position += _MESSAGE_HEADER_BYTES
        out[position:position + length] = payload[source:source + length]
        position += length
        source += length


class ChunkedMcapWriter:
    """An MCAP file on `stream` (binary, positioned at its start): zstd chunks closed past
    `chunk_size` uncompressed bytes or at `flush`, CRCs of the chunks, of the data section and
    of the summary; every index the library writes (IndexType.ALL)."""

    def __init__(self, stream: BinaryIO, chunk_size: int, profile: str, library: str) -> None:
        self._stream = stream
        self._chunk_size = chunk_size
        self._data_crc = zlib.crc32(MCAP0_MAGIC)
        stream.write(MCAP0_MAGIC)
        records = RecordBuilder()
        Header(profile, library).write(records)
        self._write_data(records.end())
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._statistics = Statistics(attachment_count=0, channel_count=0,
                                      channel_message_counts={}, chunk_count=0, message_count=0,
                                      metadata_count=0, message_start_time=0, message_end_time=0,
                                      schema_count=0)
        #: The records of the chunk in progress written before its messages (schemas, channels).
        self._chunk_records = RecordBuilder()
        self._pending_channels: list[int] = []
        self._pending_stamps: list[int] = []
        self._pending_data: list[bytes] = []
        #: Uncompressed bytes of the chunk in progress, its records and its messages'.
        self._chunk_bytes = 0

    @property
    def statistics(self) -> Statistics:
        """The file's Statistics record as it stands: the messages of closed chunks."""
        return self._statistics

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A new schema (its record goes into the chunk in progress); its id."""
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._statistics.schema_count += 1
        self._add_record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str]) -> int:
        """A new channel (its record goes into the chunk in progress); its id."""
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=metadata)
        self._channels.append(channel)
        self._statistics.channel_count += 1
        self._add_record(channel)
        return channel.id

    def add_message(self, channel_id: int, stamp_ns: int, data: bytes) -> None:
        """Append one message of `channel_id`, log and publish time `stamp_ns` (ns, an MCAP
        uint64: ValueError otherwise, as the library's struct.error)."""
        if not 0 <= stamp_ns < 1 << 64:
            raise ValueError(f'log time {stamp_ns} ns: MCAP times are 0 to 2**64 - 1')
        self._pending_channels.append(channel_id)
        self._pending_stamps.append(stamp_ns)
        self._pending_data.append(data)
        self._chunk_bytes += _MESSAGE_HEADER_BYTES + len(data)
        if self._chunk_bytes > self._chunk_size:
            self._close_chunk()

    def flush(self) -> None:
        """Write the chunk in progress (if it holds a message) and flush the stream."""
        self._close_chunk()
        self._stream.flush()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A Metadata record in the data section, indexed in the summary."""
        records = RecordBuilder()
        Metadata(name=name, metadata=data).write(records)
        record = records.end()
        self._metadata_indexes.append(MetadataIndex(offset=self._stream.tell(),
                                                    length=len(record), name=name))
        self._statistics.metadata_count += 1
        self._write_data(record)

    def finish(self) -> None:
        """Close the last chunk, end the data section and write the summary and footer (the
        stream stays open)."""
        self._close_chunk()
        records = RecordBuilder()
        DataEnd(self._data_crc).write(records)
        self._write_data(records.end())
        summary_start = self._stream.tell()
        summary = RecordBuilder()
        offsets: list[SummaryOffset] = []
        groups = ((Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                  (Opcode.STATISTICS, [self._statistics]),
                  (Opcode.CHUNK_INDEX, self._chunk_indexes), (Opcode.ATTACHMENT_INDEX, []),
                  (Opcode.METADATA_INDEX, self._metadata_indexes))
        for opcode, group in groups:
            group_start = summary.count
            for record in group:
                record.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode,
                                         group_start=summary_start + group_start,
                                         group_length=summary.count - group_start))
        summary_offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        summary_data = summary.end()
        summary_crc = zlib.crc32(_FOOTER_START.pack(Opcode.FOOTER, 8 + 8 + 4, summary_start,
                                                    summary_offset_start),
                                 zlib.crc32(summary_data))
        self._stream.write(summary_data)
        records = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
               summary_crc=summary_crc).write(records)
        self._stream.write(records.end())
        self._stream.write(MCAP0_MAGIC)

    def _write_data(self, data: bytes | np.ndarray) -> None:
        self._data_crc = zlib.crc32(data, self._data_crc)
        self._stream.write(data)

    def _add_record(self, record: Schema | Channel) -> None:
        """A record into the chunk in progress, before its messages (as the library's writer
        puts schemas and channels)."""
        before = self._chunk_records.count
        record.write(self._chunk_records)
        self._chunk_bytes += self._chunk_records.count - before
        if self._chunk_bytes > self._chunk_size:
            self._close_chunk()

    def _close_chunk(self) -> None:
        """Write the chunk in progress, its message indexes and its chunk index entry, and
        count its messages into the statistics."""
        if not self._pending_stamps:
            return
        records = self._chunk_records.end()
        channels, stamps, data = self._pending_channels, self._pending_stamps, self._pending_data
        size = self._chunk_bytes
        self._pending_channels, self._pending_stamps, self._pending_data = [], [], []
        self._chunk_bytes = 0
        start, end = min(stamps), max(stamps)
        per_channel = Counter(channels)                          # in order of first message
        statistics = self._statistics
        statistics.message_start_time = (start if statistics.message_count == 0
                                         else min(start, statistics.message_start_time))
        statistics.message_end_time = max(end, statistics.message_end_time)
        statistics.message_count += len(stamps)
        counts = statistics.channel_message_counts
        for channel_id, count in per_channel.items():
            counts[channel_id] = counts.get(channel_id, 0) + count
        uncompressed = np.empty(size, np.uint8)
        uncompressed[:len(records)] = np.frombuffer(records, np.uint8)
        offsets = np.empty(len(stamps), np.int64)
        channel_ids, stamps_ns = np.array(channels, np.int64), np.array(stamps, np.int64)
        _lay_out_messages(uncompressed, len(records), np.frombuffer(b''.join(data), np.uint8),
                          np.fromiter(map(len, data), np.int64, len(data)), channel_ids,
                          stamps_ns, offsets)
        compressed = zstandard.compress(uncompressed)
        builder = RecordBuilder()
        Chunk(compression='zstd', data=compressed, message_start_time=start, message_end_time=end,
              uncompressed_crc=zlib.crc32(uncompressed), uncompressed_size=size).write(builder)
        chunk_record = builder.end()
        chunk_start = self._stream.tell()
        self._write_data(chunk_record)
        index_start = self._stream.tell()
        index_offsets: dict[int, int] = {}
        indexes = bytearray()
        for channel_id in per_channel:
            mine = channel_ids == channel_id
            index_offsets[channel_id] = index_start + len(indexes)
            pairs = np.column_stack((stamps_ns[mine], offsets[mine])).astype('<u8').tobytes()
            indexes += _MESSAGE_INDEX_HEADER.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(pairs),
                                                  channel_id, len(pairs))
            indexes += pairs
        index_data = bytes(indexes)
        self._write_data(index_data)
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=chunk_start,
            chunk_length=len(chunk_record), message_index_offsets=index_offsets,
            message_index_length=len(index_data), compression='zstd',
            compressed_size=len(compressed), uncompressed_size=size))
        statistics.chunk_count += 1

