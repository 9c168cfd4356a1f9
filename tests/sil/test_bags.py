"""Our bags: zstd chunks with CRCs, read by our chunk reader exactly as rosbags reads them,
decoded by a third party's MCAP ROS 2 reader, and self-contained (analysed after the scenario
file they were flown with is gone)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from airship_controller.smc import load_controller_config
from airship_estimator.ukf import load_observer_config
from airship_model.scenario import load_scenario
from airship_msgs import contract
from airship_sil.analysis import bag_scenario
from airship_sil.bag import bag_metadata, mcap_file, read_run, write_run_bag
from airship_sil.chunks import ChunkError, read_summary, read_topics
from airship_sil.cli import main
from airship_sil.graph import resolved_run
from airship_sil.loop import run_scenario
from airship_sil.runlog import SIGNALS

DURATION_S = 0.4
PAPER = Path(__file__).parents[2] / 'src' / 'airship_model' / 'scenarios' / 'paper.yaml'


@pytest.fixture(scope='module')
def flown(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    """A short run from a scenario file of its own, written as the recorder writes it and
    carrying what the recorder's bags carry; (bag, in-process log)."""
    root = tmp_path_factory.mktemp('flown')
    scenario_file = root / 'mine.yaml'
    scenario_file.write_text(PAPER.read_text().replace('name: paper', 'name: mine'))
    scenario = load_scenario(scenario_file, duration_s=DURATION_S, seed=4)
    log = run_scenario(scenario, 'usmc')
    run = {'scenario_source': str(scenario_file), 'scenario': scenario.name,
           'duration_s': DURATION_S, 'seed': 4, 'controller': 'usmc',
           **resolved_run(scenario, load_observer_config(), load_controller_config(kind='usmc'))}
    return write_run_bag(log, root / 'bag', run, flush_steps=50), log


def test_chunks_are_zstd_with_crcs(flown) -> None:
    bag, _ = flown
    with mcap_file(bag).open('rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary.chunk_indexes
    assert {chunk.compression for chunk in summary.chunk_indexes} == {'zstd'}
    assert all(chunk.compressed_size < chunk.uncompressed_size for chunk in summary.chunk_indexes)
    data = mcap_file(bag).read_bytes()
    for chunk in summary.chunk_indexes:                 # the uncompressed CRC of each chunk
        crc = int.from_bytes(data[chunk.chunk_start_offset + 33:chunk.chunk_start_offset + 37],
                             'little')
        assert crc != 0


def test_our_summary_parse_equals_the_mcap_library_s(flown) -> None:
    bag, _ = flown
    with mcap_file(bag).open('rb') as stream:
        theirs = make_reader(stream).get_summary()
    ours = read_summary(mcap_file(bag).read_bytes())
    assert ours.topics == {i: channel.topic for i, channel in theirs.channels.items()}
    assert ours.types == {channel.topic: theirs.schemas[channel.schema_id].name
                          for channel in theirs.channels.values()}
    fields = ('message_start_time', 'message_end_time', 'chunk_start_offset', 'chunk_length',
              'message_index_length', 'uncompressed_size')
    expected = sorted(theirs.chunk_indexes, key=lambda chunk: chunk.chunk_start_offset)
    assert [[getattr(c, f) for f in fields] for c in ours.chunks] == \
        [[getattr(c, f) for f in fields] for c in expected]


def test_a_summary_that_fails_its_crc_is_refused(flown, tmp_path: Path) -> None:
    bag, _ = flown
    data = bytearray(mcap_file(bag).read_bytes())
    footer = len(data) - 8 - 29
    start = int.from_bytes(data[footer + 9:footer + 17], 'little')
    data[start + 20] ^= 0xFF                                  # a byte of the summary
    with pytest.raises(ChunkError, match='the summary fails its CRC'):
        read_summary(bytes(data))
    with pytest.raises(ChunkError, match='cut short'):
        read_summary(bytes(data[:-3]))


def test_the_chunk_reader_reads_what_rosbags_reads(flown) -> None:
    bag, _ = flown
    expected: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(bag) as reader:
        for connection, stamp, raw in reader.messages():
            expected.setdefault(connection.topic, []).append((stamp, bytes(raw)))
    recording = read_topics(mcap_file(bag))               # no decoders: the bytes themselves
    assert set(recording.topics) == set(expected) and not recording.damaged
    for topic, messages in expected.items():
        got = recording.topics[topic]
        assert got.items == [raw for _, raw in messages], topic
        assert list(got.log_times) == [stamp for stamp, _ in messages], topic


def test_metadata_yaml_counts_what_the_mcap_file_holds(flown) -> None:
    """metadata.yaml (rosbags' Reader reads it, as ROS 2 tools do): each topic's count, the
    start and the duration, against the messages in the MCAP file."""
    bag, _ = flown
    counts: dict[str, int] = {}
    stamps = []
    with mcap_file(bag).open('rb') as stream:
        for _, channel, message in make_reader(stream).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            stamps.append(message.log_time)
    with Reader(bag) as reader:
        assert {connection.topic: connection.msgcount for connection in reader.connections
                if connection.msgcount} == counts
        assert reader.message_count == len(stamps)
        assert (reader.start_time, reader.duration) == (min(stamps), max(stamps) - min(stamps) + 1)


def test_a_third_party_reader_decodes_every_topic(flown) -> None:
    bag, _ = flown
    seen: dict[str, int] = {}
    with mcap_file(bag).open('rb') as stream:
        for _, channel, message, decoded in make_reader(
                stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            clock = channel.topic == contract.CLOCK.resolved()
            stamp = decoded.clock if clock else decoded.header.stamp
            assert stamp.sec * 1_000_000_000 + stamp.nanosec == message.log_time
    steps = round(DURATION_S / 0.002)
    assert seen == {topic.resolved(): steps for topic in contract.TOPICS
                    if topic is not contract.DIAGNOSTICS}


def test_read_run_gives_the_signals_of_the_run(flown) -> None:
    bag, log = flown
    recorded = read_run(bag, {})
    for name in SIGNALS:
        np.testing.assert_allclose(recorded[name], log[name], rtol=0, atol=1e-12, err_msg=name)


def test_a_bag_is_analysed_after_its_scenario_file_is_gone(flown, tmp_path: Path, capsys) -> None:
    bag, _ = flown
    source = bag_metadata(bag)['scenario_source']
    Path(source).unlink()
    code = main(['analyse', str(bag), '--out', str(tmp_path / 'a')])
    assert code == 0, capsys.readouterr().err
    metrics = json.loads((tmp_path / 'a' / 'metrics.json').read_text())
    assert metrics['scenario'] == 'mine' and metrics['seed'] == 4
    assert metrics['duration_s'] == DURATION_S and math.isfinite(
        metrics['controllers']['usmc']['whole_run']['horizontal_error_m']['max'])
    scenario, path = bag_scenario(bag, tmp_path / 'again')
    assert path.is_file() and scenario.name == 'mine' and scenario.vehicle.endswith('vehicle.yaml')
