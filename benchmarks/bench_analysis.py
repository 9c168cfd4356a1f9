"""Bags of a 200 s run at 500 Hz (100k steps, 11 topics, 1.1M messages): reading and decoding
them (target <= 1.5 s, >= 1M messages/s; the median of READS reads), the metrics (<= 0.2 s; the
reference's feasibility, which they include, timed on its own before), their size against the bags
of before (rosbags' own MCAP writer: chunks uncompressed, flushed every 0.02 s), and what the
recorder pays per message to write them, before and after; the MCAP layer alone, the `mcap`
library's Writer against ours (`airship_sil.mcap_writer`, the same file); all measured in one run.

The run is the paper scenario in process, written through the nodes' codecs
(`airship_sil.bag.write_run_bag`, a chunk every 0.25 s of sim time as the recorder does).
Figures go to benchmarks/results/analysis.json. `python benchmarks/bench_analysis.py`.
"""

from __future__ import annotations

import io
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from results_file import write_results
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from airship_controller.trajectory import make_trajectory
from airship_model.scenario import load_scenario
from airship_msgs import contract
from airship_sil.bag import CHUNK_BYTES, BagWriter, read_run, typestore, write_run_bag
from airship_sil.chunks import read_topics
from airship_sil.loop import run_scenario
from airship_sil.mcap_writer import ChunkedMcapWriter
from airship_sil.metrics import feasibility, metrics_document
from airship_sil.report import write_figures
from airship_sil.runlog import RunLog

#: Reads of the bag timed; the median is the figure (this machine's timings vary by half).
READS = 7
#: Steps of the sample on which the two writers are timed against each other.
SAMPLE_STEPS = 5000


def encoded_sample(log: RunLog, steps: int) -> list[tuple[str, int, bytes]]:
    """(topic, stamp, CDR) of the first `steps` steps, as the recorder receives them."""
    sample_bag = Path(tempfile.mkdtemp(prefix='bench-sample-')) / 'bag'
    write_run_bag(log, sample_bag, {}, steps=steps)
    with Reader(sample_bag) as reader:
        return [(connection.topic, stamp, bytes(raw))
                for connection, stamp, raw in reader.messages()]


def write_as_recorded(messages: list[tuple[str, int, bytes]],
                      write: Callable[[str, int, bytes], None], flush: Callable[[], None],
                      flush_ns: int) -> None:
    """`write` each of `messages` (topic, stamp in ns, CDR) and `flush` every `flush_ns` of
    stamp time, as the recorder does."""
    next_flush = flush_ns
    for topic, stamp, data in messages:
        write(topic, stamp, data)
        if stamp >= next_flush:
            flush()
            next_flush = stamp + flush_ns


def writer_cost(messages: list[tuple[str, int, bytes]], directory: Path, new: bool
                ) -> tuple[float, int]:
    """Seconds per message to write `messages` with the recorder's flushes, and the bag's size:
    the new writer (zstd chunks, CRCs, a chunk per 0.25 s) or rosbags' own (before)."""
    topics = {topic.resolved(): topic.type_name for topic in contract.TOPICS}
    flush_ns = 250_000_000 if new else 20_000_000
    start = time.perf_counter()
    if new:
        writer = BagWriter(directory, topics)
        write, flush, close = writer.write, writer.flush, writer.close
    else:
        plain = Writer(directory, version=9, storage_plugin=StoragePlugin.MCAP)
        plain.open()
        store = typestore()
        connections = {name: plain.add_connection(name, kind, typestore=store)
                       for name, kind in topics.items()}

        def write(topic: str, stamp: int, data: bytes) -> None:
            plain.write(connections[topic], stamp, data)

        def flush() -> None:
            if plain.storage.chunk.msgs:
                plain.storage.close_chunk()

        def close() -> None:
            plain.close()
    write_as_recorded(messages, write, flush, flush_ns)
    close()
    seconds = time.perf_counter() - start
    return seconds / len(messages), sum(p.stat().st_size for p in directory.iterdir())


