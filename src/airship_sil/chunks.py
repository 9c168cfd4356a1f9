"""Reading an MCAP file chunk by chunk: every chunk's CRC checked, its records walked by a
jitted loop, each topic's messages gathered into rows and decoded a batch at a time.

The Python MCAP readers (rosbags', the `mcap` library's) parse records one by one at about
8-10 us a message, 10 s for a 200 s run; this reads the same file at about a million messages
a second (`benchmarks/bench_analysis.py`), and tests hold it to rosbags' reading of the same
bags, message for message. A chunk that fails its CRC or does not decompress is reported (its
stamp-time span, and from the message indexes outside it, how many messages of which topics
are lost), and the rest is read.
"""

from __future__ import annotations

import struct
import zlib
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
import zstandard
from lz4.frame import decompress as lz4_decompress
from numba import njit

from airship_msgs.codec import stamp_ns

_FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _MESSAGE_INDEX, _CHUNK_INDEX = (
    0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08)
#: What an MCAP file starts and ends with.
MCAP_MAGIC = b'\x89MCAP0\r\n'
_CHUNK_HEADER = struct.Struct('<BQQQQI')          # opcode, length, start, end, size, crc
_FOOTER_RECORD = struct.Struct('<BQQQI')          # opcode, length, summary start, offsets, crc
_RECORD_HEADER = struct.Struct('<BQ')
_CHUNK_INDEX_TIMES = struct.Struct('<QQQQI')      # start, end, chunk offset, length, map size
#: Chunks decompressed and gathered at a time, into buffers that are reused: on this machine
#: the page faults of fresh memory cost as much as the copies.
BATCH_CHUNKS = 32

class Decoder(Protocol):
    """What decodes one topic: which rows of an (n, width) uint8 array (n messages) have its
    layout, and the arrays of those (a contract codec is one)."""

    def decode_fitting(self, rows: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]: ...


class ChunkError(Exception):
    """The file cannot be read chunk by chunk (no summary: a recorder killed mid-run)."""


@dataclass(frozen=True)
class ChunkIndex:
    """Where one chunk is and what it holds (the summary's ChunkIndex record; times in ns)."""

    message_start_time: int
    message_end_time: int
    chunk_start_offset: int
    chunk_length: int
    message_index_length: int
    uncompressed_size: int


@dataclass(frozen=True)
class Summary:
    """What the summary section of an MCAP file says: topic and schema name by channel id, and
    the chunks in file order."""

    topics: dict[int, str]
    types: dict[str, str]
    chunks: list[ChunkIndex]


def _string(data: bytes, position: int) -> tuple[str, int]:
    (length,) = struct.unpack_from('<I', data, position)
    end = position + 4 + length
    return data[position + 4:end].decode(), end


def read_summary(data: bytes) -> Summary:
    """Parse the summary section of the MCAP file `data` (the footer says where it is; its CRC
    is checked when the writer set one); ChunkError if there is none or it is not sound."""
    footer = len(data) - len(MCAP_MAGIC) - _FOOTER_RECORD.size
    if footer < len(MCAP_MAGIC) or data[-len(MCAP_MAGIC):] != MCAP_MAGIC:
        raise ChunkError('no MCAP footer (the file was cut short)')
    opcode, _, start, offsets, crc = _FOOTER_RECORD.unpack_from(data, footer)
    if opcode != _FOOTER or not len(MCAP_MAGIC) <= start <= footer:
        raise ChunkError('no summary to find its chunks by' if opcode == _FOOTER and start == 0
                         else 'the footer does not point at a summary')
    if crc and zlib.crc32(data[start:footer + _FOOTER_RECORD.size - 4]) != crc:
        raise ChunkError('the summary fails its CRC')
    end = offsets if start < offsets <= footer else footer
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}
    chunks: list[ChunkIndex] = []
    position = start
    try:
        while position + _RECORD_HEADER.size <= end:
            opcode, length = _RECORD_HEADER.unpack_from(data, position)
            body = position + _RECORD_HEADER.size
            if opcode == _SCHEMA:
                (schema_id,) = struct.unpack_from('<H', data, body)
                schemas[schema_id] = _string(data, body + 2)[0]
            elif opcode == _CHANNEL:
                channel_id, schema_id = struct.unpack_from('<HH', data, body)
                channels[channel_id] = (_string(data, body + 4)[0], schema_id)
            elif opcode == _CHUNK_INDEX:
                first, last, offset, chunk_length, map_size = _CHUNK_INDEX_TIMES.unpack_from(
                    data, body)
                rest = body + _CHUNK_INDEX_TIMES.size + map_size
                (index_length,) = struct.unpack_from('<Q', data, rest)
                _, after = _string(data, rest + 8)
                _, uncompressed = struct.unpack_from('<QQ', data, after)
                chunks.append(ChunkIndex(first, last, offset, chunk_length, index_length,
                                         uncompressed))
            position = body + length
    except (struct.error, UnicodeDecodeError) as exc:
        raise ChunkError(f'the summary is not sound ({exc})') from None
    return Summary({channel_id: topic for channel_id, (topic, _) in channels.items()},
                   {topic: schemas.get(schema_id, '') for topic, schema_id in channels.values()},
                   sorted(chunks, key=lambda chunk: chunk.chunk_start_offset))


