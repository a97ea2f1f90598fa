"""Hostile and broken bags are refused with a named problem — never a file
outside the bag read, never a length taken from a payload before it is checked against the bytes."""
from __future__ import annotations

import os
import shutil
import struct
import time

import pytest
import yaml
from rclpy.serialization import serialize_message

from raps_bag import bag_reader
from raps_bag.bag_writer import BagWriter, OfferedQos
from raps_bag.cdr_columns import CorruptPayload, decode_numpy
from raps_bag.mcap_walk import MAX_CHUNK_BYTES
from raps_msgs.msg import MissionPhase


@pytest.fixture(scope="module")
def bag(tmp_path_factory, make_raps_bag):
    bag_dir = tmp_path_factory.mktemp("hostile") / "bag"
    make_raps_bag(bag_dir)
    return bag_dir


def _copy(bag, tmp_path, name="copy"):
    target = tmp_path / name
    shutil.copytree(bag, target)
    return target


def _edit_metadata(bag_dir, edit):
    path = bag_dir / "metadata.yaml"
    info = yaml.safe_load(path.read_text())
    edit(info["rosbag2_bagfile_information"])
    path.write_text(yaml.safe_dump(info))


@pytest.mark.parametrize("entry", ["../../../../etc/passwd", "/etc/passwd", "link.mcap"])
def test_only_files_inside_the_bag_are_read(bag, tmp_path, entry):
    copy = _copy(bag, tmp_path)
    (copy / "link.mcap").symlink_to("/etc/passwd")
    mcap = next(p.name for p in copy.glob("*_0.mcap"))
    _edit_metadata(copy, lambda info: info.update(relative_file_paths=[entry, mcap]))
    with pytest.raises(bag_reader.BagReadError) as info:
        bag_reader.read_series(copy)
    message = str(info.value)
    assert "leads outside the bag directory: not read" in message
    assert "root:" not in message                      # nothing of the file is shown
    assert len(info.value.partial["time_s"]) == 12     # the bag's own file still read


@pytest.mark.parametrize("garbage", [b"\xff\xfe\x00\x01binary", b"just a string", b"- [1, 2]\n",
                                     b"rosbag2_bagfile_information: {relative_file_paths: 5}",
                                     b"rosbag2_bagfile_information: {relative_file_paths: [7, null]}"])
def test_garbage_metadata_falls_back_to_the_mcap_files_there(bag, tmp_path, garbage):
    copy = _copy(bag, tmp_path)
    (copy / "metadata.yaml").write_bytes(garbage)
    with pytest.raises(bag_reader.BagReadError, match="metadata.yaml") as info:
        bag_reader.read_series(copy)
    assert len(info.value.partial["time_s"]) == 12
    assert bag_reader.list_namespaces(copy) == [""]


def test_metadata_naming_a_missing_file(bag, tmp_path):
    copy = _copy(bag, tmp_path)
    _edit_metadata(copy, lambda info: info.update(relative_file_paths=["gone_0.mcap"]))
    with pytest.raises(bag_reader.BagReadError, match="gone_0.mcap: missing") as info:
        bag_reader.read_series(copy)
    assert len(info.value.partial["time_s"]) == 12     # the MCAP file that is there
    for path in copy.glob("*.mcap"):
        path.unlink()
    with pytest.raises(bag_reader.BagReadError, match="no readable MCAP file.*gone_0.mcap: missing"):
        bag_reader.read_series(copy)


def _phase_bytes(**fields) -> bytes:
    msg = MissionPhase(mission="m", name="run", **fields)
    msg.header.stamp.sec = 1
    return bytes(serialize_message(msg))


def test_a_crafted_string_length_is_refused_before_any_allocation():
    """Item 10: a string length of 4 GiB in a 100-byte message (the reader once allocated 16 GiB)."""
    good = _phase_bytes()
    # The first string after the header's stamp and frame_id is ``mission``: its u32 length follows
    # the frame id (empty: length 1, one NUL byte, padded to 4).
    at = good.index(struct.pack("<I", 2) + b"m\x00")
    crafted = good[:at] + struct.pack("<I", 0xFFFFFFF0) + good[at + 4:]
    start = time.perf_counter()
    with pytest.raises(CorruptPayload, match="length runs past the end of its message"):
        decode_numpy("raps_msgs/msg/MissionPhase", [good, crafted])
    assert time.perf_counter() - start < 1.0
    assert decode_numpy("raps_msgs/msg/MissionPhase", [good])["mission"][0] == "m"