def mcap_cost(messages: list[tuple[str, int, bytes]], ours: bool) -> float:
    """Seconds per message to write `messages` as one MCAP file in memory, a chunk every 0.25 s
    of stamp time as the recorder flushes: the `mcap` library's Writer or ChunkedMcapWriter."""
    stream = io.BytesIO()
    writer: McapWriter | ChunkedMcapWriter
    if ours:
        writer = ChunkedMcapWriter(stream, CHUNK_BYTES, 'ros2', 'bench')
    else:
        writer = McapWriter(stream, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD,
                            enable_crcs=True, enable_data_crcs=True)
        writer.start(profile='ros2', library='bench')
    schema = writer.register_schema('bench/msg/Any', 'ros2msg', b'')
    channels = {topic: writer.register_channel(topic, 'cdr', schema, {})
                for topic in dict.fromkeys(topic for topic, _, _ in messages)}
    add = writer.add_message

    def write(topic: str, stamp: int, data: bytes) -> None:
        if ours:
            add(channels[topic], stamp, data)
        else:
            add(channels[topic], stamp, data, stamp)             # and the publish time
    start = time.perf_counter()
    write_as_recorded(messages, write, writer.flush, 250_000_000)
    writer.finish()
    return (time.perf_counter() - start) / len(messages)


def main() -> None:
    scenario = load_scenario('paper')
    log = run_scenario(scenario, 'usmc')
    root = Path(tempfile.mkdtemp(prefix='bench-analysis-'))
    bag = root / 'bag'
    start = time.perf_counter()
    write_run_bag(log, bag, {'scenario_source': 'paper', 'duration_s': scenario.duration_s,
                             'seed': scenario.seed, 'controller': 'usmc'}, flush_steps=125)
    write_s = time.perf_counter() - start
    observation_points = make_trajectory(scenario.trajectory).observation_points
    read_run(bag, observation_points)                             # numba caches, file cache
    reads = []
    for _ in range(READS):
        start = time.perf_counter()
        recorded = read_run(bag, observation_points)
        reads.append(time.perf_counter() - start)
    read_s = statistics.median(reads)
    messages = sum(len(topic) for topic in read_topics(next(bag.glob('*.mcap'))).topics.values())
    start = time.perf_counter()
    with Reader(bag) as reader:
        rosbags_messages = sum(1 for _ in reader.messages())
    rosbags_s = time.perf_counter() - start
    start = time.perf_counter()
    feasibility(recorded, scenario, scenario.load_vehicle())     # kept with the log
    feasibility_s = time.perf_counter() - start
    start = time.perf_counter()
    metrics_document(scenario, {'usmc': recorded}, scenario.load_vehicle())
    metrics_s = time.perf_counter() - start
    start = time.perf_counter()
    write_figures({'usmc': recorded}, scenario, scenario.load_vehicle(), root / 'figures')
    figures_s = time.perf_counter() - start

    sample = encoded_sample(log, SAMPLE_STEPS)
    before_s, before_bytes = writer_cost(sample, root / 'before', new=False)
    after_s, after_bytes = writer_cost(sample, root / 'after', new=True)
    library_s = [mcap_cost(sample, ours=False) for _ in range(3)]
    ours_s = [mcap_cost(sample, ours=True) for _ in range(3)]
    write_results('analysis', {
        'steps': len(recorded['t']), 'messages': messages,
        'bag_size_MB': round(sum(p.stat().st_size for p in bag.iterdir()) / 1e6, 1),
        'write_run_bag_s': round(write_s, 1),
        'read_and_decode_s': round(read_s, 3), 'target_read_and_decode_s': 1.5,
        'read_and_decode_each_s': [round(seconds, 3) for seconds in reads],
        'read_messages_per_s': round(messages / read_s),
        'read_messages_per_s_fastest': round(messages / min(reads)),
        'rosbags_read_s': round(rosbags_s, 2), 'rosbags_messages': rosbags_messages,
        'read_speedup_over_rosbags': round(rosbags_s / read_s, 1),
        'metrics_s': round(metrics_s, 3), 'target_metrics_s': 0.2,
        'feasibility_s': round(feasibility_s, 2),
        'figures_s': round(figures_s, 2),
        'sample_messages': len(sample),
        'recorder_write_us_per_message_before': round(before_s * 1e6, 2),
        'recorder_write_us_per_message_after': round(after_s * 1e6, 2),
        'mcap_write_us_per_message_library_best_of_3': round(min(library_s) * 1e6, 2),
        'mcap_write_us_per_message_ours_best_of_3': round(min(ours_s) * 1e6, 2),
        'bag_size_after_over_before': round(after_bytes / before_bytes, 3),
        'target_size_ratio': 0.40})


if __name__ == '__main__':
    main()