@dataclass
class DamagedChunk:
    """One chunk that could not be read: where, what was in it, why."""

    offset: int
    start_ns: int
    end_ns: int
    lost: dict[str, int]
    reason: str

    def describe(self) -> str:
        lost = ', '.join(f'{topic} {count}' for topic, count in sorted(self.lost.items()))
        return (f'chunk at byte {self.offset} ({self.start_ns / 1e9:.3f}-{self.end_ns / 1e9:.3f} s '
                f'of stamp time) is damaged ({self.reason}): lost {sum(self.lost.values())} '
                f'messages ({lost})')


@dataclass
class TopicMessages:
    """The messages of one topic in file order: log times and header stamps (ns), the first
    message, and either their decoded arrays (a topic read with a decoder) or their bytes."""

    log_times: np.ndarray
    stamps_ns: np.ndarray
    first: bytes
    decoded: dict[str, np.ndarray] | None = None
    items: list[bytes] = field(default_factory=list)
    #: Messages of another layout than the topic's (a decoded topic skips them).
    skipped: int = 0

    def __len__(self) -> int:
        return len(self.log_times)


@dataclass
class Recording:
    """What an MCAP file holds: each topic's messages and message type (its schema's name),
    and the chunks that could not be read."""

    topics: dict[str, TopicMessages]
    types: dict[str, str]
    damaged: list[DamagedChunk]


@dataclass
class _Gathered:
    """One topic's messages while read_topics goes through the batches."""

    times: list[np.ndarray] = field(default_factory=list)
    stamps: list[np.ndarray] = field(default_factory=list)
    decoded: list[dict[str, np.ndarray]] = field(default_factory=list)
    items: list[bytes] = field(default_factory=list)
    first: bytes = b''
    skipped: int = 0
    rows: np.ndarray = field(default_factory=lambda: np.empty(0, np.uint8))   # reused buffer

    def finish(self) -> TopicMessages:
        decoded = ({key: np.concatenate([part[key] for part in self.decoded])
                    for key in self.decoded[0]} if self.decoded else None)
        empty = np.empty(0, np.int64)                    # not one message had the layout
        return TopicMessages(np.concatenate(self.times) if self.times else empty,
                             np.concatenate(self.stamps) if self.stamps else empty, self.first,
                             decoded, self.items, self.skipped)