def test_crafted_payloads_in_a_bag_are_named_not_raised(tmp_path):
    good = _phase_bytes()
    with BagWriter(tmp_path / "b") as writer:
        writer.add_topic("/mission/phase", "raps_msgs/msg/MissionPhase", [OfferedQos(depth=10)])
        writer.add_topic("/drive/state", "nav_msgs/msg/Odometry", [OfferedQos(depth=10)])
        for crafted in (good[:9], good[:4] + b"\xff" * (len(good) - 4), good + b"\x00" * 64, good):
            writer.write("/mission/phase", crafted, 1_000_000_000)
        writer.write("/drive/state", good, 1_000_000_000)
    with pytest.raises(bag_reader.BagReadError) as info:
        bag_reader.read_series(tmp_path / "b")
    message = str(info.value)
    assert "/mission/phase: corrupt messages" in message
    assert "/drive/state has type 'nav_msgs/msg/Odometry', not raps_msgs/msg/DriveState" in message


def test_a_chunk_claiming_a_huge_size_is_refused(tmp_path):
    from raps_msgs.msg import PackState
    with BagWriter(tmp_path / "z", compression="zstd", chunk_size_bytes=512) as writer:
        writer.add_topic("/battery/pack", "raps_msgs/msg/PackState", [OfferedQos(depth=10)])
        msg = PackState()
        writer.write("/battery/pack", bytes(serialize_message(msg)), 0)
    path = next((tmp_path / "z").glob("*.mcap"))
    data = bytearray(path.read_bytes())
    # The chunk record: opcode 0x06, u64 length, then start/end times (u64 each), then the u64
    # uncompressed size.
    at = data.index(b"\x06", 8)
    struct.pack_into("<Q", data, at + 9 + 16, MAX_CHUNK_BYTES * 64)
    path.write_bytes(bytes(data))
    with pytest.raises(bag_reader.BagReadError, match="claims .* bytes uncompressed"):
        bag_reader.read_messages(tmp_path / "z")


def test_a_bag_that_is_a_file_or_holds_a_fifo(tmp_path, bag):
    (tmp_path / "file").write_text("x")
    with pytest.raises(bag_reader.BagReadError, match="not a directory"):
        bag_reader.read_series(tmp_path / "file")
    copy = _copy(bag, tmp_path)
    mcap = next(copy.glob("*_0.mcap"))
    mcap.unlink()
    os.mkfifo(mcap)
    with pytest.raises(bag_reader.BagReadError, match="not a regular file"):
        bag_reader.read_series(copy)


def write_zstd_bomb(bag_dir, chunks=12, message_bytes=200 * 1024 * 1024):
    """A bag of ``chunks`` zstd chunks, each one message of ``message_bytes`` zeros
    (78 KB on disk asking for 2.4 GB): compressed once, the same chunk written again and again."""
    import zstandard
    from mcap.data_stream import RecordBuilder
    from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema
    bag_dir.mkdir(parents=True)
    inner = RecordBuilder()
    Message(channel_id=1, log_time=0, data=bytes(message_bytes), publish_time=0, sequence=0).write(inner)
    raw = inner.end()
    packed = zstandard.ZstdCompressor(level=1).compress(raw)
    out = RecordBuilder()
    Header(profile="ros2", library="bomb").write(out)
    Schema(id=1, data=b"float64 x", encoding="ros2msg", name="std_msgs/msg/Float64").write(out)
    Channel(id=1, topic="/x", message_encoding="cdr", metadata={}, schema_id=1).write(out)
    for _ in range(chunks):
        Chunk(message_start_time=0, message_end_time=0, uncompressed_size=len(raw), uncompressed_crc=0,
              compression="zstd", data=packed).write(out)
    DataEnd(data_section_crc=0).write(out)
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(out)
    magic = b"\x89MCAP0\r\n"
    (bag_dir / "bag_0.mcap").write_bytes(magic + out.end() + magic)
    (bag_dir / "metadata.yaml").write_text("rosbag2_bagfile_information:\n  relative_file_paths: [bag_0.mcap]\n")
    return bag_dir


def test_a_decompression_bomb_is_refused_within_the_bag_budget(tmp_path):
    bag = write_zstd_bomb(tmp_path / "bomb")
    assert (bag / "bag_0.mcap").stat().st_size < 200_000
    start = time.monotonic()
    with pytest.raises(bag_reader.BagReadError, match="decompress to more than .* decompression bomb"):
        bag_reader.read_messages(bag)
    assert time.monotonic() - start < 10.0   # nothing decompressed: the first claim is over the budget


def test_the_budget_is_for_the_bag_not_each_file():
    from raps_bag.mcap_walk import BUDGET_FLOOR_BYTES, DecompressBudget
    budget = DecompressBudget(0)
    budget.take(BUDGET_FLOOR_BYTES)
    with pytest.raises(Exception, match="decompression bomb"):
        budget.take(1)
