"""Decode a rosbag2 bag directory with three independent readers and print what they saw as JSON.

Usage: python bag_decode.py BAG_DIR

- mcap + mcap-ros2-support: the .mcap file named in metadata.yaml, decoded from its embedded schemas;
- rosbags: the bag directory, with a typestore built only from the schema text embedded in the bag
  (get_types_from_msg), never a bundled store, so the schema texts themselves are tested;
- layout facts: header profile, schema/channel encodings, chunk compressions, message indexes,
  Metadata records, channel metadata.
"""
import dataclasses
import json
import struct
import sys
from pathlib import Path

import numpy as np
from ruamel.yaml import YAML
from mcap.reader import make_reader
from mcap.records import Chunk, MessageIndex
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg


def plain(o):
    """A JSON-able copy of a decoded message (both libraries' objects); floats become their
    64-bit IEEE patterns so that no decimal round trip can hide or invent a difference."""
    if isinstance(o, float):
        # IEEE-754 bits as an integer: exact through any JSON parser.
        return struct.unpack("<Q", struct.pack("<d", o))[0]
    if isinstance(o, (bool, int, str)) or o is None:
        return o
    if isinstance(o, (bytes, bytearray)):
        return list(o)
    if isinstance(o, np.ndarray):
        return [plain(x) for x in o.tolist()]
    if isinstance(o, np.generic):
        return plain(o.item())
    if isinstance(o, (list, tuple)):
        return [plain(x) for x in o]
    if dataclasses.is_dataclass(o):
        return {f.name: plain(getattr(o, f.name)) for f in dataclasses.fields(o) if not f.name.startswith("__") and not f.name.isupper()}
    if hasattr(o, "__slots__"):
        return {k: plain(getattr(o, k)) for k in o.__slots__ if not k.isupper()}
    raise TypeError(f"cannot convert {type(o)}")


def main(bag_dir: str) -> None:
    bag = Path(bag_dir)
    meta_text = (bag / "metadata.yaml").read_text()
    meta = YAML(typ="safe").load(meta_text)["rosbag2_bagfile_information"]
    mcap_path = bag / meta["relative_file_paths"][0]
    out = {"metadata_yaml": meta}

    with open(mcap_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        out["profile"] = header.profile
        out["schemas"] = {s.name: {"encoding": s.encoding, "text": s.data.decode()} for s in summary.schemas.values()}
        out["channels"] = {
            c.topic: {"encoding": c.message_encoding, "schema": summary.schemas[c.schema_id].name, "metadata": dict(c.metadata)}
            for c in summary.channels.values()
        }
        out["chunk_index_compressions"] = [ci.compression for ci in summary.chunk_indexes]
        out["statistics_message_count"] = summary.statistics.message_count
        out["metadata_records"] = [{"name": m.name, "metadata": dict(m.metadata)} for m in reader.iter_metadata()]
        decoded = {}
        log_times = {}
        for _schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
            decoded.setdefault(channel.topic, []).append(plain(msg))
            log_times.setdefault(channel.topic, []).append(message.log_time)
        out["mcap_ros2"] = decoded
        out["log_times"] = log_times

    with open(mcap_path, "rb") as f:
        kinds = {"chunks": [], "message_indexes": 0}
        for record in StreamReader(f, emit_chunks=True).records:
            if isinstance(record, Chunk):
                kinds["chunks"].append(record.compression)
            elif isinstance(record, MessageIndex):
                kinds["message_indexes"] += 1
        out["stream"] = kinds

    typestore = get_typestore(Stores.EMPTY)
    rb = {}
    with Reader(bag) as reader:
        for conn in reader.connections:
            typestore.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        out["rosbags_hash"] = {c.msgtype: typestore.hash_rihs01(c.msgtype) for c in reader.connections}
        out["rosbags_counts"] = {c.topic: c.msgcount for c in reader.connections}
        out["rosbags_duration"] = reader.duration
        out["rosbags_start"] = reader.start_time
        for conn, timestamp, raw in reader.messages():
            msg = typestore.deserialize_cdr(raw, conn.msgtype)
            rb.setdefault(conn.topic, []).append(plain(msg))
    out["rosbags"] = rb
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