@njit(cache=True)
def _walk(records: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Channel id, log time, data offset and data length of every Message record in the
    uncompressed records of one chunk (other records are skipped)."""
    size = records.size
    capacity = max(16, size // 64)
    channels = np.empty(capacity, np.int64)
    times = np.empty(capacity, np.int64)
    offsets = np.empty(capacity, np.int64)
    lengths = np.empty(capacity, np.int64)
    count = 0
    position = 0
    while position + 9 <= size:
        opcode = records[position]
        length = 0
        for byte in range(8):
            length |= np.int64(records[position + 1 + byte]) << (8 * byte)
        body = position + 9
        if length < 0 or body + length > size:
            break                                              # a record cut short
        if opcode == _MESSAGE and length >= 22:
            if count == capacity:
                capacity *= 2
                channels = _grow(channels, capacity)
                times = _grow(times, capacity)
                offsets = _grow(offsets, capacity)
                lengths = _grow(lengths, capacity)
            channels[count] = np.int64(records[body]) | (np.int64(records[body + 1]) << 8)
            time = np.int64(0)
            for byte in range(8):
                time |= np.int64(records[body + 6 + byte]) << (8 * byte)
            times[count] = time
            offsets[count] = body + 22
            lengths[count] = length - 22
            count += 1
        position = body + length
    return channels[:count], times[:count], offsets[:count], lengths[:count]


@njit(cache=True)
def _grow(array: np.ndarray, capacity: int) -> np.ndarray:
    grown = np.empty(capacity, array.dtype)
    grown[:array.size] = array
    return grown


@njit(cache=True)
def _gather_rows(records: np.ndarray, offsets: np.ndarray, lengths: np.ndarray, width: int,
                 flat: np.ndarray) -> np.ndarray:
    """The message at each offset of `records` as the rows of one (n, width) array laid in
    `flat` (a shorter message is zero-padded: the CDR pads lengths to 4 bytes)."""
    for i in range(offsets.size):
        row = flat[i * width:(i + 1) * width]
        row[:lengths[i]] = records[offsets[i]:offsets[i] + lengths[i]]
        row[lengths[i]:] = 0
    return flat[:offsets.size * width].reshape(offsets.size, width)


def _stamps(rows: np.ndarray) -> np.ndarray:
    """The builtin_interfaces/Time every contract message starts with (after the 4 bytes of
    CDR encapsulation), ns."""
    sec = rows[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64)
    nanosec = rows[:, 8:12].copy().view('<u4')[:, 0].astype(np.int64)
    return sec * 1_000_000_000 + nanosec


def _open_chunk(data: bytes, start: int, into: np.ndarray) -> str | None:
    """Decompress the records of the chunk record at `start` into `into` (its uncompressed
    size, from the chunk index) and check its CRC; None, or what is wrong with it."""
    try:
        opcode, _, _, _, size, crc = _CHUNK_HEADER.unpack_from(data, start)
        if opcode != _CHUNK:
            return f'opcode {opcode:#x} where the index has a chunk'
        (name_length,) = struct.unpack_from('<I', data, start + _CHUNK_HEADER.size)
        name_end = start + _CHUNK_HEADER.size + 4 + name_length
        compression = data[start + _CHUNK_HEADER.size + 4:name_end].decode()
        (records_length,) = struct.unpack_from('<Q', data, name_end)
        if name_end + 8 + records_length > len(data):
            return 'the chunk runs past the end of the file'
        if size != into.size:
            return f'{size} bytes where the chunk index says {into.size}'
        compressed = data[name_end + 8:name_end + 8 + records_length]
        if compression == 'zstd':
            with zstandard.ZstdDecompressor().stream_reader(compressed) as reader:
                written = reader.readinto(memoryview(into))
        elif compression in ('lz4', ''):
            records = lz4_decompress(compressed) if compression == 'lz4' else compressed
            written = len(records)
            into[:min(written, size)] = np.frombuffer(records, np.uint8)[:size]
        else:
            return f'unknown compression {compression!r}'
    except (ValueError, struct.error, zstandard.ZstdError, RuntimeError, UnicodeDecodeError) as exc:
        return str(exc) or type(exc).__name__
    if written != size:
        return f'{written} bytes where the chunk says {size}'
    if crc and zlib.crc32(into) != crc:
        return 'CRC mismatch'
    return None


def _index_counts(buffer: memoryview, start: int, end: int) -> dict[int, int]:
    """Messages per channel from the MessageIndex records in [start, end) (after a chunk)."""
    counts: dict[int, int] = {}
    position = start
    while position + 9 <= end:
        opcode, length = buffer[position], struct.unpack_from('<Q', buffer, position + 1)[0]
        if opcode == _MESSAGE_INDEX and length >= 6:
            channel, records = struct.unpack_from('<HI', buffer, position + 9)
            counts[channel] = counts.get(channel, 0) + records // 16
        position += 9 + length
    return counts


def read_topics(path: Path, decoders: dict[str, Decoder] | None = None) -> Recording:
    """Every message of the MCAP file `path` by topic (file order), the topics' types and the
    damaged chunks. A topic with a decoder (by topic name) is decoded a batch of chunks at a
    time and keeps no bytes; the others keep each message's bytes. ChunkError if the file has
    no summary to find its chunks by; decoders raise what they raise."""
    decoders = decoders or {}
    data = Path(path).read_bytes()
    try:
        summary = read_summary(data)
    except ChunkError as exc:
        raise ChunkError(f'{path}: {exc}') from None
    topics, types, indexes = summary.topics, summary.types, summary.chunks
    batches = [indexes[i:i + BATCH_CHUNKS] for i in range(0, len(indexes), BATCH_CHUNKS)]
    largest = max((sum(index.uncompressed_size for index in batch) for batch in batches), default=0)
    buffers = (np.empty(largest, np.uint8), np.empty(largest, np.uint8))
    gathered: dict[int, _Gathered] = {}
    damaged: list[DamagedChunk] = []

    def open_batch(number: int) -> list[Future[str | None]]:
        """Start decompressing batch `number` into its buffer (two threads: zstd and crc32
        release the GIL), while the previous batch is walked and decoded."""
        batch, buffer = batches[number], buffers[number % 2]
        bases = np.cumsum([0] + [index.uncompressed_size for index in batch])
        return [pool.submit(_open_chunk, data, index.chunk_start_offset,
                            buffer[bases[i]:bases[i + 1]]) for i, index in enumerate(batch)]

    with ThreadPoolExecutor(max_workers=2) as pool:
        pending = open_batch(0) if batches else []
        for number, batch in enumerate(batches):
            problems = [future.result() for future in pending]
            pending = open_batch(number + 1) if number + 1 < len(batches) else []
            buffer = buffers[number % 2]
            bases = np.cumsum([0] + [index.uncompressed_size for index in batch])
            walks = []
            for i, (index, problem) in enumerate(zip(batch, problems)):
                if problem is None:
                    channels, times, offsets, lengths = _walk(buffer[bases[i]:bases[i + 1]])
                    walks.append((channels, times, offsets + bases[i], lengths))
                    continue
                end = index.chunk_start_offset + index.chunk_length
                counts = _index_counts(memoryview(data), end, end + index.message_index_length)
                damaged.append(DamagedChunk(
                    index.chunk_start_offset, index.message_start_time, index.message_end_time,
                    {topics.get(c, f'channel {c}'): n for c, n in counts.items()}, problem))
            if walks:
                _take_batch(buffer, walks, gathered, topics, decoders)
    return Recording({topics.get(channel, f'channel {channel}'): topic.finish()
                      for channel, topic in gathered.items()}, types, damaged)


def _take_batch(buffer: np.ndarray, walks: list[tuple[np.ndarray, ...]],
                gathered: dict[int, _Gathered], topics: dict[int, str],
                decoders: dict[str, Decoder]) -> None:
    """Add one batch's messages to `gathered`: decoded rows, or bytes."""
    channels, times, offsets, lengths = (np.concatenate(column) for column in zip(*walks))
    for channel in np.flatnonzero(np.bincount(channels)):
        chosen = np.flatnonzero(channels == channel)
        topic = gathered.setdefault(int(channel), _Gathered())
        name = topics.get(int(channel), f'channel {channel}')
        chosen_offsets, chosen_lengths = offsets[chosen], lengths[chosen]
        if not topic.times:
            topic.first = buffer[chosen_offsets[0]:chosen_offsets[0] + chosen_lengths[0]].tobytes()
        decoder = decoders.get(name)
        if decoder is not None:
            # The topic's layout is its most common size (as serialised, or padded to 4 bytes);
            # messages of another (a real vehicle's other frame, say) are counted and skipped.
            sizes, counts = np.unique(chosen_lengths, return_counts=True)
            width = int(sizes[np.argmax(counts)])
            near = np.flatnonzero((chosen_lengths <= width)
                                  & (chosen_lengths >= max(width - 3, 12)))
            if topic.rows.size < near.size * width:
                topic.rows = np.empty(near.size * width * 5 // 4, np.uint8)
            rows = _gather_rows(buffer, chosen_offsets[near], chosen_lengths[near], width,
                                topic.rows)
            fit, decoded = decoder.decode_fitting(rows)
            if not fit.all():
                rows, near = rows[fit], near[fit]
            topic.skipped += chosen.size - near.size
            if near.size:
                topic.times.append(times[chosen[near]])
                topic.stamps.append(_stamps(rows))
                topic.decoded.append(decoded)
        else:
            topic.times.append(times[chosen])
            items = [buffer[offset:offset + length].tobytes()
                     for offset, length in zip(chosen_offsets, chosen_lengths)]
            topic.stamps.append(np.array([stamp_ns(item) for item in items], np.int64))
            topic.items.extend(items)
