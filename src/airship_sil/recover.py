"""Recovery of a bag whose recorder was killed: its MCAP file has no summary section and may end
mid-record, so rosbags refuses it; MCAP's stream reader still reads every complete chunk.

`airship-sil recover BAG --out NEW_BAG` writes the messages found into a new, closed bag.
"""

from __future__ import annotations

import json
import shutil
import struct
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from airship_sil.bag import RUN_METADATA_KEY, BagError, BagWriter, bag_mcap_files, bag_metadata


@dataclass
class Recovery:
    """What a recovery found: messages per topic, and why the stream ended."""

    messages: dict[str, int] = field(default_factory=dict)
    ended_by: str = 'end of file'

    @property
    def total(self) -> int:
        return sum(self.messages.values())


def source_file(bag: Path) -> Path:
    """The .mcap file of a bag directory (its first; or the file itself)."""
    bag = Path(bag)
    return bag if bag.is_file() else bag_mcap_files(bag)[0]


def recover(bag: Path, out: Path) -> Recovery:
    """Copy every complete message of `bag` into the new bag `out`."""
    source = source_file(bag)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    pending: list[Message] = []
    recovery = Recovery()
    with source.open('rb') as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    pending.append(record)
        except (McapError, EOFError, ValueError, OSError, struct.error) as exc:   # the cut-off tail
            recovery.ended_by = f'{type(exc).__name__}: {exc}'.rstrip(': ')
    channels = {key: channel for key, channel in channels.items() if channel.schema_id in schemas}
    if not channels:
        raise BagError(f'{source}: no channel with its message definition found; nothing can be '
                       'recovered')
    if out.exists():
        raise BagError(f'{out}: exists already; give a new directory')
    run = bag_metadata(source.parent)             # before anything is written: it may be bad
    topics = {channel.topic: schemas[channel.schema_id].name for channel in channels.values()}
    partial = out.with_name(f'{out.name}.partial')     # renamed when complete: never half a bag
    if partial.exists():
        shutil.rmtree(partial)
    writer = BagWriter(partial, topics)
    try:
        for message in pending:
            channel = channels.get(message.channel_id)
            if channel is not None:
                writer.write(channel.topic, message.log_time, message.data)
        writer.close({'airship_sil.recovered_from': str(source), RUN_METADATA_KEY: json.dumps(run)})
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    (partial / f'{partial.name}.mcap').rename(partial / f'{out.name}.mcap')
    _rename_in_metadata(partial / 'metadata.yaml', partial.name, out.name)
    partial.rename(out)
    recovery.messages = dict(writer.counts)
    return recovery


def _rename_in_metadata(metadata: Path, old: str, new: str) -> None:
    """metadata.yaml names its MCAP file after the bag's directory: follow the rename."""
    metadata.write_text(metadata.read_text().replace(f'{old}.mcap', f'{new}.mcap'))
